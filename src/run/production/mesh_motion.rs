//! The fluid domain following the servo's top wall (`fluid.mesh_follows_wall`): at every
//! coupling step the mesh is stretched in z, from the bottom wall to the top wall as it stands
//! (an affine map of the points the stage opened with), and the fluid steps on it with the top
//! wall and its outlet moving ([`crate::fluid::NativeFluid::move_mesh`]). The pore fluid that the
//! servo's compaction squeezes out of the sample then leaves through the outlet; on the fixed
//! mesh (the thesis's CFDEM) it stays in the sliver between the wall and the mesh top. Either
//! way the stage measures the sample volume the compaction removed and the fluid volumes
//! through the inlet and outlet (summary.json: `compaction_volume`, `inlet_volume`,
//! `outlet_volume`).
use super::Production;
use crate::dem::{DemBackend, Vec3};
use crate::error::Result;
use crate::mesh::PolyMesh;
use serde::{Deserialize, Serialize};

/// The patches of the sample mesh that move with the top wall: the wall and the hole in it.
const MOVING_PATCHES: [&str; 2] = ["top", "outlet"];

#[derive(Clone, Debug, Serialize, Deserialize)]
pub(super) struct MeshMotion {
    /// The mesh's points as the stage opened, and the bottom and top they span [m].
    base: Vec<Vec3>,
    z_bottom: f64,
    z_open: f64,
    /// The mesh's top now [m].
    pub top: f64,
}

impl MeshMotion {
    pub fn new(mesh: &PolyMesh, z_bottom: f64, z_open: f64) -> Self {
        MeshMotion {
            base: mesh.points.clone(),
            z_bottom,
            z_open,
            top: z_open,
        }
    }

    /// The mesh's points stretched to a top at `z`.
    fn points(&self, z: f64) -> Vec<Vec3> {
        let s = (z - self.z_bottom) / (self.z_open - self.z_bottom);
        self.base
            .iter()
            .map(|p| [p[0], p[1], self.z_bottom + (p[2] - self.z_bottom) * s])
            .collect()
    }

    /// Per patch of `mesh`, its wall's shift when the top goes from where it is to `z`.
    fn shifts(&self, mesh: &PolyMesh, z: f64) -> Vec<Vec3> {
        mesh.patches
            .iter()
            .map(|p| {
                if MOVING_PATCHES.contains(&p.name.as_str()) {
                    [0.0, 0.0, z - self.top]
                } else {
                    [0.0; 3]
                }
            })
            .collect()
    }
}

impl Production {
    /// The top of the fluid domain now [m].
    pub(super) fn mesh_top(&self) -> f64 {
        self.mesh_motion
            .as_ref()
            .map_or(self.opening.z_top, |m| m.top)
    }

    /// Move the mesh to the top wall as it stands (with `fluid.mesh_follows_wall`), before the
    /// exchange of a coupling step: the fluid's next step takes it there.
    pub(super) fn follow_wall(&mut self, dem: &dyn DemBackend) -> Result<()> {
        let z = Self::z_wall(dem);
        self.move_mesh_to(z, true)
    }

    /// Put the mesh's top at `z`; `moving`: over the fluid's next step (else the mesh is
    /// just placed there, as a resumed run's was).
    pub(super) fn move_mesh_to(&mut self, z: f64, moving: bool) -> Result<()> {
        let Some(m) = &mut self.mesh_motion else {
            return Ok(());
        };
        if z == m.top {
            return Ok(());
        }
        let mesh = self.fluid.mesh();
        let shifts = if moving {
            m.shifts(mesh, z)
        } else {
            vec![[0.0; 3]; mesh.patches.len()]
        };
        self.fluid.move_mesh(m.points(z), &shifts)?;
        self.coupler.set_mesh(self.fluid.mesh());
        m.top = z;
        Ok(())
    }

    /// The sample volume the top wall's motion removed since the stage opened [m³] (the
    /// loaded area times the wall's descent; negative when it rose).
    pub fn compaction_volume(&self, dem: &dyn DemBackend) -> f64 {
        self.loaded_area * (self.opening.z_top - Self::z_wall(dem))
    }
}
