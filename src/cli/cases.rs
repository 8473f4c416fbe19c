use anyhow::Result;
use grit::case::Case;
use grit::sweep::Sweep;
use std::path::Path;

/// One line per shipped file under cases/: a case with its particle count and stages, or a
/// sweep with its runs and axes.
pub fn main() -> Result<()> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("cases");
    let mut files = Vec::new();
    collect(&root, &mut files)?;
    files.sort();
    for f in files {
        println!("{:<40} {}", relative(&f), describe(&f));
    }
    Ok(())
}

/// A path relative to the source tree (`..` resolved), as the user would type it.
fn relative(path: &Path) -> String {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let (path, root) = match (path.canonicalize(), root.canonicalize()) {
        (Ok(p), Ok(r)) => (p, r),
        _ => (path.to_path_buf(), root.to_path_buf()),
    };
    path.strip_prefix(&root)
        .unwrap_or(&path)
        .display()
        .to_string()
}

/// A sweep file is one with a `[sweep]` table; anything else is read as a case.
fn is_sweep(path: &Path) -> bool {
    std::fs::read_to_string(path)
        .ok()
        .and_then(|text| text.parse::<toml::Table>().ok())
        .is_some_and(|t| t.contains_key("sweep"))
}

fn describe(path: &Path) -> String {
    if is_sweep(path) {
        return match Sweep::load(path) {
            Ok(s) => {
                let keys: Vec<&str> = s.axes.iter().map(|a| a.key.as_str()).collect();
                format!(
                    "{:<24} sweep: {} runs of {} over {}",
                    s.name,
                    s.runs.len(),
                    relative(&s.base),
                    keys.join(", ")
                )
            }
            Err(e) => format!("INVALID sweep: {e}"),
        };
    }
    match Case::load(path) {
        Ok(c) => {
            let n: u64 = c.class_counts().iter().sum::<u64>() + c.particles.list.len() as u64;
            let stages: Vec<&str> = c.stages.iter().map(|s| s.name()).collect();
            format!(
                "{:<24} {n:>7} particles  {}",
                c.case.name,
                stages.join(" > ")
            )
        }
        Err(e) => format!("INVALID: {e}"),
    }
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
