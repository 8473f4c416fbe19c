//! `grit bench coupling` until the CLI wires it: N = 1, 10, 50, 100 on the mini water case.
//! Usage: cargo run --release --example bench_coupling [-- DURATION_S [OUT_DIR]]
fn main() {
    let mut o = grit::bench::coupling::Options::default();
    let args: Vec<String> = std::env::args().collect();
    if let Some(d) = args.get(1) {
        o.duration = d.parse().expect("DURATION_S must be a number of seconds");
    }
    if let Some(p) = args.get(2) {
        o.out = p.into();
    }
    match grit::bench::coupling::run(&o) {
        Ok(r) => println!("{r}"),
        Err(e) => {
            eprintln!("error: {e}");
            std::process::exit(1);
        }
    }
}
