//! grit's LIGGGHTS worker process: started by grit (never by hand), it runs Debian's
//! LIGGGHTS with the liggghts-ext contact model and answers grit over its stdin/stdout.
fn main() {
    std::process::exit(grit::liggghts::worker::main());
}
