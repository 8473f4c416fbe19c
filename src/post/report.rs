//! `grit report RUN_DIR`: the figures and tables a thesis reader looks for, from a run's own
//! files (its case, summary.json, rings.csv, sand.csv), into RUN_DIR/report/:
//! - `rings_porosity.png`, `rings_nb.png`: porosity (Eq. 5.6) and mean N_b per ring against
//!   the ring's mid radius, before the perforation, at full penetration, after it and after
//!   production (Figs. 5.5-5.7, 5.16), and the porosity change per ring (Table 5-4);
//! - `delta_nb.png`: the change of mean N_b per size class over the perforation (Eq. 5.4,
//!   Table 5-3);
//! - `sand.png`, `sand_classes.png`: cumulative produced sand against time, and the produced
//!   mass per size class at the end (Figs. 5.17-5.18, Table 6-4);
//! - two phases (Ch. 7): `cuts.png`, the injected fluid's cut of the produced fluid, the water
//!   cut and the outlet cells' α against time (Table 7-2); `fluid_rings.png`, the injected
//!   fluid's share of the pore volume along the radius at six times (fluid_rings.csv);
//! - `report.md`: the same numbers as tables (Tables 5-3, 5-4, the produced sand and the fluid
//!   along the radius at the end).
use super::plot::{line_plot, Series};
use crate::case::Case;
use crate::error::{GritError, Result};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// One row of rings.csv.
#[derive(Clone, Debug)]
struct Ring {
    stage: String,
    label: String,
    ring: usize,
    r_mid: f64,
    porosity: f64,
    n_b: f64,
}

/// The ring profiles a report compares: (name, stage, label).
const PROFILES: [(&str, &str, &str); 4] = [
    ("before perforation", "perforate", "start"),
    ("at full penetration", "perforate", "full_penetration"),
    ("after perforation", "perforate", "end"),
    ("after production", "produce", "end"),
];

fn bad(path: &Path, m: impl std::fmt::Display) -> GritError {
    GritError::CaseFile {
        path: path.display().to_string(),
        message: m.to_string(),
    }
}

fn read(path: &Path) -> Result<String> {
    std::fs::read_to_string(path).map_err(|e| {
        GritError::io(
            format!(
                "When reading {} (grit report needs a run directory written by grit run)",
                path.display()
            ),
            e,
        )
    })
}

/// The run's summary.json (rewritten after every stage), or for a run under way in its first
/// stage since `--from` the summary its checkpoint holds; with where the run stands when it
/// has a checkpoint (it is under way, or was cut off).
fn summary(run: &Path, case: &Case) -> Result<(serde_json::Value, Option<String>)> {
    let path = run.join("summary.json");
    let ckpt = crate::run::checkpoint::path(run);
    let c = match ckpt.exists() {
        true => Some(crate::run::checkpoint::load(run)?),
        false => None,
    };
    let at = c.as_ref().map(|c| {
        let stage = case.stages.get(c.cursor.stage).map_or("?", |s| s.name());
        format!(
            "stage {} ({stage}) at step {} (its checkpoint, {})",
            c.cursor.stage + 1,
            c.cursor.step,
            ckpt.display()
        )
    });
    let text = match c {
        Some(c) if !path.exists() => c.summary_json,
        _ => read(&path)?,
    };
    let v = serde_json::from_str(&text).map_err(|e| bad(&path, e))?;
    Ok((v, at))
}

/// The rows of a CSV file as (header, rows of fields), each row as long as the header. A
/// last line without its newline is one a running run is writing: left out.
fn csv(path: &Path) -> Result<(Vec<String>, Vec<Vec<String>>)> {
    let mut text = read(path)?;
    if !text.ends_with('\n') {
        text.truncate(text.rfind('\n').map_or(0, |i| i + 1));
    }
    let mut lines = text.lines();
    let header: Vec<String> = lines
        .next()
        .ok_or_else(|| bad(path, "empty file"))?
        .split(',')
        .map(str::to_string)
        .collect();
    let mut rows = Vec::new();
    for (i, l) in lines.enumerate().filter(|(_, l)| !l.is_empty()) {
        let row: Vec<String> = l.split(',').map(str::to_string).collect();
        if row.len() != header.len() {
            return Err(bad(
                path,
                format!(
                    "line {}: {} fields, the header has {}",
                    i + 2,
                    row.len(),
                    header.len()
                ),
            ));
        }
        rows.push(row);
    }
    Ok((header, rows))
}

fn number(path: &Path, s: &str) -> Result<f64> {
    s.parse()
        .map_err(|_| bad(path, format!("'{s}' is not a number")))
}

fn rings(path: &Path) -> Result<Vec<Ring>> {
    let (h, rows) = csv(path)?;
    let col = |name: &str| column(path, &h, name);
    let (st, la, ri, r0, r1, po, nb) = (
        col("stage")?,
        col("label")?,
        col("ring")?,
        col("r_inner")?,
        col("r_outer")?,
        col("porosity")?,
        col("n_b")?,
    );
    rows.iter()
        .map(|r| {
            Ok(Ring {
                stage: r[st].clone(),
                label: r[la].clone(),
                ring: number(path, &r[ri])? as usize,
                r_mid: 0.5 * (number(path, &r[r0])? + number(path, &r[r1])?),
                porosity: number(path, &r[po])?,
                n_b: number(path, &r[nb])?,
            })
        })
        .collect()
}

/// What `grit report` wrote.
pub struct Report {
    pub dir: PathBuf,
    pub files: Vec<String>,
}

/// Write the report of the run in `run`, a run of `case`, into `run/report/`.
pub fn write(run: &Path, case: &Case) -> Result<Report> {
    let dir = run.join("report");
    std::fs::create_dir_all(&dir)
        .map_err(|e| GritError::io(format!("When creating {}", dir.display()), e))?;
    let diameters_mm: Vec<f64> = case
        .particles
        .classes
        .iter()
        .map(|c| c.diameter * 1e3)
        .collect();
    let (summary, in_progress) = summary(run, case)?;
    let mut md = format!(
        "# Report of {}\n\nCase '{}' ({}), {} particles, status: {}.\n",
        run.display(),
        case.case.name,
        summary["case"].as_str().unwrap_or("?"),
        summary["particles"],
        summary["status"].as_str().unwrap_or("?")
    );
    if let Some(at) = in_progress {
        let _ = writeln!(
            md,
            "\nA run under way or cut off: {at}; the series are those written so far."
        );
    }
    let mut files = vec!["report.md".to_string()];

    // Rings: porosity and N_b against radius, per profile; a run that went on from another's
    // sample has the earlier stages' rings there.
    let mut all = rings(&run.join("rings.csv"))?;
    if let Some(from) = summary["sample_from"].as_str() {
        let path = Path::new(from).join("rings.csv");
        if path.is_file() {
            let _ = writeln!(md, "\nStages before this run's first: the run in {from}.");
            all.splice(0..0, rings(&path)?);
        } else {
            let _ = writeln!(
                md,
                "\nStages before this run's first came from another run's sample ({from}); its rings.csv is not there, so the profiles before production are missing."
            );
        }
    }
    let profiles: Vec<(&str, Vec<&Ring>)> = PROFILES
        .iter()
        .filter_map(|(name, stage, label)| {
            let rows: Vec<&Ring> = all
                .iter()
                .filter(|r| r.stage == *stage && r.label == *label)
                .collect();
            (!rows.is_empty()).then_some((*name, rows))
        })
        .collect();
    if !profiles.is_empty() {
        let series = |f: &dyn Fn(&Ring) -> f64| -> Vec<Series> {
            profiles
                .iter()
                .map(|(name, rows)| {
                    Series::line(*name, rows.iter().map(|r| (r.r_mid * 1e3, f(r))).collect())
                        .with_markers()
                })
                .collect()
        };
        line_plot(
            &dir.join("rings_porosity.png"),
            &format!("{}: ring porosity", case.case.name),
            "ring mid radius [mm]",
            "porosity [-]",
            &series(&|r| r.porosity),
        )?;
        line_plot(
            &dir.join("rings_nb.png"),
            &format!("{}: ring bond number", case.case.name),
            "ring mid radius [mm]",
            "mean N_b [-]",
            &series(&|r| r.n_b),
        )?;
        files.extend(["rings_porosity.png".into(), "rings_nb.png".into()]);
        let _ = write!(
            md,
            "\n## Rings (Table 5-4, Figs. 5.5-5.7)\n\n| ring | mid radius [mm] |"
        );
        for (name, _) in &profiles {
            let _ = write!(md, " porosity {name} | N_b {name} |");
        }
        let _ = write!(md, "\n|---|---|");
        for _ in &profiles {
            md.push_str("---|---|");
        }
        md.push('\n');
        for (k, r) in profiles[0].1.iter().enumerate() {
            let _ = write!(md, "| {} | {:.3} |", r.ring, r.r_mid * 1e3);
            for (_, rows) in &profiles {
                match rows.get(k) {
                    Some(q) => {
                        let _ = write!(md, " {:.4} | {:.3} |", q.porosity, q.n_b);
                    }
                    None => md.push_str(" | |"),
                }
            }
            md.push('\n');
        }
        // Table 5-4: the change against the first profile, as Eq. 5.4 for porosity.
        if profiles.len() > 1 {
            md.push_str("\n## Porosity change per ring (Table 5-4: 100 (φ - φ_0) / φ_0, φ_0 the first profile)\n\n| ring |");
            for (name, _) in &profiles[1..] {
                let _ = write!(md, " Δφ {name} [%] |");
            }
            md.push_str("\n|---|");
            for _ in &profiles[1..] {
                md.push_str("---|");
            }
            md.push('\n');
            for (k, r0) in profiles[0].1.iter().enumerate() {
                let _ = write!(md, "| {} |", r0.ring);
                for (_, rows) in &profiles[1..] {
                    match rows.get(k) {
                        Some(q) if r0.porosity > 0.0 => {
                            let _ = write!(
                                md,
                                " {:.1} |",
                                100.0 * (q.porosity - r0.porosity) / r0.porosity
                            );
                        }
                        _ => md.push_str(" |"),
                    }
                }
                md.push('\n');
            }
        }
    }

    // Table 5-3: N_b per class over the perforation.
    if let Some(dnb) = summary["perforation_delta_n_b_percent"].as_array() {
        let d: Vec<f64> = dnb.iter().filter_map(|v| v.as_f64()).collect();
        if d.len() == diameters_mm.len() && !d.is_empty() {
            line_plot(
                &dir.join("delta_nb.png"),
                &format!(
                    "{}: change of mean N_b over the perforation",
                    case.case.name
                ),
                "particle diameter [mm]",
                "change of mean N_b [%]",
                &[Series::line(
                    "Eq. 5.4",
                    diameters_mm
                        .iter()
                        .copied()
                        .zip(d.iter().copied())
                        .collect(),
                )
                .with_markers()],
            )?;
            files.push("delta_nb.png".into());
            md.push_str("\n## N_b per size class over the perforation (Table 5-3, Eq. 5.4)\n\n| d [mm] | change of mean N_b [%] |\n|---|---|\n");
            for (di, x) in diameters_mm.iter().zip(&d) {
                let _ = writeln!(md, "| {di:.3} | {x:.2} |");
            }
        }
    }

    // Produced sand.
    let sand_path = run.join("sand.csv");
    if sand_path.exists() {
        let (h, rows) = csv(&sand_path)?;
        let col = |name: &str| column(&sand_path, &h, name);
        let (tc, mc, dc) = (col("time")?, col("produced_mass")?, col("deleted_mass")?);
        let mass_cols: Vec<usize> = (0..h.len()).filter(|&i| h[i].starts_with("m_")).collect();
        let t0 = match rows.first() {
            Some(r) => number(&sand_path, &r[tc])?,
            None => 0.0,
        };
        let mut produced = Vec::new();
        let mut deleted = Vec::new();
        for r in &rows {
            let t = (number(&sand_path, &r[tc])? - t0) * 1e3;
            produced.push((t, number(&sand_path, &r[mc])? * 1e6));
            deleted.push((t, number(&sand_path, &r[dc])? * 1e6));
        }
        line_plot(
            &dir.join("sand.png"),
            &format!("{}: produced sand", case.case.name),
            "time in produce stage [ms]",
            "mass [mg]",
            &[
                Series::line("produced (zone + deleted)", produced.clone()),
                Series::line("deleted (escaped)", deleted),
            ],
        )?;
        files.push("sand.png".into());
        if let Some(last) = rows.last() {
            let per_class: Vec<f64> = mass_cols
                .iter()
                .map(|&i| number(&sand_path, &last[i]).map(|m| m * 1e6))
                .collect::<Result<_>>()?;
            if per_class.len() == diameters_mm.len() {
                line_plot(
                    &dir.join("sand_classes.png"),
                    &format!("{}: produced mass per size class", case.case.name),
                    "particle diameter [mm]",
                    "produced mass [mg]",
                    &[Series::line(
                        "at the end",
                        diameters_mm
                            .iter()
                            .copied()
                            .zip(per_class.iter().copied())
                            .collect(),
                    )
                    .with_markers()],
                )?;
                files.push("sand_classes.png".into());
            }
            let total: f64 = per_class.iter().sum();
            let _ = write!(
                md,
                "\n## Produced sand (Table 6-4)\n\n{:.4} mg in {:.4} ms of production.\n\n| d [mm] | mass [mg] | share [%] |\n|---|---|---|\n",
                produced.last().map_or(0.0, |p| p.1),
                produced.last().map_or(0.0, |p| p.0)
            );
            for (di, m) in diameters_mm.iter().zip(&per_class) {
                let share = if total > 0.0 { 100.0 * m / total } else { 0.0 };
                let _ = writeln!(md, "| {di:.3} | {m:.4} | {share:.1} |");
            }
        }
    }
    two_phase(run, &case.case.name, &dir, &mut md, &mut files)?;
    let path = dir.join("report.md");
    std::fs::write(&path, md)
        .map_err(|e| GritError::io(format!("When writing {}", path.display()), e))?;
    Ok(Report { dir, files })
}

/// Column `name` of a CSV header, or an error naming the file.
fn column(path: &Path, h: &[String], name: &str) -> Result<usize> {
    h.iter()
        .position(|c| c == name)
        .ok_or_else(|| bad(path, format!("no column '{name}'")))
}

/// The two-phase figures of a run with cuts.csv and fluid_rings.csv (either may be absent).
fn two_phase(
    run: &Path,
    name: &str,
    dir: &Path,
    md: &mut String,
    files: &mut Vec<String>,
) -> Result<()> {
    let cuts_path = run.join("cuts.csv");
    if cuts_path.is_file() {
        let (h, rows) = csv(&cuts_path)?;
        // The injected fluid's columns are named after it: <name>_cut, ...
        let injected = h
            .iter()
            .find_map(|c| c.strip_suffix("_cut_cumulative"))
            .filter(|n| *n != "water" && *n != "oil")
            .ok_or_else(|| bad(&cuts_path, "no '<injected>_cut_cumulative' column"))?
            .to_string();
        let cols = [
            (format!("{injected}_cut"), "injected cut, per step"),
            (
                format!("{injected}_cut_cumulative"),
                "injected cut, cumulative",
            ),
            (
                format!("alpha_{injected}_outlet_cells"),
                "alpha, outlet cells",
            ),
            ("water_cut_cumulative".to_string(), "water cut, cumulative"),
        ];
        let tc = column(&cuts_path, &h, "time_s")?;
        let mut series = Vec::new();
        for (c, label) in &cols {
            let i = column(&cuts_path, &h, c)?;
            let pts = rows
                .iter()
                .map(|r| {
                    Ok((
                        number(&cuts_path, &r[tc])? * 1e3,
                        number(&cuts_path, &r[i])?,
                    ))
                })
                .collect::<Result<Vec<_>>>()?;
            series.push(Series::line(*label, pts));
        }
        line_plot(
            &dir.join("cuts.png"),
            &format!("{name}: produced fluid ({injected} injected)"),
            "time in produce stage [ms]",
            "fraction [-]",
            &series,
        )?;
        files.push("cuts.png".into());
    }
    let rings_path = run.join("fluid_rings.csv");
    if !rings_path.is_file() {
        return Ok(());
    }
    let (h, rows) = csv(&rings_path)?;
    let [tc, bc, r0, r1, ec, ic, uc, lc] = [
        "time",
        "bin",
        "r_inner",
        "r_outer",
        "eps",
        "injected",
        "injected_upper",
        "injected_lower",
    ]
    .map(|c| column(&rings_path, &h, c));
    let (tc, bc, r0, r1, ec, ic, uc, lc) = (tc?, bc?, r0?, r1?, ec?, ic?, uc?, lc?);
    // The profiles, one per time.
    let mut profiles: Vec<(f64, Vec<[f64; 6]>)> = Vec::new();
    for r in &rows {
        let t = number(&rings_path, &r[tc])?;
        let row = [
            number(&rings_path, &r[bc])?,
            0.5 * (number(&rings_path, &r[r0])? + number(&rings_path, &r[r1])?),
            number(&rings_path, &r[ec])?,
            number(&rings_path, &r[ic])?,
            number(&rings_path, &r[uc])?,
            number(&rings_path, &r[lc])?,
        ];
        match profiles.last_mut() {
            Some((tp, v)) if *tp == t => v.push(row),
            _ => profiles.push((t, vec![row])),
        }
    }
    let Some((t_last, last)) = profiles.last() else {
        return Ok(());
    };
    let n = profiles.len();
    let picks: Vec<usize> = if n <= 6 {
        (0..n).collect()
    } else {
        (0..6).map(|k| k * (n - 1) / 5).collect()
    };
    let series: Vec<Series> = picks
        .iter()
        .map(|&k| {
            let (t, v) = &profiles[k];
            let pts = v
                .iter()
                .filter(|q| q[3].is_finite())
                .map(|q| (q[1] * 1e3, q[3]))
                .collect();
            Series::line(format!("t = {:.2} ms", t * 1e3), pts).with_markers()
        })
        .collect();
    line_plot(
        &dir.join("fluid_rings.png"),
        &format!("{name}: injected fluid along the radius"),
        "bin mid radius [mm]",
        "injected share of pore volume [-]",
        &series,
    )?;
    files.push("fluid_rings.png".into());
    let _ = write!(
        md,
        "\n## The fluid along the radius at t = {:.4} ms (fluid_rings.csv)\n\n| bin | mid radius [mm] | ε | injected | upper half | lower half |\n|---|---|---|---|---|---|\n",
        t_last * 1e3
    );
    for q in last {
        let _ = writeln!(
            md,
            "| {} | {:.3} | {:.4} | {:.4} | {:.4} | {:.4} |",
            q[0],
            q[1] * 1e3,
            q[2],
            q[3],
            q[4],
            q[5]
        );
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    #[test]
    fn a_line_being_written_is_left_out_and_a_short_row_is_an_error() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("sand.csv");
        std::fs::write(&p, "time,mass\n1,2\n3,4\n5,").unwrap();
        let (h, rows) = super::csv(&p).unwrap();
        assert_eq!(h, ["time", "mass"]);
        assert_eq!(rows, [["1", "2"], ["3", "4"]]);
        std::fs::write(&p, "time,mass\n1,2\n3\n5,6\n").unwrap();
        let e = super::csv(&p).unwrap_err().to_string();
        assert!(e.contains("sand.csv") && e.contains("line 3"), "{e}");
    }
}
