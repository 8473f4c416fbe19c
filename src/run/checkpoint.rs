//! Checkpoints of a native run (`DIR/checkpoint.bin`, for `grit run --resume DIR`): the case,
//! the driver's place in the stage list (stage, step, the stage control's own state), the
//! summary so far, the lengths of the CSV files written so far, the backend's full state
//! (the native DEM with its contact histories, bonds, walls and servo) and, inside a produce
//! stage on the native fluid, the stage's coupled state. Written atomically
//! (write, fsync, rename), so a run killed at any moment leaves the previous checkpoint or the
//! new one, never half of one. A resumed run truncates the CSV files to the recorded lengths
//! and continues; its output is bit-identical to an uninterrupted run's (tests/resume.rs), but
//! for the wall-clock fields of summary.json.
use super::output::RunSummary;
use crate::error::{GritError, Result};
use serde::{Deserialize, Serialize};
use std::io::{BufReader, BufWriter, Write};
use std::path::{Path, PathBuf};

/// Format tag: bump when the layout of [`Checkpoint`] or of a backend state changes.
const MAGIC: &str = "grit-checkpoint-v9";
pub const FILE: &str = "checkpoint.bin";
pub const SAMPLE: &str = "sample.bin";

/// Where the stage loop stands.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub struct Cursor {
    /// The stage under way (index into the case's stage list).
    pub stage: usize,
    /// Steps done in that stage.
    pub step: u64,
    /// The stage's opening actions (servo on, cementation, penetrometer in) are done.
    pub started: bool,
    /// Notes of the stage so far.
    pub notes: Vec<String>,
    /// Wall-clock seconds spent in the stage so far (before a resume).
    pub stage_wall_s: f64,
    /// CPU seconds of grit's process spent in the stage so far (before a resume).
    pub stage_cpu_s: f64,
    /// Largest particle kinetic energy the watchdog saw in the stage so far [J].
    pub max_kinetic_energy: f64,
    /// Largest overlap over the smaller radius the watchdog saw in the stage so far.
    pub max_overlap_ratio: f64,
    pub control: ControlState,
}

/// The state a stage's control carries from one call to the next.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub enum ControlState {
    #[default]
    None,
    /// Steps the stress has been held within tolerance; the step of the last control call.
    Consolidate {
        held: u64,
        last: u64,
    },
    Perforate(Perforation),
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum PerforationPhase {
    In,
    Out,
    /// Relaxing since this stage step.
    Relax(u64),
}

#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Perforation {
    pub phase: PerforationPhase,
    pub full_at: Option<u64>,
    /// Mean N_b per class before the penetrometer went in (Eq. 5.4).
    pub n_b_before: Vec<f64>,
    pub start_z: f64,
    pub end_z: f64,
    pub depth: f64,
}

#[derive(Serialize, Deserialize)]
pub struct Checkpoint {
    /// The case as resolved TOML (parsed and validated again on resume).
    pub case_toml: String,
    pub origin: String,
    pub cursor: Cursor,
    /// The summary so far, as JSON (it skips empty fields, which bincode cannot read back).
    pub summary_json: String,
    pub particle_steps: f64,
    /// Wall-clock seconds of the run before this checkpoint.
    pub elapsed_s: f64,
    /// Every CSV file of the output directory and its length in bytes.
    pub files: Vec<(String, u64)>,
    /// The DEM backend's state ([`crate::dem::DemBackend::save_state`]).
    pub backend: Vec<u8>,
    /// Inside a produce stage: the stage's own state (its fluid, coupler, sand bookkeeping
    /// and series; src/run/production/resume.rs).
    pub stage_state: Option<Vec<u8>>,
}

fn io<'a>(what: &str, path: &'a Path) -> impl Fn(std::io::Error) -> GritError + 'a {
    let what = what.to_string();
    move |e| GritError::io(format!("When {what} {}", path.display()), e)
}

/// The CSV files directly in `dir` and their lengths (after the writers were flushed).
pub fn csv_lengths(dir: &Path) -> Result<Vec<(String, u64)>> {
    let mut files = Vec::new();
    for e in std::fs::read_dir(dir).map_err(io("listing", dir))? {
        let e = e.map_err(io("listing", dir))?;
        let name = e.file_name().to_string_lossy().to_string();
        if name.ends_with(".csv") {
            let len = e.metadata().map_err(io("reading", &e.path()))?.len();
            files.push((name, len));
        }
    }
    files.sort();
    Ok(files)
}

/// Cut the CSV files back to the lengths of the checkpoint (rows written after it are
/// written again by the resumed run).
pub fn truncate_files(dir: &Path, files: &[(String, u64)]) -> Result<()> {
    for (name, len) in files {
        let path = dir.join(name);
        let f = std::fs::OpenOptions::new()
            .write(true)
            .open(&path)
            .map_err(io("reopening", &path))?;
        f.set_len(*len).map_err(io("truncating", &path))?;
    }
    Ok(())
}

pub fn path(dir: &Path) -> PathBuf {
    dir.join(FILE)
}

pub fn save(dir: &Path, c: &Checkpoint) -> Result<()> {
    save_as(dir, FILE, c)
}

/// Write `c` to `dir/file` atomically.
fn save_as(dir: &Path, file: &str, c: &Checkpoint) -> Result<()> {
    let path = dir.join(file);
    let tmp = dir.join(format!("{file}.tmp"));
    let err = io("writing checkpoint", &path);
    {
        let mut w = BufWriter::new(std::fs::File::create(&tmp).map_err(&err)?);
        bincode::serialize_into(&mut w, &(MAGIC, c))
            .map_err(|e| err(std::io::Error::other(e.to_string())))?;
        w.flush().map_err(&err)?;
        w.get_ref().sync_all().map_err(&err)?;
    }
    std::fs::rename(&tmp, &path).map_err(err)
}

/// The end state of a finished run, for runs that go on from it (`grit run --from`): a
/// checkpoint whose cursor stands past the last stage.
pub fn save_sample(dir: &Path, c: &Checkpoint) -> Result<()> {
    save_as(dir, SAMPLE, c)
}

pub fn load(dir: &Path) -> Result<Checkpoint> {
    load_file(
        &path(dir),
        &format!(
            "no checkpoint in {}: the run finished (see summary.json), never reached its first checkpoint (output.checkpoint_every steps), or ran on a backend that does not checkpoint (LIGGGHTS); run the case again with --out",
            dir.display()
        ),
    )
}

/// The end state a finished run of another case kept in `dir` ([`save_sample`]).
pub fn load_sample(dir: &Path) -> Result<Checkpoint> {
    load_file(
        &dir.join(SAMPLE),
        &format!(
            "no {SAMPLE} in {}: the run there has not finished, ran on a backend that does not checkpoint (LIGGGHTS), or had output.keep_sample = false",
            dir.display()
        ),
    )
}

fn load_file(path: &Path, missing: &str) -> Result<Checkpoint> {
    let bad = |m: String| GritError::CaseFile {
        path: path.display().to_string(),
        message: m,
    };
    let f = std::fs::File::open(path).map_err(|e| {
        if e.kind() == std::io::ErrorKind::NotFound {
            bad(missing.to_string())
        } else {
            GritError::io(format!("When reading {}", path.display()), e)
        }
    })?;
    // The format name first: an older format is named, not misread.
    let mut r = BufReader::new(f);
    let magic: String = bincode::deserialize_from(&mut r)
        .map_err(|e| bad(format!("not a grit checkpoint ({e})")))?;
    let damaged = |e: bincode::Error| bad(format!("damaged checkpoint ({e})"));
    let c: Checkpoint = match magic.as_str() {
        MAGIC => return bincode::deserialize_from(&mut r).map_err(damaged),
        // v6 to v8 differ from v9 in the produce stage's state only, v5 also lacks the
        // cursor's CPU seconds: read at a stage boundary (a sample, a checkpoint before
        // production), where there is no fluid state.
        V6 | V7 | V8 => bincode::deserialize_from(&mut r).map_err(damaged)?,
        V5 => bincode::deserialize_from::<_, CheckpointV5>(&mut r)
            .map_err(damaged)?
            .into(),
        _ => {
            return Err(bad(format!(
                "checkpoint format {magic}, this grit reads {MAGIC} (and {V5} to {V8} at a stage boundary): use the grit that wrote it"
            )))
        }
    };
    if c.stage_state.is_some() {
        return Err(bad(format!(
            "checkpoint format {magic} inside a produce stage, whose fluid state this grit ({MAGIC}) reads differently: resume it with the grit that wrote it"
        )));
    }
    Ok(c)
}

/// Older formats this grit reads at a stage boundary ([`load_file`]).
const V5: &str = "grit-checkpoint-v5";
const V6: &str = "grit-checkpoint-v6";
const V7: &str = "grit-checkpoint-v7";
const V8: &str = "grit-checkpoint-v8";

/// [`Cursor`] before the stage's CPU seconds (format v5).
#[derive(Serialize, Deserialize)]
struct CursorV5 {
    stage: usize,
    step: u64,
    started: bool,
    notes: Vec<String>,
    stage_wall_s: f64,
    max_kinetic_energy: f64,
    max_overlap_ratio: f64,
    control: ControlState,
}

/// [`Checkpoint`] of format v5.
#[derive(Serialize, Deserialize)]
struct CheckpointV5 {
    case_toml: String,
    origin: String,
    cursor: CursorV5,
    summary_json: String,
    particle_steps: f64,
    elapsed_s: f64,
    files: Vec<(String, u64)>,
    backend: Vec<u8>,
    stage_state: Option<Vec<u8>>,
}

impl From<CheckpointV5> for Checkpoint {
    /// The stage's CPU seconds so far unknown: 0 (at a stage boundary, none were spent).
    fn from(c: CheckpointV5) -> Self {
        let k = c.cursor;
        Checkpoint {
            case_toml: c.case_toml,
            origin: c.origin,
            cursor: Cursor {
                stage: k.stage,
                step: k.step,
                started: k.started,
                notes: k.notes,
                stage_wall_s: k.stage_wall_s,
                stage_cpu_s: 0.0,
                max_kinetic_energy: k.max_kinetic_energy,
                max_overlap_ratio: k.max_overlap_ratio,
                control: k.control,
            },
            summary_json: c.summary_json,
            particle_steps: c.particle_steps,
            elapsed_s: c.elapsed_s,
            files: c.files,
            backend: c.backend,
            stage_state: c.stage_state,
        }
    }
}

impl Checkpoint {
    pub fn summary(&self) -> Result<RunSummary> {
        serde_json::from_str(&self.summary_json).map_err(|e| GritError::CaseFile {
            path: FILE.into(),
            message: format!("the run summary does not read back: {e}"),
        })
    }
}

/// Remove the checkpoint of a finished run.
pub fn remove(dir: &Path) {
    let _ = std::fs::remove_file(path(dir));
}

#[cfg(test)]
mod tests {
    use super::*;

    fn v5(stage_state: Option<Vec<u8>>) -> CheckpointV5 {
        CheckpointV5 {
            case_toml: "[case]".into(),
            origin: "ch5".into(),
            cursor: CursorV5 {
                stage: 5,
                step: 0,
                started: false,
                notes: vec!["perforated".into()],
                stage_wall_s: 12.5,
                max_kinetic_energy: 1e-9,
                max_overlap_ratio: 0.01,
                control: ControlState::Consolidate { held: 3, last: 7 },
            },
            summary_json: "{}".into(),
            particle_steps: 4.5e9,
            elapsed_s: 3600.0,
            files: vec![("rings.csv".into(), 65)],
            backend: vec![1, 2, 3, 4],
            stage_state,
        }
    }

    fn write(dir: &Path, magic: &str, c: &CheckpointV5) {
        let f = std::fs::File::create(dir.join(SAMPLE)).unwrap();
        bincode::serialize_into(BufWriter::new(f), &(magic, c)).unwrap();
    }

    /// A sample written in format v5 (no stage CPU seconds in the cursor) reads back field
    /// by field; one inside a produce stage is refused in words, as is an unknown format.
    #[test]
    fn older_samples_read_at_a_stage_boundary() {
        let dir = tempfile::tempdir().unwrap();
        write(dir.path(), V5, &v5(None));
        let c = load_sample(dir.path()).unwrap();
        assert_eq!(
            (
                c.cursor.stage,
                c.cursor.notes.clone(),
                c.cursor.stage_wall_s
            ),
            (5, vec!["perforated".to_string()], 12.5)
        );
        assert_eq!(c.cursor.stage_cpu_s, 0.0);
        assert!(matches!(
            c.cursor.control,
            ControlState::Consolidate { held: 3, last: 7 }
        ));
        assert_eq!((c.particle_steps, c.elapsed_s), (4.5e9, 3600.0));
        assert_eq!(
            (c.backend, c.files),
            (vec![1, 2, 3, 4], vec![("rings.csv".to_string(), 65)])
        );
        write(dir.path(), V5, &v5(Some(vec![9])));
        let e = load_sample(dir.path()).err().unwrap().to_string();
        assert!(e.contains("inside a produce stage"), "{e}");
        write(dir.path(), "grit-checkpoint-v4", &v5(None));
        let e = load_sample(dir.path()).err().unwrap().to_string();
        assert!(e.contains("use the grit that wrote it"), "{e}");
    }
}
