//! What a run writes to its output directory: summary.json (rewritten after every stage, so
//! it survives a failure), rings.csv, VTK particle, wall and fluid files with their ParaView
//! collections (particles.pvd, walls.pvd, fluid.pvd) and the time histories.
use super::paraview::{write_walls, Collection, WallScene};
use crate::error::{GritError, Result};
use crate::post::RingRow;
use serde::{Deserialize, Serialize};
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub struct StageSummary {
    pub stage: String,
    pub index: usize,
    /// "done" or the reason the run stopped.
    pub status: String,
    pub end_time: f64,
    pub steps: u64,
    pub wall_clock_s: f64,
    /// CPU seconds of grit's own process in the stage, all its threads (a LIGGGHTS worker's
    /// are not in it: its log has them).
    #[serde(default)]
    pub cpu_s: f64,
    /// Vertical stress on the top wall [Pa].
    pub stress: f64,
    pub top_wall_z: f64,
    /// Bulk porosity of the sample between the bottom and top walls.
    pub porosity: f64,
    pub particles: usize,
    pub bonds: u64,
    pub contacts: u64,
    pub coordination_number: f64,
    /// Mean N_b per size class (Table 5-3).
    pub class_n_b: Vec<f64>,
    pub rms_speed: f64,
    pub max_overlap_ratio: f64,
    /// Largest translational kinetic energy of the particles seen by the watchdog [J].
    pub max_kinetic_energy: f64,
    /// Notes from the stage (criterion met, warnings).
    pub notes: Vec<String>,
}

#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub struct RunSummary {
    pub case: String,
    pub backend: String,
    pub threads: usize,
    pub dt: f64,
    pub rayleigh_time: f64,
    pub dt_over_rayleigh: f64,
    pub particles: usize,
    pub stages: Vec<StageSummary>,
    /// Seconds per particle-step over the whole run.
    pub seconds_per_particle_step: f64,
    pub warnings: Vec<String>,
    /// Table 5-3: change of mean N_b per class over the perforation [%] (Eq. 5.4).
    pub perforation_delta_n_b_percent: Vec<f64>,
    /// The produce stage: fluid, mesh, produced sand, time shares (src/run/produce.rs).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub production: Option<super::production::ProductionSummary>,
    /// Work left out because the scene does not need it (src/run/skips.rs).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub skips: Option<super::skips::Skips>,
    /// The run directory whose end state (sample.bin) this run went on from (`grit run
    /// --from`): the stages before this run's first are that run's, and so are their rings.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub sample_from: Option<String>,
    pub status: String,
}

pub struct OutputDir {
    pub dir: PathBuf,
    rings: BufWriter<File>,
    histories: Option<BufWriter<File>>,
    contacts: Option<BufWriter<File>>,
    /// The ParaView collections of the VTK series under `vtk/`.
    particles_pvd: Collection,
    walls_pvd: Collection,
    fluid_pvd: Collection,
}

/// A CSV file with its header (`fresh`), or the one there opened for appending (a resumed run).
fn csv(path: &Path, header: &str, fresh: bool) -> Result<BufWriter<File>> {
    let f = if fresh {
        File::create(path)
    } else {
        std::fs::OpenOptions::new().append(true).open(path)
    };
    let mut w = f
        .map(BufWriter::new)
        .map_err(|e| GritError::io(format!("When opening {}", path.display()), e))?;
    if fresh {
        writeln!(w, "{header}").map_err(io(path))?;
    }
    Ok(w)
}

fn io(path: &Path) -> impl Fn(std::io::Error) -> GritError + '_ {
    move |e| GritError::io(format!("When writing {}", path.display()), e)
}

impl OutputDir {
    /// A new output directory.
    pub fn create(dir: &Path, particle_history: bool, contact_history: bool) -> Result<OutputDir> {
        std::fs::create_dir_all(dir.join("vtk"))
            .map_err(|e| GritError::io(format!("When creating {}", dir.display()), e))?;
        Self::open(dir, particle_history, contact_history, None)
    }

    /// The output directory of a resumed run (its CSV files already cut back to the
    /// checkpoint, which stands at simulated time `time`): the writers append, the ParaView
    /// collections keep their entries up to `time`.
    pub fn reopen(
        dir: &Path,
        particle_history: bool,
        contact_history: bool,
        time: f64,
    ) -> Result<OutputDir> {
        Self::open(dir, particle_history, contact_history, Some(time))
    }

    /// `resumed_at`: the checkpoint's time of a resumed run, None for a fresh one.
    fn open(
        dir: &Path,
        particle_history: bool,
        contact_history: bool,
        resumed_at: Option<f64>,
    ) -> Result<OutputDir> {
        let fresh = resumed_at.is_none();
        let rings = csv(
            &dir.join("rings.csv"),
            "time,stage,label,ring,r_inner,r_outer,count,porosity,n_b,n_c,n_t",
            fresh,
        )?;
        let histories = particle_history
            .then(|| {
                csv(
                    &dir.join("particle_history.csv"),
                    "time,id,x,y,z,vx,vy,vz,fx,fy,fz",
                    fresh,
                )
            })
            .transpose()?;
        let contacts = contact_history
            .then(|| {
                csv(
                    &dir.join("contact_history.csv"),
                    "time,id_a,id_b,overlap,normal_force,state",
                    fresh,
                )
            })
            .transpose()?;
        let collection = |name: &str| {
            let pvd = dir.join(name);
            match resumed_at {
                None => Collection::fresh(pvd),
                Some(t) => Collection::resumed(pvd, t),
            }
        };
        Ok(OutputDir {
            dir: dir.to_path_buf(),
            rings,
            histories,
            contacts,
            particles_pvd: collection("particles.pvd")?,
            walls_pvd: collection("walls.pvd")?,
            fluid_pvd: collection("fluid.pvd")?,
        })
    }

    /// Record the particle file `path` (`vtk/particles_*.vtk`) of simulated time `time` in
    /// particles.pvd, and write the walls as they stand beside it (`vtk/walls_*.vtk`, in
    /// walls.pvd).
    pub fn particles_written(&mut self, time: f64, path: &Path, walls: &WallScene) -> Result<()> {
        self.particles_pvd.add(time, path)?;
        let name = path.file_name().unwrap_or_default().to_string_lossy();
        let walls_path = path.with_file_name(name.replacen("particles_", "walls_", 1));
        write_walls(&walls_path, &format!("grit walls t={time:.6e}"), walls)?;
        self.walls_pvd.add(time, &walls_path)
    }

    /// Record the fluid file `path` (`vtk/fluid_*.vtk`) of simulated time `time` in fluid.pvd.
    pub fn fluid_written(&mut self, time: f64, path: &Path) -> Result<()> {
        self.fluid_pvd.add(time, path)
    }

    pub fn rings(&mut self, time: f64, stage: &str, label: &str, rows: &[RingRow]) -> Result<()> {
        let path = self.dir.join("rings.csv");
        for r in rows {
            writeln!(
                self.rings,
                "{time:.9e},{stage},{label},{},{:.6e},{:.6e},{},{:.6},{:.4},{:.4},{:.4}",
                r.ring, r.r_inner, r.r_outer, r.count, r.porosity, r.n_b, r.n_c, r.n_t
            )
            .map_err(io(&path))?;
        }
        self.rings.flush().map_err(io(&path))
    }

    pub fn particle_row(
        &mut self,
        time: f64,
        id: u64,
        x: [f64; 3],
        v: [f64; 3],
        f: [f64; 3],
    ) -> Result<()> {
        if let Some(w) = &mut self.histories {
            writeln!(
                w,
                "{time:.9e},{id},{:.12e},{:.12e},{:.12e},{:.9e},{:.9e},{:.9e},{:.9e},{:.9e},{:.9e}",
                x[0], x[1], x[2], v[0], v[1], v[2], f[0], f[1], f[2]
            )
            .map_err(io(&self.dir))?;
        }
        Ok(())
    }

    pub fn contact_row(
        &mut self,
        time: f64,
        a: u64,
        b: u64,
        overlap: f64,
        force: f64,
        state: &str,
    ) -> Result<()> {
        if let Some(w) = &mut self.contacts {
            writeln!(w, "{time:.9e},{a},{b},{overlap:.12e},{force:.12e},{state}")
                .map_err(io(&self.dir))?;
        }
        Ok(())
    }

    pub fn flush(&mut self) -> Result<()> {
        let dir = self.dir.clone();
        for w in [
            Some(&mut self.rings),
            self.histories.as_mut(),
            self.contacts.as_mut(),
        ]
        .into_iter()
        .flatten()
        {
            w.flush().map_err(io(&dir))?;
        }
        Ok(())
    }

    pub fn summary(&self, s: &RunSummary) -> Result<()> {
        let path = self.dir.join("summary.json");
        let tmp = self.dir.join("summary.json.tmp");
        let text = serde_json::to_string_pretty(s).expect("summary serialises");
        std::fs::write(&tmp, text).map_err(io(&tmp))?;
        std::fs::rename(&tmp, &path).map_err(io(&path))
    }
}
