//! Model A's ∂ε/∂t from the solid phase's continuity (Eq. 3.13's partner,
//! ∂(1-ε)/∂t + ∇·((1-ε) U_s) = 0), for [`crate::fluid::VoidFractionRate::SolidFlux`]:
//! V_c ∂ε/∂t = Σ_f ((1-ε) U_s)_f · S_f, with (1-ε) U_s of the cells (the exchange's
//! particle-volume-weighted U_s) interpolated linearly to the internal faces. Smooth in time: it
//! follows the grains' velocities, not the instants their centres cross faces; the fluid
//! volume it removes from the domain equals the solid volume flux through the outlets.
use super::backend::CouplingFields;
use crate::mesh::PolyMesh;
use crate::vec3::*;

/// What a boundary face lets the grains do.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum SolidBoundary {
    /// No grain crosses it (inlet, slip or empty patch).
    Closed,
    /// A wall moving at this velocity carries its grains with it.
    Wall(Vec3),
    /// An outlet in a wall moving at this velocity: grains move with the wall and leave
    /// through it, outwards only.
    Outlet(Vec3),
}

/// ε_old = ε - Δt / V_c Σ_f ((1-ε) U_s)_f · S_f of `c` (boundary face b per `boundary(b)`).
pub fn eps_old(
    m: &PolyMesh,
    c: &CouplingFields,
    dt: f64,
    boundary: impl Fn(usize) -> SolidBoundary,
) -> Vec<f64> {
    let nif = m.n_internal_faces();
    let solid = |k: usize| scale(c.u_p_avg[k], 1.0 - c.eps[k]);
    let mut out = vec![0.0; m.n_cells()];
    for f in 0..nif {
        let (o, n, w) = (m.owner[f], m.neighbour[f], m.weights[f]);
        let q = dot(
            add(scale(solid(o), w), scale(solid(n), 1.0 - w)),
            m.face_areas[f],
        );
        out[o] += q;
        out[n] -= q;
    }
    for b in 0..m.n_boundary_faces() {
        let f = nif + b;
        let o = m.owner[f];
        let s = m.face_areas[f];
        out[o] += match boundary(b) {
            SolidBoundary::Closed => 0.0,
            SolidBoundary::Wall(uw) => dot(scale(uw, 1.0 - c.eps[o]), s),
            SolidBoundary::Outlet(uw) => {
                let wall = scale(uw, 1.0 - c.eps[o]);
                dot(wall, s) + dot(sub(solid(o), wall), s).max(0.0)
            }
        };
    }
    (0..m.n_cells())
        .map(|k| c.eps[k] - dt * out[k] / m.cell_volumes[k])
        .collect()
}
