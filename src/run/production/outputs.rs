//! What the produce stage writes: sand.csv, coupling.csv and (two phases) cuts.csv as the loop
//! goes; at the end sand_dimensionless.csv and sand_increments.csv (Eqs. 5.7-5.9),
//! rings_time.csv and the plots; the fluid VTK files; and its part of summary.json.
use super::{CouplingSample, Production, SandRow, TwoPhaseSummary};
use crate::coupling::adaptive::AdaptiveStats;
use crate::error::{GritError, Result};
use crate::post::fluid_rings::{fluid_ring_stats, FluidRingRow, FLUID_RINGS_HEADER};
use crate::post::plot::{line_plot, Series};
use crate::post::{RingGeometry, RingRow};
use serde::{Deserialize, Serialize};
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

/// What summary.json gets for a produce stage.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub struct ProductionSummary {
    /// `backend.fluid`: "native" or "openfoam".
    pub fluid_backend: String,
    pub fluid: String,
    pub rho_f: f64,
    pub nu_f: f64,
    pub inlet_velocity: f64,
    pub outlet_pressure: f64,
    pub mesh_cells: usize,
    pub mesh_counts: [usize; 4],
    pub outlet_radius: f64,
    pub outlet_area_mesh: f64,
    pub cell_check: String,
    pub dem_dt: f64,
    pub cfd_dt: f64,
    /// The last coupling interval N (fixed N, or the last one the adaptive rule picked).
    pub coupling_interval: u64,
    pub coupling_steps: u64,
    /// `fluid.coupling_interval = "adaptive"`: what the rule picked.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub adaptive: Option<AdaptiveStats>,

    pub duration: f64,
    /// The servo's target stress [Pa] (None: fixed top wall) and the largest distance of the
    /// top wall from the mesh top during the stage [m] (with the mesh following the wall: how
    /// far it moved within a coupling interval).
    pub overburden_stress: Option<f64>,
    pub max_wall_shift: f64,
    /// `fluid.mesh_follows_wall`; the sample volume the top wall's motion took off [m³]
    /// (loaded area x descent), and the fluid in through the inlet and out through the outlet
    /// over the stage [m³].
    pub mesh_follows_wall: bool,
    pub compaction_volume: f64,
    pub inlet_volume: f64,
    pub outlet_volume: f64,
    pub initial_particles: usize,
    pub initial_mass: f64,
    pub remaining_particles: usize,
    pub remaining_mass: f64,
    pub final_sand: SandRow,
    /// Diameters of the size classes [m] (the order of `final_sand.class_*`).
    pub class_diameters: Vec<f64>,
    /// Time of the last rise of the produced mass (t_end of Eq. 5.7), if any sand came out.
    pub t_end: Option<f64>,
    pub max_courant: f64,
    pub max_drag_balance: f64,
    /// Largest fluid speed and largest mean particle speed seen at a coupling step [m/s].
    pub max_u: f64,
    pub max_mean_particle_velocity: f64,
    /// Wall-clock seconds and shares of the stage.
    pub wall_s: f64,
    pub dem_s: f64,
    pub exchange_s: f64,
    pub fluid_s: f64,
    pub other_s: f64,
    /// Moving the grains out of the DEM backend's process and the forces in (LIGGGHTS's
    /// gathers, inside `dem_s`, and force scatters, inside `exchange_s`; 0 on native).
    pub transfer_s: f64,
    pub share_dem: f64,
    pub share_exchange: f64,
    pub share_fluid: f64,
    pub share_other: f64,
    /// Two-phase runs (`fluid.reservoir`): cuts, breakthrough, mobility ratio.
    pub two_phase: Option<TwoPhaseSummary>,
}

/// A CSV file being written, and its path for the messages.
struct CsvFile {
    path: PathBuf,
    w: BufWriter<File>,
}

impl CsvFile {
    fn create(path: PathBuf) -> Result<Self> {
        let w = csv(&path)?;
        Ok(CsvFile { path, w })
    }
    /// The file as a checkpoint left it (cut back to its length then), for more rows.
    fn append(path: PathBuf) -> Result<Self> {
        let f = std::fs::OpenOptions::new()
            .append(true)
            .open(&path)
            .map_err(|e| GritError::io(format!("When reopening {}", path.display()), e))?;
        Ok(CsvFile {
            path,
            w: BufWriter::new(f),
        })
    }
    /// Write with `f`; an error names the file.
    fn write(&mut self, f: impl FnOnce(&mut BufWriter<File>) -> std::io::Result<()>) -> Result<()> {
        f(&mut self.w).map_err(wr(&self.path))
    }
    fn flush(&mut self) -> Result<()> {
        self.write(|w| w.flush())
    }
}

/// The stage's time series: sand.csv, coupling.csv and (two phases) cuts.csv, written as the
/// loop goes, and the produced mass and the ring statistics over time, kept for the curves and
/// plots of the end. Times in the kept series are from the start of the stage.
pub(super) struct StageSeries {
    kept: KeptSeries,
    sand_csv: CsvFile,
    coupling_csv: CsvFile,
    cuts_csv: Option<CsvFile>,
    /// Two phases: fluid_rings.csv, the fluid along the radius at the ring series' times.
    fluid_rings_csv: Option<CsvFile>,
}

/// The series kept for the end of the stage (a checkpoint holds them).
#[derive(Clone, Serialize, Deserialize)]
pub(super) struct KeptSeries {
    t_start: f64,
    /// (t, produced mass, deleted mass).
    sand: Vec<(f64, f64, f64)>,
    rings: Vec<(f64, Vec<RingRow>)>,
}

impl StageSeries {
    /// The files in `dir` with their headers, for a stage starting at `t_start` with size
    /// classes of these diameters.
    pub(super) fn create(
        dir: &Path,
        t_start: f64,
        diameters: &[f64],
        prod: &Production,
    ) -> Result<Self> {
        let mut sand_csv = CsvFile::create(dir.join("sand.csv"))?;
        let mut h = String::from(
            "time,produced,produced_mass,deleted,deleted_mass,ever_produced,ever_produced_mass",
        );
        for d in diameters {
            h.push_str(&format!(",n_{:.3}mm", d * 1e3));
        }
        for d in diameters {
            h.push_str(&format!(",m_{:.3}mm", d * 1e3));
        }
        sand_csv.write(|w| writeln!(w, "{h}"))?;
        let cuts_csv = match prod.cuts_header() {
            Some(h) => {
                let mut c = CsvFile::create(dir.join("cuts.csv"))?;
                c.write(|w| write!(w, "{h}"))?;
                Some(c)
            }
            None => None,
        };
        let mut coupling_csv = CsvFile::create(dir.join("coupling.csv"))?;
        coupling_csv.write(|w| writeln!(w, "time,dem_step,outlet_velocity,jet_velocity,u_max,inlet_flux,outlet_flux,mean_particle_velocity,mean_drag,mean_pressure,mean_viscous,courant_mean,courant_max,n_outside,n_above,drag_balance,continuity,p_iterations,top_wall_z,top_stress,mean_drag_over_weight,max_uplift_over_weight,coupling_interval,swing_growth,swing_cosine"))?;
        let fluid_rings_csv = match prod.two_phase {
            Some(_) => Some(fluid_rings_csv(dir)?),
            None => None,
        };
        Ok(StageSeries {
            kept: KeptSeries {
                t_start,
                sand: Vec::new(),
                rings: Vec::new(),
            },
            sand_csv,
            coupling_csv,
            cuts_csv,
            fluid_rings_csv,
        })
    }

    /// The series of a checkpoint: its kept points, and the files in `dir` (cut back to the
    /// checkpoint) reopened for more rows.
    pub(super) fn reopen(dir: &Path, kept: KeptSeries, prod: &Production) -> Result<Self> {
        Ok(StageSeries {
            kept,
            sand_csv: CsvFile::append(dir.join("sand.csv"))?,
            coupling_csv: CsvFile::append(dir.join("coupling.csv"))?,
            cuts_csv: match prod.cuts_header() {
                Some(_) => Some(CsvFile::append(dir.join("cuts.csv"))?),
                None => None,
            },
            // A checkpoint of a grit that wrote no fluid_rings.csv goes on with a new one.
            fluid_rings_csv: match prod.two_phase {
                Some(_) if dir.join(FLUID_RINGS).is_file() => {
                    Some(CsvFile::append(dir.join(FLUID_RINGS))?)
                }
                Some(_) => Some(fluid_rings_csv(dir)?),
                None => None,
            },
        })
    }

    /// The simulated time the stage started at [s].
    pub(super) fn t_start(&self) -> f64 {
        self.kept.t_start
    }

    /// Flush the files (before a checkpoint records their lengths); the kept series.
    pub(super) fn flush(&mut self) -> Result<&KeptSeries> {
        for c in [self.cuts_csv.as_mut(), self.fluid_rings_csv.as_mut()]
            .into_iter()
            .flatten()
        {
            c.flush()?;
        }
        self.sand_csv.flush()?;
        self.coupling_csv.flush()?;
        Ok(&self.kept)
    }

    /// A row of sand.csv, and its point of the produced-mass series.
    pub(super) fn sand_row(&mut self, row: &SandRow) -> Result<()> {
        self.kept.sand.push((
            row.time - self.kept.t_start,
            row.produced_mass,
            row.deleted_mass,
        ));
        self.sand_csv.write(|w| write_sand_row(row, w))
    }

    /// The coupling.csv row of sample `s` and (two phases) the cuts.csv row of the last cut.
    pub(super) fn coupling_row(&mut self, s: &CouplingSample, prod: &Production) -> Result<()> {
        self.coupling_csv.write(|w| {
            writeln!(
                w,
                "{:.9e},{},{:.6e},{:.6e},{:.6e},{:.9e},{:.9e},{:.6e},{:.6e},{:.6e},{:.6e},{:.6e},{:.6e},{},{},{:.3e},{:.3e},{},{:.9e},{:.6e},{:.6e},{:.6e},{},{:.4},{:.4}",
                s.time, s.dem_step, s.outlet_velocity, s.jet_velocity, s.u_max, s.inlet_flux, s.outlet_flux,
                s.mean_particle_velocity, s.mean_drag, s.mean_pressure, s.mean_viscous,
                s.courant_mean, s.courant_max, s.n_outside, s.n_above, s.drag_balance,
                s.continuity, s.p_iterations, s.top_wall_z, s.top_stress,
                s.mean_drag_over_weight, s.max_uplift_over_weight, prod.interval, s.swing_growth, s.swing_cosine
            )
        })?;
        if let (Some(c), Some(row)) = (
            self.cuts_csv.as_mut(),
            prod.last_cut.and_then(|c| prod.cuts_row(&c)),
        ) {
            c.write(|w| write!(w, "{row}"))?;
        }
        Ok(())
    }

    /// The ring statistics at time `time`.
    /// Rows of fluid_rings.csv at `time` (two phases).
    pub(super) fn fluid_rings(&mut self, time: f64, rows: &[FluidRingRow]) -> Result<()> {
        let Some(c) = self.fluid_rings_csv.as_mut() else {
            return Ok(());
        };
        c.write(|w| {
            for r in rows {
                writeln!(
                    w,
                    "{time:.9e},{},{:.6e},{:.6e},{},{:.6e},{:.9e},{:.9e},{:.6e},{:.6e}",
                    r.bin,
                    r.r_inner,
                    r.r_outer,
                    r.cells,
                    r.eps,
                    r.pore_volume,
                    r.injected,
                    r.injected_upper,
                    r.injected_lower
                )?;
            }
            Ok(())
        })
    }

    pub(super) fn rings(&mut self, time: f64, rows: Vec<RingRow>) {
        self.kept.rings.push((time - self.kept.t_start, rows));
    }

    /// Flush the files, write the dimensionless curves, rings_time.csv and the plots into
    /// `dir`; t_end of Eq. 5.7 (from the start of the stage), if any sand came out.
    pub(super) fn finish(mut self, dir: &Path) -> Result<Option<f64>> {
        self.flush()?;
        let t_end = write_dimensionless(dir, &self.kept.sand)?;
        write_plots(dir, &self.kept.sand, &self.kept.rings)?;
        Ok(t_end)
    }
}

impl Production {
    /// The fluid along the radius of the sample `geo` (two phases; None for one).
    pub fn fluid_ring_rows(&self, geo: &RingGeometry) -> Option<Vec<FluidRingRow>> {
        self.fluid
            .alpha()
            .filter(|_| self.two_phase.is_some())
            .map(|a| fluid_ring_stats(geo, self.fluid.mesh(), &self.last_eps, a))
    }

    /// Fluid cells to a legacy VTK file.
    pub fn write_fluid_vtk(&self, path: &Path, title: &str) -> Result<()> {
        crate::post::vtk::write_fluid_cells(
            path,
            title,
            self.fluid.mesh(),
            &crate::post::vtk::FluidCellFields {
                eps: &self.last_eps,
                u: self.fluid.u(),
                p: self.fluid.p(),
                u_p: &self.last_us,
                alpha: self
                    .two_phase
                    .as_ref()
                    .zip(self.fluid.alpha())
                    .map(|(tp, a)| (tp.names[0].as_str(), a)),
            },
        )
    }
}

const FLUID_RINGS: &str = "fluid_rings.csv";

/// A new fluid_rings.csv in `dir`, with its header.
fn fluid_rings_csv(dir: &Path) -> Result<CsvFile> {
    let mut c = CsvFile::create(dir.join(FLUID_RINGS))?;
    c.write(|w| writeln!(w, "{FLUID_RINGS_HEADER}"))?;
    Ok(c)
}

fn csv(path: &Path) -> Result<BufWriter<File>> {
    File::create(path)
        .map(BufWriter::new)
        .map_err(|e| GritError::io(format!("When creating {}", path.display()), e))
}

fn wr(path: &Path) -> impl Fn(std::io::Error) -> GritError + '_ {
    move |e| GritError::io(format!("When writing {}", path.display()), e)
}

/// (t_end, cumulative curve, increments), each curve as (t_d, Mcum_d) points.
pub type DimensionlessCurves = (f64, Vec<(f64, f64)>, Vec<(f64, f64)>);

/// Eqs. 5.7-5.9: t_d = t / t_end, Mcum_d = M(t) / M(t_end) (the integral of the sand rate is
/// the produced mass), M_d^i = Mcum_d^i - Mcum_d^(i-1) on `bins` equal t_d intervals.
/// t_end is the time of the last rise of the produced mass. None when no sand came out.
pub fn dimensionless(rows: &[(f64, f64)], t0: f64, bins: usize) -> Option<DimensionlessCurves> {
    let mut t_end = None;
    let mut best = 0.0;
    for &(t, m) in rows {
        if m > best {
            best = m;
            t_end = Some(t);
        }
    }
    let t_end = t_end?;
    let m_end = rows
        .iter()
        .rev()
        .find(|r| r.0 <= t_end)
        .map(|r| r.1)
        .unwrap_or(best);
    let span = t_end - t0;
    if !(span > 0.0 && m_end > 0.0) {
        return None;
    }
    let curve: Vec<(f64, f64)> = rows
        .iter()
        .filter(|r| r.0 <= t_end)
        .map(|&(t, m)| ((t - t0) / span, m / m_end))
        .collect();
    let at = |td: f64| {
        curve
            .iter()
            .rev()
            .find(|c| c.0 <= td + 1e-12)
            .map(|c| c.1)
            .unwrap_or(0.0)
    };
    let inc = (1..=bins)
        .map(|i| {
            let td = i as f64 / bins as f64;
            (td, at(td) - at((i - 1) as f64 / bins as f64))
        })
        .collect();
    Some((t_end, curve, inc))
}

fn write_sand_row(row: &SandRow, w: &mut impl Write) -> std::io::Result<()> {
    write!(
        w,
        "{:.9e},{},{:.6e},{},{:.6e},{},{:.6e}",
        row.time,
        row.produced,
        row.produced_mass,
        row.deleted,
        row.deleted_mass,
        row.ever_produced,
        row.ever_produced_mass
    )?;
    for n in &row.class_count {
        write!(w, ",{n}")?;
    }
    for m in &row.class_mass {
        write!(w, ",{m:.6e}")?;
    }
    writeln!(w)
}

/// sand_dimensionless.csv (Eqs. 5.7-5.8) and sand_increments.csv (Eq. 5.9, ten t_d bins).
fn write_dimensionless(dir: &Path, sand: &[(f64, f64, f64)]) -> Result<Option<f64>> {
    let rows: Vec<(f64, f64)> = sand.iter().map(|s| (s.0, s.1)).collect();
    let p1 = dir.join("sand_dimensionless.csv");
    let p2 = dir.join("sand_increments.csv");
    let mut w1 = csv(&p1)?;
    let mut w2 = csv(&p2)?;
    writeln!(w1, "t_d,Mcum_d").map_err(wr(&p1))?;
    writeln!(w2, "t_d,M_d").map_err(wr(&p2))?;
    let res = dimensionless(&rows, 0.0, 10);
    let t_end = match &res {
        Some((t_end, curve, inc)) => {
            for (t, m) in curve {
                writeln!(w1, "{t:.6},{m:.6}").map_err(wr(&p1))?;
            }
            for (t, m) in inc {
                writeln!(w2, "{t:.2},{m:.6}").map_err(wr(&p2))?;
            }
            Some(*t_end)
        }
        None => None,
    };
    w1.flush().map_err(wr(&p1))?;
    w2.flush().map_err(wr(&p2))?;
    Ok(t_end)
}

/// sand.png, rings_porosity.png, rings_nb.png and rings_time.csv (the plotted ring series).
fn write_plots(dir: &Path, sand: &[(f64, f64, f64)], rings: &[(f64, Vec<RingRow>)]) -> Result<()> {
    let ms = |t: f64| t * 1e3;
    line_plot(
        &dir.join("sand.png"),
        "Produced sand",
        "time in produce stage [ms]",
        "mass [mg]",
        &[
            Series::line(
                "produced (zone + deleted)",
                sand.iter().map(|s| (ms(s.0), s.1 * 1e6)).collect(),
            ),
            Series::line(
                "deleted (escaped)",
                sand.iter().map(|s| (ms(s.0), s.2 * 1e6)).collect(),
            ),
        ],
    )?;
    let n_rings = rings.first().map(|r| r.1.len()).unwrap_or(0);
    let ring = |f: &dyn Fn(&RingRow) -> f64| -> Vec<Series> {
        (0..n_rings)
            .map(|k| {
                Series::line(
                    format!("ring {}", k + 1),
                    rings
                        .iter()
                        .map(|(t, rows)| (ms(*t), f(&rows[k])))
                        .collect(),
                )
            })
            .collect()
    };
    line_plot(
        &dir.join("rings_porosity.png"),
        "Ring porosity",
        "time in produce stage [ms]",
        "porosity [-]",
        &ring(&|r| r.porosity),
    )?;
    line_plot(
        &dir.join("rings_nb.png"),
        "Ring bond number N_b",
        "time in produce stage [ms]",
        "mean N_b [-]",
        &ring(&|r| r.n_b),
    )?;
    let p = dir.join("rings_time.csv");
    let mut w = csv(&p)?;
    writeln!(w, "time,ring,count,porosity,n_b,n_c,n_t").map_err(wr(&p))?;
    for (t, rows) in rings {
        for r in rows {
            writeln!(
                w,
                "{t:.9e},{},{},{:.6},{:.4},{:.4},{:.4}",
                r.ring, r.count, r.porosity, r.n_b, r.n_c, r.n_t
            )
            .map_err(wr(&p))?;
        }
    }
    w.flush().map_err(wr(&p))
}
