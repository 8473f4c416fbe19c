use anyhow::Result;
use grit::case::Case;
use std::path::Path;

/// One line per shipped case under cases/: path, particle count, stages.
pub fn main() -> Result<()> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("cases");
    let mut files = Vec::new();
    collect(&root, &mut files)?;
    files.sort();
    for f in files {
        let rel = f
            .strip_prefix(env!("CARGO_MANIFEST_DIR"))
            .unwrap_or(&f)
            .display()
            .to_string();
        match Case::load(&f) {
            Ok(c) => {
                let n: u64 = c.class_counts().iter().sum::<u64>() + c.particles.list.len() as u64;
                let stages: Vec<&str> = c.stages.iter().map(|s| s.name()).collect();
                println!(
                    "{rel:<40} {:<24} {n:>7} particles  {}",
                    c.case.name,
                    stages.join(" > ")
                );
            }
            Err(e) => println!("{rel:<40} INVALID: {e}"),
        }
    }
    Ok(())
}

fn collect(dir: &Path, out: &mut Vec<std::path::PathBuf>) -> Result<()> {
    for e in std::fs::read_dir(dir)? {
        let p = e?.path();
        if p.is_dir() {
            collect(&p, out)?;
        } else if p.extension().is_some_and(|x| x == "toml") {
            out.push(p);
        }
    }
    Ok(())
}
