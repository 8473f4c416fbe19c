//! The outlet jet (module doc of `production`): fluid forces on the particles above the top
//! surface and outside the mesh. Over the hole the fluid is a plug flow of the outlet's mean
//! velocity Q_out / (π r_hole²), beside it fluid at rest; the particles get Di Felice drag and
//! buoyancy, and their reaction is not fed back to the fluid.
use super::Production;
use crate::coupling::di_felice;
use crate::dem::{DemBackend, Vec3};
use crate::fluid::vof_setup::Phases;
use std::f64::consts::PI;

impl Production {
    /// Fluid forces on the particles above the top surface and outside the mesh (outlet jet,
    /// module doc); the number of particles above the top surface outside the mesh.
    pub(super) fn outlet_jet_forces(
        &self,
        dem: &dyn DemBackend,
        cell: &[Option<usize>],
        forces: &mut [Vec3],
        drag: &mut [Vec3],
        pres: &mut [Vec3],
    ) -> usize {
        let (x, v, r) = (dem.positions(), dem.velocities(), dem.radii());
        let u_jet = self.fluid.patch_outflow("outlet").0
            / (PI * self.opening.hole_radius * self.opening.hole_radius);
        // The jet is the fluid that leaves: two phases, the mixture of the outlet cells.
        let (rho, mu) = match (self.fluid.phases(), &self.last_cut) {
            (Phases::Two(t), Some(c)) => {
                (t.rho(c.alpha1_outlet_cells), t.mu(c.alpha1_outlet_cells))
            }
            _ => (self.fluid.rho(), self.fluid.mu()),
        };
        let d_max = r.iter().cloned().fold(0.0, f64::max) * 2.0;
        let col = PI
            * self.opening.hole_radius
            * self.opening.hole_radius
            * self.delete_h
            * d_max.max(1e-30);
        let mut solid = 0.0;
        let mut above = Vec::new();
        let z_top = Self::z_wall(dem);
        for i in 0..x.len() {
            if x[i][2] > z_top && cell[i].is_none() {
                above.push(i);
                let rho_xy = (x[i][0].powi(2) + x[i][1].powi(2)).sqrt();
                if rho_xy < self.opening.hole_radius {
                    solid += 4.0 / 3.0 * PI * r[i].powi(3);
                }
            }
        }
        if !self.jet {
            return above.len();
        }
        let eps_jet = (1.0 - solid / col).clamp(self.params.eps_min, 1.0);
        for &i in &above {
            let rho_xy = (x[i][0].powi(2) + x[i][1].powi(2)).sqrt();
            let (u_f, eps) = if rho_xy < self.opening.hole_radius {
                ([0.0, 0.0, u_jet], eps_jet)
            } else {
                ([0.0; 3], 1.0)
            };
            let vp = 4.0 / 3.0 * PI * r[i].powi(3);
            let mut f = [0.0; 3];
            if self.params.drag {
                let ur = [u_f[0] - v[i][0], u_f[1] - v[i][1], u_f[2] - v[i][2]];
                let mag = (ur[0] * ur[0] + ur[1] * ur[1] + ur[2] * ur[2]).sqrt();
                let b = di_felice::beta(rho, mu, 2.0 * r[i], eps, mag);
                drag[i] = [b * ur[0], b * ur[1], b * ur[2]];
                for k in 0..3 {
                    f[k] += drag[i][k];
                }
            }
            if self.params.pressure_force {
                // Fluid at rest or in plug flow: grad p = rho_f g (hydrostatic).
                pres[i] = [
                    -vp * rho * self.gravity[0],
                    -vp * rho * self.gravity[1],
                    -vp * rho * self.gravity[2],
                ];
                for k in 0..3 {
                    f[k] += pres[i][k];
                }
            }
            forces[i] = f;
        }
        above.len()
    }
}
