//! The fluid along the radius (two-phase production, thesis Ch. 7): per radial bin of the
//! sample, the void fraction and the injected fluid's share of the pore volume, over the
//! sample's height and in its upper and lower half (where buoyancy would take a light
//! injected fluid). The bins are the rings of rings.csv merged until one is at least a fluid
//! cell wide; a fluid cell belongs to the bin that holds its centre.
use super::rings::RingGeometry;
use crate::mesh::PolyMesh;

/// One bin of the profile.
#[derive(Clone, Debug, PartialEq)]
pub struct FluidRingRow {
    pub bin: usize,
    pub r_inner: f64,
    pub r_outer: f64,
    /// Fluid cells whose centre is in the bin (and within the sample's height).
    pub cells: usize,
    /// Σ ε V / Σ V.
    pub eps: f64,
    /// Σ ε V: the bin's pore volume [m³].
    pub pore_volume: f64,
    /// Σ α ε V / Σ ε V: the injected fluid's share of the bin's pore volume.
    pub injected: f64,
    /// The same over the cells above and below the sample's mid-height.
    pub injected_upper: f64,
    pub injected_lower: f64,
}

pub const FLUID_RINGS_HEADER: &str =
    "time,bin,r_inner,r_outer,cells,eps,pore_volume,injected,injected_upper,injected_lower";

/// Width of the profile's bins: `geo.width` times the smallest whole number that makes it at
/// least the fluid mesh's mean cell size (V/n)^(1/3).
pub fn bin_width(geo: &RingGeometry, mesh: &PolyMesh) -> f64 {
    let n = mesh.n_cells().max(1) as f64;
    let cell = (mesh.cell_volumes.iter().sum::<f64>() / n).cbrt();
    geo.width * (cell / geo.width - 1e-9).ceil().max(1.0)
}

/// The profile of ε and α (the injected fluid's fraction) per cell of `mesh` over the sample
/// of `geo` (its axis at x = y = 0).
pub fn fluid_ring_stats(
    geo: &RingGeometry,
    mesh: &PolyMesh,
    eps: &[f64],
    alpha: &[f64],
) -> Vec<FluidRingRow> {
    let width = bin_width(geo, mesh);
    let bins = RingGeometry { width, ..*geo };
    let nb = bins.count();
    let z_mid = 0.5 * (geo.z_bottom + geo.z_top);
    // Per bin: cells, Σ V, Σ ε V, Σ α ε V and Σ ε V, Σ α ε V of the upper and lower half.
    let mut cells = vec![0usize; nb];
    let mut v = vec![0.0; nb];
    let mut ev = vec![0.0; nb];
    let mut aev = vec![0.0; nb];
    let mut half = vec![[0.0f64; 4]; nb];
    for c in 0..mesh.n_cells() {
        let x = mesh.cell_centres[c];
        let rho = (x[0] * x[0] + x[1] * x[1]).sqrt();
        if x[2] < geo.z_bottom || x[2] > geo.z_top {
            continue;
        }
        // Cells whose centre lies outside the sample radius (a mesh's outer layer) count in
        // the outermost bin.
        let k = ((rho / width) as usize).min(nb - 1);
        let vol = mesh.cell_volumes[c];
        let (e, a) = (eps[c] * vol, alpha[c] * eps[c] * vol);
        cells[k] += 1;
        v[k] += vol;
        ev[k] += e;
        aev[k] += a;
        let h = if x[2] >= z_mid { 0 } else { 2 };
        half[k][h] += e;
        half[k][h + 1] += a;
    }
    let ratio = |a: f64, b: f64| if b > 0.0 { a / b } else { f64::NAN };
    (0..nb)
        .map(|k| FluidRingRow {
            bin: k + 1,
            r_inner: k as f64 * width,
            r_outer: ((k + 1) as f64 * width).min(geo.radius),
            cells: cells[k],
            eps: ratio(ev[k], v[k]),
            pore_volume: ev[k],
            injected: ratio(aev[k], ev[k]),
            injected_upper: ratio(half[k][1], half[k][0]),
            injected_lower: ratio(half[k][3], half[k][2]),
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::box_mesh;

    /// A box of 8 x 8 x 2 cells, 4 mm wide and 1 mm high, centred on the axis, rings 0.3 mm: the bins hold the
    /// cells whose centres are in them, and the sums are the volume-weighted means computed
    /// here cell by cell (an independent loop over the same cells).
    #[test]
    fn bins_hold_the_volume_weighted_means_of_their_cells() {
        let m = box_mesh([-2e-3, -2e-3, 0.0], [2e-3, 2e-3, 1e-3], [8, 8, 2]).unwrap();
        let geo = RingGeometry {
            width: 0.3e-3,
            radius: 2e-3,
            z_bottom: 0.0,
            z_top: 1e-3,
        };
        // Cells 0.5 mm wide: bins of 2 rings, 0.6 mm.
        assert!((bin_width(&geo, &m) - 0.6e-3).abs() < 1e-15);
        let eps: Vec<f64> = (0..m.n_cells())
            .map(|c| 0.3 + 0.01 * (c % 7) as f64)
            .collect();
        // Gas in the upper layer of the outer cells only.
        let alpha: Vec<f64> = (0..m.n_cells())
            .map(|c| {
                let x = m.cell_centres[c];
                if x[2] > 0.5e-3 && x[0].hypot(x[1]) > 1.5e-3 {
                    1.0
                } else {
                    0.0
                }
            })
            .collect();
        let rows = fluid_ring_stats(&geo, &m, &eps, &alpha);
        assert_eq!(rows.len(), 4);
        assert_eq!(rows.iter().map(|r| r.cells).sum::<usize>(), m.n_cells());
        for r in &rows {
            let mine: Vec<usize> = (0..m.n_cells())
                .filter(|&c| {
                    let x = m.cell_centres[c];
                    let rho = x[0].hypot(x[1]);
                    rho >= r.r_inner && (rho < r.r_outer || r.bin == rows.len())
                })
                .collect();
            assert_eq!(mine.len(), r.cells, "bin {}", r.bin);
            let ev: f64 = mine.iter().map(|&c| eps[c] * m.cell_volumes[c]).sum();
            let v: f64 = mine.iter().map(|&c| m.cell_volumes[c]).sum();
            let aev: f64 = mine
                .iter()
                .map(|&c| alpha[c] * eps[c] * m.cell_volumes[c])
                .sum();
            assert!((r.eps - ev / v).abs() < 1e-14);
            assert!((r.pore_volume - ev).abs() < 1e-14 * ev);
            assert!((r.injected - aev / ev).abs() < 1e-14);
            assert!(
                r.injected_lower == 0.0,
                "bin {}: {}",
                r.bin,
                r.injected_lower
            );
        }
        // The outermost bin (1.8 mm out, corner cells beyond 2 mm included) is all gas in its
        // upper half; the innermost has none.
        assert!(
            (rows[3].injected_upper - 1.0).abs() < 1e-15,
            "{:?}",
            rows[3]
        );
        assert!((rows[3].injected - 0.5).abs() < 0.05, "{:?}", rows[3]);
        assert_eq!(rows[0].injected_upper, 0.0);
    }
}
