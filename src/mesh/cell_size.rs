//! Thesis Eq. (3.22): the CFD cell must be larger than three particle diameters,
//! dx_cfd / d_p > 3 (CFDEM's rule for unresolved coupling).
use super::poly_mesh::PolyMesh;
use std::fmt;

/// Outcome of the Eq. 3.22 check, with the numbers that went into it.
#[derive(Clone, Debug, PartialEq)]
pub struct CellSizeCheck {
    /// Cell length used for the verdict [m].
    pub dx: f64,
    /// Smallest cell length over the mesh, V^(1/3) [m].
    pub dx_min: f64,
    /// Mean cell length, (V_total / n_cells)^(1/3) [m].
    pub dx_mean: f64,
    /// Particle diameter [m] (the thesis uses D50).
    pub d_p: f64,
    pub verdict: CellSizeVerdict,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CellSizeVerdict {
    /// dx_min / d_p > 3.
    Satisfied,
    /// The mean cell satisfies Eq. 3.22 but the smallest cells do not: a warning.
    SmallestCellsViolate,
    /// Even the mean cell violates Eq. 3.22: an error for a coupled run.
    Violated,
}

impl CellSizeCheck {
    /// Rule (3.22) for a single cell length.
    pub fn ratio(dx: f64, d_p: f64) -> f64 {
        dx / d_p
    }
    /// Evaluate Eq. 3.22 on a mesh, cell length = V_c^(1/3).
    pub fn evaluate(mesh: &PolyMesh, d_p: f64) -> Self {
        let dx_min = (0..mesh.n_cells())
            .map(|c| mesh.cell_length(c))
            .fold(f64::INFINITY, f64::min);
        let dx_mean = (mesh.total_volume() / mesh.n_cells() as f64).cbrt();
        Self::from_lengths(dx_min, dx_mean, d_p)
    }
    pub fn from_lengths(dx_min: f64, dx_mean: f64, d_p: f64) -> Self {
        let verdict = if dx_min / d_p > 3.0 {
            CellSizeVerdict::Satisfied
        } else if dx_mean / d_p > 3.0 {
            CellSizeVerdict::SmallestCellsViolate
        } else {
            CellSizeVerdict::Violated
        };
        let dx = if verdict == CellSizeVerdict::Violated {
            dx_mean
        } else {
            dx_min
        };
        CellSizeCheck {
            dx,
            dx_min,
            dx_mean,
            d_p,
            verdict,
        }
    }
    pub fn ok(&self) -> bool {
        self.verdict == CellSizeVerdict::Satisfied
    }
    /// Turn a violation into an error value (for callers that require the rule).
    pub fn into_result(self) -> crate::error::Result<Self> {
        if self.verdict == CellSizeVerdict::Violated {
            Err(crate::error::GritError::invalid(
                "mesh cell size (thesis Eq. 3.22)",
                format!("{:.3e} m", self.dx_mean),
                self.to_string(),
            ))
        } else {
            Ok(self)
        }
    }
}

impl fmt::Display for CellSizeCheck {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.verdict {
            CellSizeVerdict::Satisfied => write!(
                f,
                "Eq. 3.22 satisfied: smallest cell dx = {:.3e} m, particle d_p = {:.3e} m, dx/d_p = {:.2} > 3",
                self.dx_min, self.d_p, self.dx_min / self.d_p
            ),
            CellSizeVerdict::SmallestCellsViolate => write!(
                f,
                "warning, Eq. 3.22: smallest cell dx = {:.3e} m with particle d_p = {:.3e} m gives dx/d_p = {:.2} <= 3 (mean cell {:.3e} m, ratio {:.2}); coarsen the smallest cells",
                self.dx_min, self.d_p, self.dx_min / self.d_p, self.dx_mean, self.dx_mean / self.d_p
            ),
            CellSizeVerdict::Violated => write!(
                f,
                "Eq. 3.22 violated: mean cell dx = {:.3e} m with particle d_p = {:.3e} m gives dx/d_p = {:.2} <= 3; use cells larger than {:.3e} m",
                self.dx_mean, self.d_p, self.dx_mean / self.d_p, 3.0 * self.d_p
            ),
        }
    }
}
