use anyhow::{bail, Result};
use clap::{Args, ValueEnum};
use std::path::PathBuf;

#[derive(Clone, Copy, PartialEq, ValueEnum)]
pub enum Suite {
    /// Native DEM kernel: Hertz, JKR and WCM force-overlap curves against the analytic ones
    /// (sphere-sphere, equal and unequal radii, and sphere-wall), energy of an undamped Hertz
    /// collision, restitution of a pair and at a wall, 1 vs 2 threads bit-identical.
    Dem,
    /// Native fluid and model-A coupling: (a) fixed bed force balance and Ergun, (b) radial
    /// Darcy pressure profile, (c) settling velocity against Stokes (Eq. 6.4), (d) mesh
    /// convergence (Table 6-3).
    Fluid,
    /// Debian's LIGGGHTS + liggghts-ext vs the native kernel: (a) two-body force histories,
    /// (b) a small sample through all stages (needs the `liggghts` feature).
    Liggghts,
    /// The four backend pairs (native or LIGGGHTS DEM x native or OpenFOAM fluid), and
    /// LIGGGHTS on 2 MPI ranks with OpenFOAM, through one produce window from the same
    /// perforated sample: (a) positions, drag, pressure force and
    /// fluid fields against native+native over 5 coupling steps (1e-6 of scale); (b) with
    /// `--sample full`, produced mass, ring porosity and N_b after 0.3 ms within 3 x the spread
    /// of three native seeds (needs the `liggghts` and `openfoam` features).
    Coupled,
    /// Two-phase VOF: phase conservation and boundedness of the native VOF (dam break, porous
    /// flood); with the `openfoam` feature also the plugin and the native VOF against
    /// Debian's interFoam (dam break) and the plugin against the native solvers (porous bed,
    /// one phase, solid flux).
    Vof,
}

#[derive(Clone, Copy, PartialEq, ValueEnum)]
pub enum Sample {
    /// About 2000 particles (liggghts: every stage compared, about 2 min on 2 cores; in CI).
    Full,
    /// About 500 particles (liggghts: the perforation shatters it, so only consolidate and
    /// cement are compared).
    Ci,
    /// Only the two-body histories.
    None,
}

#[derive(Args)]
pub struct ValidateArgs {
    pub suite: Suite,
    /// liggghts: size of the sample of part (b); coupled: ci = about 1100 grains and the
    /// short window only, full = about 2200 grains with the long window and three seeds.
    #[arg(long, value_enum, default_value_t = Sample::Full)]
    pub sample: Sample,
    /// liggghts, coupled: folder for the runs and LIGGGHTS logs (default
    /// runs/validate-liggghts, runs/validate-coupled).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// coupled: start from the perforated sample a finished native run kept in this run
    /// directory (its sample.bin; e.g. the full-scale `grit run
    /// cases/thesis/ch5-perforation.toml`), instead of preparing a reduced one; needs --case.
    #[arg(long, requires = "case")]
    pub from: Option<PathBuf>,
    /// coupled, with --from: the case whose produce stage is the window (it must go on from
    /// the sample's stages, as for `grit run CASE --from DIR`).
    #[arg(long, requires = "from")]
    pub case: Option<PathBuf>,
    /// coupled, with --from: seconds of the produce window (default: the short window, 10
    /// coupling steps at N = 10).
    #[arg(long, requires = "from")]
    pub window: Option<f64>,
    /// vof: the CI sizes (24 x 24 dam break, 100 steps; 500-cell flood) instead of the full
    /// ones (the tutorial's 46 x 46 to t = 0.2 s; 2560-cell flood).
    #[arg(long)]
    pub reduced: bool,
}

pub fn main(a: ValidateArgs) -> Result<()> {
    let passed = match a.suite {
        Suite::Dem => {
            let report = grit::validate::dem::run_all();
            println!("{report}");
            report.passed()
        }
        Suite::Fluid => {
            let report = grit::validate::fluid::run_all()?;
            println!("{report}");
            report.passed()
        }
        Suite::Liggghts => return liggghts(&a),
        Suite::Coupled => return coupled(&a),
        Suite::Vof => vof(a.reduced)?,
    };
    if !passed {
        bail!("validation failed");
    }
    Ok(())
}

fn vof(reduced: bool) -> Result<bool> {
    use grit::validate::vof::VofValidationSize;
    let size = if reduced {
        VofValidationSize::REDUCED
    } else {
        VofValidationSize::FULL
    };
    let t0 = std::time::Instant::now();
    #[cfg(feature = "openfoam")]
    let report = grit::validate::openfoam::run_all(size)?;
    #[cfg(not(feature = "openfoam"))]
    let report = {
        eprintln!(
            "note: this build has no OpenFOAM support, so only the native checks run. For the \
             plugin against Debian's interFoam and the native solvers: apt-get install \
             openfoam=1912.200626-1+b1 libopenfoam=1912.200626-1+b1 bzip2, \
             sudo scripts/fetch-openfoam-headers.sh, cargo build --release --features openfoam"
        );
        grit::validate::vof::run_native(size)?
    };
    println!("{report}");
    println!("({:.1} s)", t0.elapsed().as_secs_f64());
    Ok(report.passed())
}

fn coupled(a: &ValidateArgs) -> Result<()> {
    use grit::validate::coupled as v;
    let dir = a.out.clone().unwrap_or_else(v::default_dir);
    let t0 = std::time::Instant::now();
    let (starts, runs, yardstick) = match (&a.from, &a.case) {
        (Some(from), Some(case_path)) => {
            let origin = case_path.display().to_string();
            let case = grit::case::Case::load(case_path)?;
            let (start, runs) = v::run_from_sample(&case, &origin, from, a.window, &dir)?;
            (vec![start], runs, v::Yardstick::Control)
        }
        _ => {
            let size = match a.sample {
                Sample::Full => v::Size::Full,
                Sample::Ci => v::Size::Ci,
                Sample::None => {
                    bail!("grit validate coupled has no sample-less form: --sample ci or full")
                }
            };
            let (starts, runs) = v::run_all(size, &dir)?;
            (starts, runs, v::Yardstick::Seeds)
        }
    };
    let (ra, ta) = v::short_report(&runs, &starts[0]);
    println!("{ta}");
    println!("{ra}\n");
    let mut ok = ra.passed();
    let stats = v::long_statistics(&runs, yardstick);
    let (rb, tb) = v::long_report(&stats, &runs, yardstick);
    println!("{tb}");
    if !stats.is_empty() {
        println!("{rb}");
        ok &= rb.passed();
    }
    let prep: Vec<String> = starts.iter().map(|s| format!("{:.1}", s.wall_s)).collect();
    println!(
        "({} grains; native preparation {} s; {:.1} s in all; runs in {})",
        starts[0].particles.len(),
        prep.join(" / "),
        t0.elapsed().as_secs_f64(),
        dir.display()
    );
    if !ok {
        bail!(
            "validation failed (runs and LIGGGHTS logs in {})",
            dir.display()
        );
    }
    Ok(())
}

#[cfg(feature = "liggghts")]
fn liggghts(a: &ValidateArgs) -> Result<()> {
    use grit::validate::liggghts as v;
    let dir = a.out.clone().unwrap_or_else(v::default_dir);
    std::fs::create_dir_all(&dir)?;
    let t0 = std::time::Instant::now();
    let results = v::two_particle(&dir.join("two-particle"))?;
    let (ra, ta) = v::two_particle_report(&results);
    println!("{ta}");
    println!("{ra}\n({:.1} s)\n", t0.elapsed().as_secs_f64());
    let mut ok = ra.passed();
    let size = match a.sample {
        Sample::Full => Some(v::SampleSize::Full),
        Sample::Ci => Some(v::SampleSize::Ci),
        Sample::None => None,
    };
    if let Some(size) = size {
        let t1 = std::time::Instant::now();
        let (native, lig) = v::sample_runs(size, &dir.join("sample"))?;
        let stats = v::sample_statistics(size, &native, &lig);
        let (rb, tb) = v::sample_report(&stats, &native, &lig);
        println!("{tb}");
        println!("{rb}\n({:.1} s)", t1.elapsed().as_secs_f64());
        ok &= rb.passed();
    }
    if !ok {
        bail!(
            "validation failed (runs and LIGGGHTS logs in {})",
            dir.display()
        );
    }
    Ok(())
}

#[cfg(not(feature = "liggghts"))]
fn liggghts(_a: &ValidateArgs) -> Result<()> {
    bail!(
        "this build has no LIGGGHTS support: build with `cargo build --release --features liggghts` \
         (and apt-get install liggghts libliggghts-dev libopenmpi-dev libclang-dev clang)"
    )
}
