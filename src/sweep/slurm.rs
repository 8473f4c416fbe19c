//! `grit sweep --slurm`: a Slurm array job with one task per run, each calling `grit run` on
//! that run's case.toml; `grit sweep --collect` reads the run directories back into the
//! manifest afterwards (it works the same for a local sweep).
use super::exec::{outcome_from_dir, prepare_dir, ExitInfo};
use super::manifest::{Manifest, Status};
use super::runner::record;
use super::spec::Sweep;
use crate::error::{GritError, Result};
use std::path::{Path, PathBuf};

/// Compress sorted indices into Slurm's array syntax: `0-3,5,7-9`.
pub fn array_spec(indices: &[usize]) -> String {
    let mut parts = Vec::new();
    let mut k = 0;
    while k < indices.len() {
        let start = indices[k];
        let mut end = start;
        while k + 1 < indices.len() && indices[k + 1] == end + 1 {
            k += 1;
            end = indices[k];
        }
        parts.push(if end == start {
            start.to_string()
        } else {
            format!("{start}-{end}")
        });
        k += 1;
    }
    parts.join(",")
}

fn sh_quote(s: &str) -> String {
    format!("'{}'", s.replace('\'', "'\\''"))
}

/// What `--slurm` needs besides the sweep.
#[derive(Clone, Debug)]
pub struct SlurmOptions {
    pub out: PathBuf,
    /// The grit executable the tasks call (absolute).
    pub exe: PathBuf,
    /// At most this many tasks at once (`%K`), when given.
    pub max_parallel: Option<usize>,
    pub cpus_per_task: usize,
}

/// Prepare the run directories of every run not done, mark them pending, and write
/// `sweep.slurm`. Returns the script path and the number of array tasks.
pub fn write_array_job(
    sweep: &Sweep,
    m: &mut Manifest,
    o: &SlurmOptions,
) -> Result<(PathBuf, usize)> {
    let todo: Vec<usize> = m
        .runs
        .iter()
        .filter(|r| r.status != Status::Done)
        .map(|r| r.index)
        .collect();
    if todo.is_empty() {
        return Err(GritError::CaseFile {
            path: o.out.join("manifest.json").display().to_string(),
            message: "every run is done: nothing to submit".into(),
        });
    }
    for &i in &todo {
        let dir = o.out.join(&m.runs[i].dir);
        prepare_dir(&dir, &sweep.runs[i].case_text)
            .map_err(|e| GritError::io(format!("When preparing {}", dir.display()), e))?;
        let r = &mut m.runs[i];
        r.status = Status::Pending;
        r.reason = "submitted to Slurm".into();
        r.attempts += 1;
        r.exit_code = None;
        r.wall_s = None;
        r.results.clear();
        r.stages.clear();
    }
    let logs = o.out.join("slurm");
    std::fs::create_dir_all(&logs)
        .map_err(|e| GritError::io(format!("When creating {}", logs.display()), e))?;
    let width = m
        .runs
        .first()
        .map(|r| r.id.len() - "run-".len())
        .unwrap_or(4);
    let throttle = o.max_parallel.map(|k| format!("%{k}")).unwrap_or_default();
    let mut s = String::new();
    s.push_str("#!/bin/bash\n");
    s.push_str(&format!(
        "# Written by `grit sweep --slurm` for sweep \"{}\" ({} of {} runs).\n",
        m.sweep,
        todo.len(),
        m.runs.len()
    ));
    s.push_str(&format!(
        "# Submit:   sbatch {}\n",
        o.out.join("sweep.slurm").display()
    ));
    s.push_str(&format!(
        "# Collect:  {} sweep --collect --out {}\n",
        o.exe.display(),
        o.out.display()
    ));
    s.push_str(&format!(
        "#SBATCH --job-name={}\n",
        sanitize(&format!("grit-{}", m.sweep))
    ));
    s.push_str(&format!(
        "#SBATCH --array={}{throttle}\n",
        array_spec(&todo)
    ));
    s.push_str(&format!("#SBATCH --cpus-per-task={}\n", o.cpus_per_task));
    s.push_str("#SBATCH --ntasks=1\n");
    s.push_str(&format!("#SBATCH --output={}/%A_%a.out\n", logs.display()));
    for opt in &sweep.slurm.options {
        s.push_str(&format!("#SBATCH {}\n", opt.trim()));
    }
    s.push_str(&format!(
        r#"set -u
GRIT={exe}
SWEEP_DIR={out}
RUN=$(printf 'run-%0{width}d' "$SLURM_ARRAY_TASK_ID")
DIR="$SWEEP_DIR/runs/$RUN"
THREADS="${{SLURM_CPUS_PER_TASK:-1}}"
rm -f "$DIR/exit.txt" "$DIR/summary.json"
start=$(date +%s%N)
"$GRIT" run "$DIR/case.toml" --out "$DIR" --quiet --threads "$THREADS" > "$DIR/run.log" 2>&1
rc=$?
end=$(date +%s%N)
printf 'exit_code=%d\nwall_ms=%d\nhost=%s\n' "$rc" "$(( (end - start) / 1000000 ))" "$(hostname)" > "$DIR/exit.txt"
exit "$rc"
"#,
        exe = sh_quote(&o.exe.display().to_string()),
        out = sh_quote(&o.out.display().to_string()),
    ));
    let path = o.out.join("sweep.slurm");
    super::manifest::write_atomic(&path, &s)?;
    m.write(&o.out)?;
    Ok((path, todo.len()))
}

fn sanitize(s: &str) -> String {
    s.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || "-_.".contains(c) {
                c
            } else {
                '_'
            }
        })
        .collect()
}

/// Rebuild every run's status, exit reason, wall time and results from its directory:
/// exit.txt (written by the local runner and by the array script), summary.json and run.log.
pub fn collect(out: &Path) -> Result<Manifest> {
    let mut m = Manifest::load(out)?;
    for i in 0..m.runs.len() {
        let dir = out.join(&m.runs[i].dir);
        let exit = ExitInfo::read(&dir);
        let mut o = outcome_from_dir(i, &dir, exit.as_ref());
        if o.status == Status::Pending {
            // Never started: keep what the manifest knew (pending, or "submitted").
            o.reason = m.runs[i].reason.clone();
        }
        let rank = m.runs[i].rank;
        record(&mut m, o);
        if m.runs[i].rank.is_none() {
            m.runs[i].rank = rank;
        }
        if m.runs[i].attempts == 0 && m.runs[i].status != Status::Pending {
            m.runs[i].attempts = 1;
        }
    }
    Ok(m)
}

#[cfg(test)]
mod test {
    use super::*;

    #[test]
    fn array_spec_compresses_ranges() {
        assert_eq!(array_spec(&[0, 1, 2, 3]), "0-3");
        assert_eq!(array_spec(&[0, 2, 3, 4, 7]), "0,2-4,7");
        assert_eq!(array_spec(&[5]), "5");
    }
}
