//! Structure-of-arrays particle storage with stable ids.
use super::Vec3;

#[derive(Clone, Debug, Default, serde::Serialize, serde::Deserialize)]
pub struct ParticleSet {
    pub id: Vec<u64>,
    /// Size class index (u16::MAX for explicit-list particles).
    pub class: Vec<u16>,
    pub x: Vec<Vec3>,
    pub v: Vec<Vec3>,
    pub omega: Vec<Vec3>,
    pub f: Vec<Vec3>,
    pub torque: Vec<Vec3>,
    pub r: Vec<f64>,
    pub m: Vec<f64>,
    /// External (fluid) force, added every step.
    pub f_ext: Vec<Vec3>,
    /// Prescribed motion: moves with its velocity, ignores forces.
    pub fixed: Vec<bool>,
    /// Drag evaluated at every step, F = β (U - v) (`fluid.drag_per_dem_step`): β [N s/m]
    /// and the fluid velocity U at the particle [m/s] of the last coupling step; empty: none.
    /// Not in the set's serialisation: the native backend's state carries it after the set
    /// (src/dem/native_stage.rs), so samples and checkpoints without it read as before.
    #[serde(skip)]
    pub drag_beta: Vec<f64>,
    #[serde(skip)]
    pub drag_u: Vec<Vec3>,
}

impl ParticleSet {
    pub fn len(&self) -> usize {
        self.id.len()
    }
    pub fn is_empty(&self) -> bool {
        self.id.is_empty()
    }

    #[allow(clippy::too_many_arguments)]
    pub fn push(
        &mut self,
        id: u64,
        class: u16,
        x: Vec3,
        v: Vec3,
        omega: Vec3,
        r: f64,
        density: f64,
        fixed: bool,
    ) {
        self.id.push(id);
        self.class.push(class);
        self.x.push(x);
        self.v.push(v);
        self.omega.push(omega);
        self.f.push([0.0; 3]);
        self.torque.push([0.0; 3]);
        self.r.push(r);
        self.m
            .push(density * 4.0 / 3.0 * std::f64::consts::PI * r * r * r);
        self.f_ext.push([0.0; 3]);
        self.fixed.push(fixed);
        if !self.drag_beta.is_empty() {
            self.drag_beta.push(0.0);
            self.drag_u.push([0.0; 3]);
        }
    }

    /// Reorder every array by `order` (new index k holds old index order[k]).
    pub fn permute(&mut self, order: &[usize]) {
        fn p<T: Copy>(v: &mut Vec<T>, order: &[usize]) {
            let old = std::mem::take(v);
            *v = order.iter().map(|&i| old[i]).collect();
        }
        p(&mut self.id, order);
        p(&mut self.class, order);
        p(&mut self.x, order);
        p(&mut self.v, order);
        p(&mut self.omega, order);
        p(&mut self.f, order);
        p(&mut self.torque, order);
        p(&mut self.r, order);
        p(&mut self.m, order);
        p(&mut self.f_ext, order);
        p(&mut self.fixed, order);
        if !self.drag_beta.is_empty() {
            p(&mut self.drag_beta, order);
            p(&mut self.drag_u, order);
        }
    }

    /// Remove the particles whose index is flagged.
    pub fn retain(&mut self, keep: &[bool]) {
        let order: Vec<usize> = (0..self.len()).filter(|&i| keep[i]).collect();
        self.permute(&order);
    }
}
