//! Validation checks: each compares the code with an analytic solution, an independent
//! implementation or a conservation law, and says which.
pub mod coupled;
pub mod dem;
pub mod fluid;
#[cfg(feature = "liggghts")]
pub mod liggghts;
#[cfg(feature = "openfoam")]
pub mod openfoam;
#[cfg(feature = "openfoam")]
pub mod stock_dam_break;
pub mod vof;

use std::fmt;

/// One row of a validation table.
#[derive(Clone, Debug)]
pub struct Check {
    pub name: String,
    /// What the number is compared against (analytic, independent implementation,
    /// conservation law).
    pub against: String,
    /// The value measured and its reference (NaN where a check measures its error directly).
    pub measured: f64,
    pub reference: f64,
    /// The error held to `tolerance` (relative unless the note says otherwise).
    pub error: f64,
    pub tolerance: f64,
    /// None: informational row, not judged.
    pub pass: Option<bool>,
    pub note: String,
}

impl Check {
    /// A row judged by `error <= tolerance` (NaN fails).
    pub fn judged(
        name: impl Into<String>,
        against: impl Into<String>,
        measured: f64,
        reference: f64,
        error: f64,
        tolerance: f64,
        note: impl Into<String>,
    ) -> Self {
        Check {
            name: name.into(),
            against: against.into(),
            measured,
            reference,
            error,
            tolerance,
            pass: Some(error.is_finite() && error <= tolerance),
            note: note.into(),
        }
    }
    /// An informational row (relative difference shown, not judged).
    pub fn info(
        name: impl Into<String>,
        against: impl Into<String>,
        measured: f64,
        reference: f64,
        note: impl Into<String>,
    ) -> Self {
        let error = if reference != 0.0 {
            (measured - reference).abs() / reference.abs()
        } else {
            f64::NAN
        };
        Check {
            tolerance: f64::NAN,
            pass: None,
            ..Check::judged(name, against, measured, reference, error, f64::NAN, note)
        }
    }
}

/// A suite's validation table.
#[derive(Clone, Debug, Default)]
pub struct Report {
    pub title: String,
    pub checks: Vec<Check>,
}

impl Report {
    pub fn new(title: &str) -> Report {
        Report {
            title: title.into(),
            checks: Vec::new(),
        }
    }
    /// Record an error `error <= tolerance` against `against` (errors are non-negative;
    /// NaN fails).
    pub fn check(&mut self, name: &str, against: &str, error: f64, tolerance: f64) {
        self.checks.push(Check::judged(
            name,
            against,
            f64::NAN,
            f64::NAN,
            error,
            tolerance,
            "",
        ));
    }
    pub fn extend(&mut self, v: Vec<Check>) {
        self.checks.extend(v);
    }
    /// Some check was judged, and none failed.
    pub fn passed(&self) -> bool {
        self.checks.iter().any(|c| c.pass.is_some())
            && self.checks.iter().all(|c| c.pass != Some(false))
    }
}

impl fmt::Display for Report {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let num = |v: f64, p: usize| {
            if v.is_nan() {
                "-".to_string()
            } else {
                format!("{v:.p$e}")
            }
        };
        writeln!(f, "{}", self.title)?;
        writeln!(
            f,
            "{:<52} {:>13} {:>13} {:>10} {:>9}  {:<4}  against; note",
            "check", "measured", "reference", "error", "tol", ""
        )?;
        for c in &self.checks {
            let pass = match c.pass {
                Some(true) => "ok",
                Some(false) => "FAIL",
                None => "info",
            };
            let note = if c.note.is_empty() {
                String::new()
            } else {
                format!("; {}", c.note)
            };
            writeln!(
                f,
                "{:<52} {:>13} {:>13} {:>10} {:>9}  {:<4}  {}{}",
                c.name,
                num(c.measured, 6),
                num(c.reference, 6),
                num(c.error, 2),
                num(c.tolerance, 1),
                pass,
                c.against,
                note
            )?;
        }
        let failed = self.checks.iter().filter(|c| c.pass == Some(false)).count();
        write!(f, "{} checks, {} failed", self.checks.len(), failed)
    }
}
