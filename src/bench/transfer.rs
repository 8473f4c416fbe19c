//! What a coupled step on LIGGGHTS costs beyond LIGGGHTS's own steps, for `grit bench dem
//! --backend liggghts`: every N DEM steps grit gathers every atom from the worker's ranks,
//! computes the model-A exchange in Rust (locate, void fraction, forces) and scatters the
//! forces back. Measured on the bench's samples on each rank count: the DEM step, the
//! gather, the exchange (one thread, on a box mesh of cells 3 particle diameters wide,
//! Eq. 3.22) and the scatter; the share of gather + exchange + scatter in a coupling period
//! of N steps follows for N = 10 and 100. The fluid step is not in it: its cost scales with
//! the mesh, not the particles.
use crate::coupling::exchange::{Coupler, CouplingParams, FluidState, Particles};
use crate::dem::NativeDem;
use crate::error::Result;
use crate::mesh::hex_builder::box_mesh;
use serde::Serialize;
use std::time::Instant;

#[derive(Clone, Debug, Serialize)]
pub struct TransferRow {
    pub sample: String,
    pub particles: usize,
    pub ranks: usize,
    /// Wall seconds per DEM step of LIGGGHTS through grit's worker.
    pub step_s: f64,
    pub gather_s: f64,
    pub exchange_s: f64,
    pub scatter_s: f64,
    /// (gather + exchange + scatter) / (N step + gather + exchange + scatter) at N = 10, 100.
    pub share_n10: f64,
    pub share_n100: f64,
}

impl TransferRow {
    pub fn new(
        sample: &str,
        particles: usize,
        ranks: usize,
        step_s: f64,
        gather_s: f64,
        exchange_s: f64,
        scatter_s: f64,
    ) -> Self {
        let grit = gather_s + exchange_s + scatter_s;
        let share = |n: f64| grit / (n * step_s + grit);
        TransferRow {
            sample: sample.into(),
            particles,
            ranks,
            step_s,
            gather_s,
            exchange_s,
            scatter_s,
            share_n10: share(10.0),
            share_n100: share(100.0),
        }
    }
}

/// Wall seconds of one model-A exchange over `dem`'s particles (median of 3, after one
/// untimed call), on the calling thread's pool, in a fluid flowing at 1 mm/s.
pub fn exchange_seconds(dem: &NativeDem) -> Result<f64> {
    let p = &dem.particles;
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for (x, r) in p.x.iter().zip(&p.r) {
        for k in 0..3 {
            lo[k] = lo[k].min(x[k] - r);
            hi[k] = hi[k].max(x[k] + r);
        }
    }
    let d_max = 2.0 * p.r.iter().cloned().fold(0.0, f64::max);
    let n = [0, 1, 2].map(|k| (((hi[k] - lo[k]) / (3.0 * d_max)) as usize).max(1));
    let mesh = box_mesh(lo, hi, n)?;
    let cells = mesh.n_cells();
    let u = vec![[0.0, 0.0, 1e-3]; cells];
    let zero = vec![[0.0; 3]; cells];
    let fluid = FluidState {
        u: &u,
        grad_p: &zero,
        div_tau: &zero,
        rho: 1000.0,
        mu: 1e-3,
        mixture: None,
    };
    let mut coupler = Coupler::new(&mesh, CouplingParams::default());
    let particles = Particles {
        x: &p.x,
        v: &p.v,
        r: &p.r,
    };
    coupler.exchange(&mesh, particles, fluid);
    let mut t: Vec<f64> = (0..3)
        .map(|_| {
            let t0 = Instant::now();
            std::hint::black_box(coupler.exchange(&mesh, particles, fluid));
            t0.elapsed().as_secs_f64()
        })
        .collect();
    t.sort_by(f64::total_cmp);
    Ok(t[1])
}

pub fn print(rows: &[TransferRow]) {
    if rows.is_empty() {
        return;
    }
    println!(
        "\ncoupled step through grit's LIGGGHTS worker (wall seconds; exchange in Rust on 1 thread; fluid step not included)"
    );
    println!(
        "{:<34} {:>9} {:>5} {:>10} {:>10} {:>10} {:>10} {:>8} {:>8}",
        "sample",
        "particles",
        "ranks",
        "DEM step",
        "gather",
        "exchange",
        "scatter",
        "N=10",
        "N=100"
    );
    for r in rows {
        println!(
            "{:<34} {:>9} {:>5} {:>10.3e} {:>10.3e} {:>10.3e} {:>10.3e} {:>7.1}% {:>7.1}%",
            r.sample,
            r.particles,
            r.ranks,
            r.step_s,
            r.gather_s,
            r.exchange_s,
            r.scatter_s,
            100.0 * r.share_n10,
            100.0 * r.share_n100
        );
    }
    println!(
        "N=10, N=100: share of gather + exchange + scatter in a coupling period of N DEM steps"
    );
}
