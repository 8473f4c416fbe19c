//! The sweep manifest: every run's parameters, status, exit reason, wall time and key results,
//! as manifest.json (the record `--resume` and `--collect` read back) and manifest.csv, both
//! rewritten atomically (write a temporary file, then rename) whenever a run changes state.
use super::spec::{Axis, Mode, PlotSpec, Sweep};
use crate::error::{GritError, Result};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::Path;

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Status {
    Pending,
    Running,
    Done,
    Failed,
    Interrupted,
}

impl Status {
    pub fn as_str(self) -> &'static str {
        match self {
            Status::Pending => "pending",
            Status::Running => "running",
            Status::Done => "done",
            Status::Failed => "failed",
            Status::Interrupted => "interrupted",
        }
    }
}

/// One run in the manifest.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct RunRecord {
    pub id: String,
    pub index: usize,
    /// The run's directory, relative to the sweep directory.
    pub dir: String,
    pub params: BTreeMap<String, serde_json::Value>,
    pub status: Status,
    /// "done", the run's summary.json status ("failed: ..."), or the tail of its stderr.
    pub reason: String,
    /// How many times the run was started.
    pub attempts: u32,
    pub exit_code: Option<i32>,
    /// Wall time of the last attempt [s].
    pub wall_s: Option<f64>,
    pub host: Option<String>,
    /// MPI rank that ran it (MPI sweeps).
    pub rank: Option<i32>,
    /// Key results from summary.json: `final.stress`, `final.porosity`, `final.bonds`,
    /// `final.coordination_number`, ..., the same per stage (`consolidate.porosity`), `dt`,
    /// `dt_over_rayleigh`, `seconds_per_particle_step`.
    pub results: BTreeMap<String, f64>,
    /// The stages that ran, by the labels the per-stage results use.
    #[serde(default)]
    pub stages: Vec<String>,
    /// FNV-1a hash of the run's resolved case.toml: `--resume` refuses a sweep whose base
    /// case or `[set]` changed since (same parameters, different runs).
    #[serde(default)]
    pub case_hash: String,
}

#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Manifest {
    pub sweep: String,
    pub sweep_file: String,
    pub base: String,
    pub mode: Mode,
    pub axes: Vec<Axis>,
    pub plot: Option<PlotSpec>,
    /// Seconds since the Unix epoch at the last rewrite.
    pub updated_unix_s: f64,
    pub runs: Vec<RunRecord>,
}

fn io(ctx: String) -> impl FnOnce(std::io::Error) -> GritError {
    move |e| GritError::io(ctx, e)
}

/// FNV-1a (64 bit) of a text, as 16 hex digits.
pub fn case_hash(text: &str) -> String {
    let mut h: u64 = 0xcbf29ce484222325;
    for b in text.bytes() {
        h ^= b as u64;
        h = h.wrapping_mul(0x100000001b3);
    }
    format!("{h:016x}")
}

/// Write `text` to `path` atomically: a reader sees the old file or the new one, never half.
pub fn write_atomic(path: &Path, text: &str) -> Result<()> {
    let name = path.file_name().and_then(|n| n.to_str()).unwrap_or("file");
    let tmp = path.with_file_name(format!(".{name}.tmp{}", std::process::id()));
    std::fs::write(&tmp, text).map_err(io(format!("When writing {}", tmp.display())))?;
    std::fs::rename(&tmp, path).map_err(io(format!(
        "When renaming {} to {}",
        tmp.display(),
        path.display()
    )))
}

/// CSV field, quoted when needed (RFC 4180).
pub fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

pub fn json_cell(v: &serde_json::Value) -> String {
    match v {
        serde_json::Value::String(s) => s.clone(),
        serde_json::Value::Number(n) if n.is_f64() => n.as_f64().map(num).unwrap_or_default(),
        other => other.to_string(),
    }
}

fn num_cell(x: Option<f64>) -> String {
    x.map(num).unwrap_or_default()
}

/// A number as the shortest text that reads back to it, in exponent form when small or large.
pub fn num(v: f64) -> String {
    if v == 0.0 || (1e-4..1e15).contains(&v.abs()) {
        format!("{v}")
    } else {
        format!("{v:e}")
    }
}

/// The results shown in manifest.csv (all of them go to summary.csv).
pub const KEY_RESULTS: [&str; 6] = [
    "final.stress",
    "final.porosity",
    "final.bonds",
    "final.coordination_number",
    "final.contacts",
    "final.particles",
];

impl Manifest {
    /// A fresh manifest with every run pending.
    pub fn new(sweep: &Sweep) -> Manifest {
        let runs = sweep
            .runs
            .iter()
            .map(|r| RunRecord {
                id: r.id.clone(),
                index: r.index,
                dir: format!("runs/{}", r.id),
                params: sweep.params_of(r.index),
                status: Status::Pending,
                reason: String::new(),
                attempts: 0,
                exit_code: None,
                wall_s: None,
                host: None,
                rank: None,
                results: BTreeMap::new(),
                stages: Vec::new(),
                case_hash: case_hash(&r.case_text),
            })
            .collect();
        Manifest {
            sweep: sweep.name.clone(),
            sweep_file: sweep.origin.clone(),
            base: sweep.base.display().to_string(),
            mode: sweep.mode,
            axes: sweep.axes.clone(),
            plot: sweep.plot.clone(),
            updated_unix_s: 0.0,
            runs,
        }
    }

    pub fn load(dir: &Path) -> Result<Manifest> {
        let path = dir.join("manifest.json");
        let text = std::fs::read_to_string(&path)
            .map_err(io(format!("When reading {}", path.display())))?;
        serde_json::from_str(&text).map_err(|e| GritError::CaseFile {
            path: path.display().to_string(),
            message: format!("not a grit sweep manifest: {e}"),
        })
    }

    /// Check that an existing manifest describes the same runs as the sweep file.
    pub fn check_matches(&self, sweep: &Sweep, dir: &Path) -> Result<()> {
        let fresh = Manifest::new(sweep);
        let differ = |what: String| {
            GritError::CaseFile {
            path: dir.join("manifest.json").display().to_string(),
            message: format!(
                "written for a different sweep ({what}); resume with the sweep file that made it, or use another --out"
            ),
        }
        };
        if self.runs.len() != fresh.runs.len() {
            return Err(differ(format!(
                "{} runs there, {} in {}",
                self.runs.len(),
                fresh.runs.len(),
                sweep.origin
            )));
        }
        for (a, b) in self.runs.iter().zip(&fresh.runs) {
            if a.id != b.id || a.params != b.params {
                return Err(differ(format!("{} has other parameters", a.id)));
            }
            if !a.case_hash.is_empty() && a.case_hash != b.case_hash {
                return Err(differ(format!(
                    "{}: the resolved case differs (base case or [set] changed)",
                    a.id
                )));
            }
        }
        Ok(())
    }

    pub fn count(&self, s: Status) -> usize {
        self.runs.iter().filter(|r| r.status == s).count()
    }

    fn axis_keys(&self) -> Vec<String> {
        self.axes.iter().map(|a| a.key.clone()).collect()
    }

    /// manifest.csv: one row per run.
    pub fn csv(&self) -> String {
        let axes = self.axis_keys();
        let mut s = String::new();
        let mut head = vec![
            "id",
            "status",
            "attempts",
            "exit_code",
            "wall_s",
            "host",
            "rank",
        ]
        .into_iter()
        .map(String::from)
        .collect::<Vec<_>>();
        head.extend(axes.iter().cloned());
        head.extend(KEY_RESULTS.iter().map(|k| k.to_string()));
        head.push("reason".into());
        s.push_str(
            &head
                .iter()
                .map(|h| csv_field(h))
                .collect::<Vec<_>>()
                .join(","),
        );
        s.push('\n');
        for r in &self.runs {
            let mut row = vec![
                r.id.clone(),
                r.status.as_str().into(),
                r.attempts.to_string(),
                r.exit_code.map(|c| c.to_string()).unwrap_or_default(),
                r.wall_s.map(|w| format!("{w:.3}")).unwrap_or_default(),
                r.host.clone().unwrap_or_default(),
                r.rank.map(|c| c.to_string()).unwrap_or_default(),
            ];
            row.extend(
                axes.iter()
                    .map(|k| r.params.get(k).map(json_cell).unwrap_or_default()),
            );
            row.extend(
                KEY_RESULTS
                    .iter()
                    .map(|k| num_cell(r.results.get(*k).copied())),
            );
            row.push(r.reason.clone());
            s.push_str(
                &row.iter()
                    .map(|c| csv_field(c))
                    .collect::<Vec<_>>()
                    .join(","),
            );
            s.push('\n');
        }
        s
    }

    /// Every result name that appears in any run, in a stable order: the run-wide ones, then
    /// `final.*`, then per stage in the order the stages ran, each in the order of
    /// [`STAGE_FIELDS`].
    pub fn result_keys(&self) -> Vec<String> {
        let mut stages: Vec<String> = Vec::new();
        for r in &self.runs {
            for st in &r.stages {
                if !stages.contains(st) {
                    stages.push(st.clone());
                }
            }
        }
        let order = |k: &str| -> (usize, usize, usize) {
            let (head, field) = k.split_once('.').unwrap_or(("", k));
            let f = STAGE_FIELDS
                .iter()
                .position(|x| *x == field)
                .unwrap_or(usize::MAX);
            if head.is_empty() {
                (0, 0, 0)
            } else if head == "final" {
                (1, 0, f)
            } else {
                (
                    2,
                    stages.iter().position(|s| s == head).unwrap_or(usize::MAX),
                    f,
                )
            }
        };
        let mut keys: Vec<String> = Vec::new();
        for r in &self.runs {
            for k in r.results.keys() {
                if !keys.contains(k) {
                    keys.push(k.clone());
                }
            }
        }
        // Stable sort: run-wide keys keep their first-seen order.
        keys.sort_by_key(|k| order(k));
        keys
    }

    /// summary.csv: every run with its parameters and every result.
    pub fn summary_csv(&self) -> String {
        let axes = self.axis_keys();
        let results = self.result_keys();
        let mut s = String::new();
        let mut head: Vec<String> = vec!["id".into(), "status".into(), "wall_s".into()];
        head.extend(axes.iter().cloned());
        head.extend(results.iter().cloned());
        s.push_str(
            &head
                .iter()
                .map(|h| csv_field(h))
                .collect::<Vec<_>>()
                .join(","),
        );
        s.push('\n');
        for r in &self.runs {
            let mut row = vec![
                r.id.clone(),
                r.status.as_str().to_string(),
                r.wall_s.map(|w| format!("{w:.3}")).unwrap_or_default(),
            ];
            row.extend(
                axes.iter()
                    .map(|k| r.params.get(k).map(json_cell).unwrap_or_default()),
            );
            row.extend(results.iter().map(|k| num_cell(r.results.get(k).copied())));
            s.push_str(
                &row.iter()
                    .map(|c| csv_field(c))
                    .collect::<Vec<_>>()
                    .join(","),
            );
            s.push('\n');
        }
        s
    }

    /// Rewrite manifest.json and manifest.csv atomically.
    pub fn write(&mut self, dir: &Path) -> Result<()> {
        self.updated_unix_s = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map(|d| d.as_secs_f64())
            .unwrap_or(0.0);
        let json = serde_json::to_string_pretty(self).expect("the manifest serialises");
        write_atomic(&dir.join("manifest.json"), &json)?;
        write_atomic(&dir.join("manifest.csv"), &self.csv())
    }

    /// One line: "6 runs: 5 done, 1 failed".
    pub fn tally(&self) -> String {
        let mut s = format!("{} runs:", self.runs.len());
        let mut first = true;
        for st in [
            Status::Done,
            Status::Failed,
            Status::Interrupted,
            Status::Running,
            Status::Pending,
        ] {
            let n = self.count(st);
            if n > 0 {
                let _ = write!(s, "{} {n} {}", if first { "" } else { "," }, st.as_str());
                first = false;
            }
        }
        s
    }
}

/// The per-stage numbers taken from summary.json.
pub const STAGE_FIELDS: [&str; 13] = [
    "stress",
    "porosity",
    "bonds",
    "contacts",
    "coordination_number",
    "particles",
    "top_wall_z",
    "rms_speed",
    "max_overlap_ratio",
    "steps",
    "end_time",
    "wall_clock_s",
    "cpu_s",
];

/// Key results of a run from its summary.json (as JSON, so that added fields do not break it).
/// The last stage that ran gives `final.*`; each stage gives `<stage>.*` (`<stage>#<i>` when a
/// stage kind appears twice).
pub fn results_from_summary(summary: &serde_json::Value) -> (BTreeMap<String, f64>, Vec<String>) {
    let mut out = BTreeMap::new();
    let mut labels = Vec::new();
    let mut put = |k: String, v: Option<f64>| {
        if let Some(x) = v.filter(|x| x.is_finite()) {
            out.insert(k, x);
        }
    };
    for k in [
        "dt",
        "rayleigh_time",
        "dt_over_rayleigh",
        "seconds_per_particle_step",
        "particles",
    ] {
        put(k.to_string(), summary.get(k).and_then(|v| v.as_f64()));
    }
    let stages = summary
        .get("stages")
        .and_then(|s| s.as_array())
        .cloned()
        .unwrap_or_default();
    let names: Vec<String> = stages
        .iter()
        .map(|s| {
            s.get("stage")
                .and_then(|n| n.as_str())
                .unwrap_or("stage")
                .to_string()
        })
        .collect();
    for (i, st) in stages.iter().enumerate() {
        let name = &names[i];
        let label = if names.iter().filter(|n| *n == name).count() > 1 {
            format!("{name}#{i}")
        } else {
            name.clone()
        };
        for f in STAGE_FIELDS {
            let v = st.get(f).and_then(|v| v.as_f64());
            put(format!("{label}.{f}"), v);
            if i + 1 == stages.len() {
                put(format!("final.{f}"), v);
            }
        }
        labels.push(label);
    }
    (out, labels)
}

#[cfg(test)]
mod test {
    use super::*;

    #[test]
    fn csv_quotes_commas_quotes_and_newlines() {
        assert_eq!(csv_field("a"), "a");
        assert_eq!(csv_field("a,b"), "\"a,b\"");
        assert_eq!(csv_field("say \"x\"\nok"), "\"say \"\"x\"\"\nok\"");
    }

    #[test]
    fn results_take_the_last_stage_as_final() {
        let s: serde_json::Value = serde_json::from_str(
            r#"{"dt": 1e-8, "particles": 2, "stages": [
                {"stage": "generate", "porosity": 0.6, "stress": 0.0},
                {"stage": "consolidate", "porosity": 0.45, "stress": 1e6, "bonds": 0}
            ]}"#,
        )
        .unwrap();
        let (r, stages) = results_from_summary(&s);
        assert_eq!(stages, vec!["generate", "consolidate"]);
        assert_eq!(r["final.porosity"], 0.45);
        assert_eq!(r["final.stress"], 1e6);
        assert_eq!(r["generate.porosity"], 0.6);
        assert_eq!(r["dt"], 1e-8);
        assert!(!r.contains_key("final.rms_speed"));
    }
}
