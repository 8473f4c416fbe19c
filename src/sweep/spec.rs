//! The sweep file (TOML) and the list of runs it expands to.
//!
//! ```toml
//! [sweep]
//! name = "restitution"
//! base = "servo.toml"        # relative to the sweep file
//! mode = "grid"              # or "zip"
//!
//! [set]                      # fixed changes to every run (dotted keys, quoted when they have [])
//! "stages[1].max_steps" = 50000
//!
//! [[axes]]
//! key = "material.restitution"
//! values = [0.3, 0.5, 0.7]
//!
//! [[axes]]
//! key = "dem.dt"
//! log_range = { from = 5e-9, to = 2e-8, steps = 3 }
//!
//! [plot]
//! x = "material.restitution"
//! y = "final.porosity"
//! ```
use super::path::KeyPath;
use crate::case::Case;
use crate::error::{GritError, Result};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// Most runs one sweep may expand to (a guard against a typo such as `steps = 1e9`).
pub const MAX_RUNS: usize = 100_000;

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct SweepFile {
    sweep: SweepInfo,
    #[serde(default)]
    set: toml::Table,
    #[serde(default)]
    axes: Vec<AxisSpec>,
    plot: Option<PlotSpec>,
    #[serde(default)]
    slurm: SlurmSpec,
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct SweepInfo {
    name: String,
    /// The base case file, relative to the sweep file.
    base: PathBuf,
    #[serde(default)]
    mode: Mode,
}

/// How the axes combine.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Mode {
    /// Every combination (the first axis varies slowest).
    #[default]
    Grid,
    /// The i-th value of every axis together (all axes equally long).
    Zip,
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct AxisSpec {
    key: String,
    values: Option<Vec<toml::Value>>,
    range: Option<RangeSpec>,
    log_range: Option<RangeSpec>,
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RangeSpec {
    from: toml::Value,
    to: toml::Value,
    steps: i64,
}

/// The result plotted against an axis in sweep.png.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct PlotSpec {
    /// An axis key.
    pub x: String,
    /// A result name from the manifest (`final.porosity`, `consolidate.stress`, ...).
    pub y: String,
}

/// Extra settings for `--slurm`.
#[derive(Clone, Debug, Default, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct SlurmSpec {
    /// Extra `#SBATCH` options, one per entry: `["--partition=short", "--time=01:00:00"]`.
    #[serde(default)]
    pub options: Vec<String>,
    /// CPUs per array task (and `grit run --threads`); default 1.
    pub cpus_per_task: Option<usize>,
}

/// One axis, expanded.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Axis {
    pub key: String,
    /// The values, as JSON (numbers, strings, booleans, lists).
    pub values: Vec<serde_json::Value>,
    /// Values given as a log range (the plot uses a log x axis).
    pub log: bool,
    #[serde(skip)]
    path: Option<KeyPath>,
    #[serde(skip)]
    toml_values: Vec<toml::Value>,
}

/// One run of the sweep: its id and the value of every axis.
#[derive(Clone, Debug)]
pub struct PlannedRun {
    pub index: usize,
    pub id: String,
    /// (axis key, value), in axis order.
    pub params: Vec<(String, serde_json::Value)>,
    /// The resolved case, as TOML text (written to the run's case.toml).
    pub case_text: String,
}

/// A parsed sweep file and its runs.
#[derive(Clone, Debug)]
pub struct Sweep {
    pub name: String,
    pub origin: String,
    pub base: PathBuf,
    pub mode: Mode,
    pub axes: Vec<Axis>,
    pub plot: Option<PlotSpec>,
    pub slurm: SlurmSpec,
    pub runs: Vec<PlannedRun>,
}

fn err(origin: &str, message: impl Into<String>) -> GritError {
    GritError::CaseFile {
        path: origin.to_string(),
        message: message.into(),
    }
}

fn number(v: &toml::Value) -> Option<f64> {
    match v {
        toml::Value::Integer(i) => Some(*i as f64),
        toml::Value::Float(f) => Some(*f),
        _ => None,
    }
}

fn expand_range(
    key: &str,
    r: &RangeSpec,
    log: bool,
) -> std::result::Result<Vec<toml::Value>, String> {
    let what = if log { "log_range" } else { "range" };
    let (from, to) = match (number(&r.from), number(&r.to)) {
        (Some(a), Some(b)) => (a, b),
        _ => {
            return Err(format!(
                "axes key `{key}`: {what}.from and {what}.to must be numbers"
            ))
        }
    };
    if !from.is_finite() || !to.is_finite() {
        return Err(format!(
            "axes key `{key}`: {what}.from and {what}.to must be finite"
        ));
    }
    if r.steps < 1 || r.steps as usize > MAX_RUNS {
        return Err(format!(
            "axes key `{key}`: {what}.steps = {}: must be in 1..={MAX_RUNS}",
            r.steps
        ));
    }
    if log && (from <= 0.0 || to <= 0.0) {
        return Err(format!(
            "axes key `{key}`: log_range.from = {from}, log_range.to = {to}: both must be > 0"
        ));
    }
    let n = r.steps as usize;
    let ints = matches!(r.from, toml::Value::Integer(_)) && matches!(r.to, toml::Value::Integer(_));
    let mut out = Vec::with_capacity(n);
    for i in 0..n {
        let t = if n == 1 {
            0.0
        } else {
            i as f64 / (n - 1) as f64
        };
        let x = if i == 0 {
            from
        } else if i + 1 == n {
            to
        } else if log {
            (from.ln() + t * (to.ln() - from.ln())).exp()
        } else {
            from + t * (to - from)
        };
        // 12 significant digits: 1e-8, not 9.999999999999982e-9.
        let x: f64 = format!("{x:.11e}").parse().unwrap_or(x);
        out.push(if ints {
            toml::Value::Integer(x.round() as i64)
        } else {
            toml::Value::Float(x)
        });
    }
    Ok(out)
}

/// Flatten a `[set]` table into (dotted key, value) pairs: nested tables merge key by key.
fn flatten(prefix: &str, t: &toml::Table, out: &mut Vec<(String, toml::Value)>) {
    for (k, v) in t {
        let key = if prefix.is_empty() {
            k.clone()
        } else {
            format!("{prefix}.{k}")
        };
        match v {
            toml::Value::Table(inner) if !inner.is_empty() => flatten(&key, inner, out),
            _ => out.push((key, v.clone())),
        }
    }
}

/// Width of the zero-padded run number.
pub fn id_width(n_runs: usize) -> usize {
    let digits = n_runs.saturating_sub(1).max(1).to_string().len();
    digits.max(4)
}

pub fn run_id(index: usize, width: usize) -> String {
    format!("run-{index:0width$}")
}

impl Sweep {
    /// Read a sweep file and its base case.
    pub fn load(path: &Path) -> Result<Sweep> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| GritError::io(format!("When reading sweep file {}", path.display()), e))?;
        let dir = path.parent().unwrap_or(Path::new("."));
        let origin = path.display().to_string();
        let file = parse_file(&text, &origin)?;
        let base = dir.join(&file.sweep.base);
        let base_text = std::fs::read_to_string(&base).map_err(|e| {
            err(
                &origin,
                format!(
                    "sweep.base = \"{}\": cannot read {}: {e}",
                    file.sweep.base.display(),
                    base.display()
                ),
            )
        })?;
        Sweep::build(file, &origin, base, &base_text)
    }

    /// Parse a sweep file from text, with the base case given as text (tests, fuzzing).
    pub fn from_toml(text: &str, origin: &str, base_text: &str) -> Result<Sweep> {
        let file = parse_file(text, origin)?;
        let base = file.sweep.base.clone();
        Sweep::build(file, origin, base, base_text)
    }

    fn build(file: SweepFile, origin: &str, base: PathBuf, base_text: &str) -> Result<Sweep> {
        let base_origin = base.display().to_string();
        // The base must itself be a valid case: a sweep of a broken case is a broken sweep.
        Case::from_toml(base_text, &base_origin)?;
        let base_doc: toml::Value =
            toml::from_str(base_text).map_err(|e| err(&base_origin, e.to_string()))?;

        if file.sweep.name.trim().is_empty() {
            return Err(err(origin, "sweep.name must not be empty"));
        }
        let mut sets = Vec::new();
        flatten("", &file.set, &mut sets);
        let mut set_paths = Vec::new();
        for (k, v) in sets {
            let p = KeyPath::parse(&k).map_err(|e| err(origin, format!("set.\"{k}\": {e}")))?;
            set_paths.push((p, v));
        }

        let mut axes = Vec::new();
        for (i, a) in file.axes.iter().enumerate() {
            let path = KeyPath::parse(&a.key)
                .map_err(|e| err(origin, format!("axes[{i}].key = \"{}\": {e}", a.key)))?;
            if axes.iter().any(|b: &Axis| b.key == a.key) {
                return Err(err(
                    origin,
                    format!("axes[{i}].key = \"{}\": the key is swept twice", a.key),
                ));
            }
            let given = [a.values.is_some(), a.range.is_some(), a.log_range.is_some()];
            if given.iter().filter(|g| **g).count() != 1 {
                return Err(err(
                    origin,
                    format!("axes[{i}] (key \"{}\"): give exactly one of `values`, `range`, `log_range`", a.key),
                ));
            }
            let (vals, log) = if let Some(v) = &a.values {
                if v.is_empty() {
                    return Err(err(
                        origin,
                        format!("axes[{i}].values (key \"{}\"): must not be empty", a.key),
                    ));
                }
                (v.clone(), false)
            } else if let Some(r) = &a.range {
                (
                    expand_range(&a.key, r, false)
                        .map_err(|e| err(origin, format!("axes[{i}]: {e}")))?,
                    false,
                )
            } else {
                let r = a.log_range.as_ref().expect("one of the three");
                (
                    expand_range(&a.key, r, true)
                        .map_err(|e| err(origin, format!("axes[{i}]: {e}")))?,
                    true,
                )
            };
            // A key that is not in the case format is a typo in the sweep, not a failing run.
            let mut probe = base_doc.clone();
            path.set(&mut probe, vals[0].clone())
                .map_err(|e| err(origin, format!("axes[{i}].key = \"{}\": {e}", a.key)))?;
            if let Err(e) = probe.try_into::<Case>() {
                let m = e.to_string();
                if m.contains("unknown field") {
                    return Err(err(
                        origin,
                        format!(
                            "axes[{i}].key = \"{}\": not a key of the case format ({})",
                            a.key,
                            m.trim()
                        ),
                    ));
                }
            }
            let json = vals
                .iter()
                .map(|v| serde_json::to_value(v).unwrap_or(serde_json::Value::Null))
                .collect();
            axes.push(Axis {
                key: a.key.clone(),
                values: json,
                log,
                path: Some(path),
                toml_values: vals,
            });
        }
        if axes.is_empty() {
            return Err(err(origin, "no [[axes]]: a sweep needs at least one axis"));
        }

        // The combinations, as value indices per axis.
        let combos: Vec<Vec<usize>> = match file.sweep.mode {
            Mode::Zip => {
                let n = axes[0].values.len();
                if let Some(b) = axes.iter().find(|a| a.values.len() != n) {
                    return Err(err(
                        origin,
                        format!(
                            "sweep.mode = \"zip\": axis \"{}\" has {} values and axis \"{}\" has {}; zipped axes must be equally long",
                            axes[0].key,
                            n,
                            b.key,
                            b.values.len()
                        ),
                    ));
                }
                (0..n).map(|i| vec![i; axes.len()]).collect()
            }
            Mode::Grid => {
                let mut total: usize = 1;
                for a in &axes {
                    total = total
                        .checked_mul(a.values.len())
                        .filter(|t| *t <= MAX_RUNS)
                        .ok_or_else(|| {
                            err(origin, format!("the grid has more than {MAX_RUNS} runs"))
                        })?;
                }
                let mut out = Vec::with_capacity(total);
                for mut k in 0..total {
                    let mut idx = vec![0; axes.len()];
                    for (j, a) in axes.iter().enumerate().rev() {
                        idx[j] = k % a.values.len();
                        k /= a.values.len();
                    }
                    out.push(idx);
                }
                out
            }
        };

        let width = id_width(combos.len());
        let mut runs = Vec::with_capacity(combos.len());
        for (index, idx) in combos.iter().enumerate() {
            let id = run_id(index, width);
            let mut doc = base_doc.clone();
            for (p, v) in &set_paths {
                p.set(&mut doc, v.clone())
                    .map_err(|e| err(origin, format!("set.\"{p}\": {e}")))?;
            }
            // Each run names itself in its summary.json.
            let name = format!("{}/{id}", file.sweep.name);
            if let Some(t) = doc.get_mut("case").and_then(|c| c.as_table_mut()) {
                t.insert("name".into(), toml::Value::String(name));
            }
            let mut params = Vec::new();
            for (a, &i) in axes.iter().zip(idx) {
                let path = a.path.as_ref().expect("parsed above");
                path.set(&mut doc, a.toml_values[i].clone())
                    .map_err(|e| err(origin, format!("axis \"{}\": {e}", a.key)))?;
                params.push((a.key.clone(), a.values[i].clone()));
            }
            let case_text = toml::to_string(&doc)
                .map_err(|e| err(origin, format!("{id}: cannot write the case: {e}")))?;
            runs.push(PlannedRun {
                index,
                id,
                params,
                case_text,
            });
        }

        if let Some(p) = &file.plot {
            if !axes.iter().any(|a| a.key == p.x) {
                return Err(err(
                    origin,
                    format!(
                        "plot.x = \"{}\": not one of the axes ({})",
                        p.x,
                        axes.iter()
                            .map(|a| a.key.as_str())
                            .collect::<Vec<_>>()
                            .join(", ")
                    ),
                ));
            }
        }
        if file.slurm.cpus_per_task == Some(0) {
            return Err(err(origin, "slurm.cpus_per_task = 0: must be >= 1"));
        }
        Ok(Sweep {
            name: file.sweep.name,
            origin: origin.to_string(),
            base,
            mode: file.sweep.mode,
            axes,
            plot: file.plot,
            slurm: file.slurm,
            runs,
        })
    }

    /// Parameters of every run, as (key, value) maps (for the manifest).
    pub fn params_of(&self, index: usize) -> BTreeMap<String, serde_json::Value> {
        self.runs[index].params.iter().cloned().collect()
    }
}

fn parse_file(text: &str, origin: &str) -> Result<SweepFile> {
    toml::from_str(text).map_err(|e| {
        let msg = e.message().to_string();
        let message = match e.span() {
            Some(span) => {
                let line = text[..span.start.min(text.len())].matches('\n').count() + 1;
                format!("line {line}: {msg}")
            }
            None => msg,
        };
        err(origin, message)
    })
}

#[cfg(test)]
mod test {
    use super::*;

    const BASE: &str = r#"
[case]
name = "two"
[material]
youngs_modulus = 7e10
poisson_ratio = 0.3
density = 2500.0
restitution = 0.5
friction = 0.3
[particles]
list = [ { position = [0.0, 0.0, 1e-3], radius = 1e-4 } ]
[container]
kind = "none"
[[stages]]
kind = "run"
steps = 10
"#;

    fn sweep(axes: &str, mode: &str) -> Result<Sweep> {
        Sweep::from_toml(
            &format!("[sweep]\nname = \"t\"\nbase = \"b.toml\"\nmode = \"{mode}\"\n{axes}"),
            "t.toml",
            BASE,
        )
    }

    #[test]
    fn grid_is_the_product_with_the_first_axis_slowest() {
        let s = sweep(
            "[[axes]]\nkey = \"material.restitution\"\nvalues = [0.3, 0.6]\n[[axes]]\nkey = \"stages[0].steps\"\nrange = { from = 10, to = 30, steps = 3 }\n",
            "grid",
        )
        .unwrap();
        assert_eq!(s.runs.len(), 6);
        let p: Vec<(f64, i64)> = s
            .runs
            .iter()
            .map(|r| {
                (
                    r.params[0].1.as_f64().unwrap(),
                    r.params[1].1.as_i64().unwrap(),
                )
            })
            .collect();
        assert_eq!(
            p,
            vec![
                (0.3, 10),
                (0.3, 20),
                (0.3, 30),
                (0.6, 10),
                (0.6, 20),
                (0.6, 30)
            ]
        );
        let c: toml::Value = toml::from_str(&s.runs[4].case_text).unwrap();
        assert_eq!(c["material"]["restitution"].as_float(), Some(0.6));
        assert_eq!(c["stages"][0]["steps"].as_integer(), Some(20));
        assert_eq!(c["case"]["name"].as_str(), Some("t/run-0004"));
        Case::from_toml(&s.runs[4].case_text, "run").unwrap();
    }

    #[test]
    fn zip_pairs_values_and_log_range_is_geometric() {
        let s = sweep(
            "[[axes]]\nkey = \"material.restitution\"\nrange = { from = 0.2, to = 0.8, steps = 4 }\n[[axes]]\nkey = \"dem.dt\"\nlog_range = { from = 1e-9, to = 1e-6, steps = 4 }\n",
            "zip",
        )
        .unwrap();
        assert_eq!(s.runs.len(), 4);
        let dt: Vec<f64> = s
            .runs
            .iter()
            .map(|r| r.params[1].1.as_f64().unwrap())
            .collect();
        for (got, want) in dt.iter().zip([1e-9, 1e-8, 1e-7, 1e-6]) {
            assert!((got / want - 1.0).abs() < 1e-12, "{got} vs {want}");
        }
        assert!((s.runs[2].params[0].1.as_f64().unwrap() - 0.6).abs() < 1e-12);
        assert!(s.axes[1].log && !s.axes[0].log);
    }

    #[test]
    fn sweep_errors_name_the_key() {
        let cases = [
            ("[[axes]]\nkey = \"material.restitutoin\"\nvalues = [1.0]\n", "grid", "not a key of the case format"),
            ("[[axes]]\nkey = \"stages[3].steps\"\nvalues = [1]\n", "grid", "has 1 entries"),
            ("[[axes]]\nkey = \"dem.dt\"\nvalues = []\n", "grid", "must not be empty"),
            ("[[axes]]\nkey = \"dem.dt\"\nlog_range = { from = 0.0, to = 1.0, steps = 3 }\n", "grid", "both must be > 0"),
            ("[[axes]]\nkey = \"dem.dt\"\nrange = { from = 0.0, to = 1.0, steps = 0 }\n", "grid", "steps = 0"),
            ("[[axes]]\nkey = \"dem.dt\"\nvalues = [1.0]\nrange = { from = 0.0, to = 1.0, steps = 2 }\n", "grid", "exactly one of"),
            ("[[axes]]\nkey = \"dem.dt\"\nvalues = [1.0, 2.0]\n[[axes]]\nkey = \"dem.skin\"\nvalues = [1.0]\n", "zip", "equally long"),
            ("[[axes]]\nkey = \"dem.dt\"\nvalues = [1.0]\n[[axes]]\nkey = \"dem.dt\"\nvalues = [1.0]\n", "grid", "swept twice"),
            ("", "grid", "at least one axis"),
            ("[[axes]]\nkey = \"a\"\nrange = { from = 0, to = 1, steps = 400 }\n[[axes]]\nkey = \"b\"\nrange = { from = 0, to = 1, steps = 400 }\n", "grid", "not a key"),
            ("[[axes]]\nkey = \"dem.dt\"\nrange = { from = 0, to = 1, steps = 400 }\n[[axes]]\nkey = \"dem.skin\"\nrange = { from = 0, to = 1, steps = 400 }\n", "grid", "more than 100000 runs"),
            ("[[axes]]\nkey = \"dem.dt\"\nvalues = [1.0]\n[plot]\nx = \"dem.skin\"\ny = \"final.porosity\"\n", "grid", "plot.x"),
            ("[[axes]]\nkey = \"dem.dt\"\nvalues = [1.0]\n", "spiral", "unknown variant"),
        ];
        for (axes, mode, want) in cases {
            let e = sweep(axes, mode).unwrap_err().to_string();
            assert!(e.contains(want), "{axes}: expected `{want}`, got `{e}`");
            assert!(e.starts_with("t.toml"), "{e}");
        }
    }
}
