//! A standalone LIGGGHTS deck: the input script, liggghts-ext and a launcher that loads it
//! into Debian's stock `liggghts` (LD_PRELOAD), so a LIGGGHTS user can run and change the
//! case without grit (`grit export liggghts CASE DIR`).
use super::dem::EXTERNAL_FIX;
use super::library::extension_path;
use crate::error::{GritError, Result};
use std::path::{Path, PathBuf};

/// The deck-level form of cementation (what `grit_wcm_cement` does from the host).
pub const CEMENT_COMMAND: &str = "fix wcm_cement all property/global wcmCemented scalar 1";

/// Writes `dir/in.<name>`, `dir/libgrit_wcm.so` and `dir/run.sh`; returns the launcher path.
/// Host-only commands (the `fix external` of grit's fluid forces) are left out.
pub fn export_deck(dir: &Path, name: &str, commands: &[String]) -> Result<PathBuf> {
    let io = |what: &str, e| GritError::io(format!("When writing {what} in {}", dir.display()), e);
    std::fs::create_dir_all(dir).map_err(|e| io("the folder", e))?;
    let ext_fix = format!("fix {EXTERNAL_FIX} ");
    let mut deck = format!(
        "# {name}: written by grit for Debian's LIGGGHTS 3.8 with liggghts-ext (model wcm).\n\
         # Run: ./run.sh   (needs: apt-get install liggghts)\n"
    );
    for c in commands {
        if c.trim_start().starts_with(&ext_fix) {
            deck += &format!("# (grit host forces) {c}\n");
        } else {
            deck += c;
            deck.push('\n');
        }
    }
    let input = format!("in.{name}");
    std::fs::write(dir.join(&input), deck).map_err(|e| io(&input, e))?;
    let ext = extension_path();
    std::fs::copy(&ext, dir.join("libgrit_wcm.so")).map_err(|e| io("libgrit_wcm.so", e))?;
    let launcher = dir.join("run.sh");
    let script = format!(
        "#!/bin/sh\n\
         # Runs {input} with Debian's LIGGGHTS and grit's weak cement model (libgrit_wcm.so,\n\
         # registered into libliggghts when it is loaded). Extra arguments go to liggghts.\n\
         cd \"$(dirname \"$0\")\" || exit 1\n\
         exec env LD_PRELOAD=\"$PWD/libgrit_wcm.so${{LD_PRELOAD:+:$LD_PRELOAD}}\" liggghts -in {input} \"$@\"\n"
    );
    std::fs::write(&launcher, script).map_err(|e| io("run.sh", e))?;
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        std::fs::set_permissions(&launcher, std::fs::Permissions::from_mode(0o755)).map_err(|e| io("run.sh", e))?;
    }
    Ok(launcher)
}
