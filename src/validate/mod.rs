//! Validation checks: each compares the code with an analytic solution, an independent
//! implementation or a conservation law, and says which.
pub mod coupled;
pub mod dem;
#[cfg(feature = "liggghts")]
pub mod liggghts;

use std::fmt;

#[derive(Clone, Debug)]
pub struct Check {
    pub name: String,
    /// What the check compares against.
    pub reference: String,
    pub measured: f64,
    pub tolerance: f64,
    pub passed: bool,
}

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
    /// Record `measured <= tolerance` (errors are non-negative; NaN fails).
    pub fn check(&mut self, name: &str, reference: &str, measured: f64, tolerance: f64) {
        self.checks.push(Check {
            name: name.into(),
            reference: reference.into(),
            measured,
            tolerance,
            passed: measured <= tolerance,
        });
    }
    pub fn passed(&self) -> bool {
        !self.checks.is_empty() && self.checks.iter().all(|c| c.passed)
    }
}

impl fmt::Display for Report {
    fn fmt(&self, f: &mut fmt::Formatter) -> fmt::Result {
        writeln!(f, "{}", self.title)?;
        writeln!(
            f,
            "{:<52} {:>12} {:>10}  {:<4}  reference",
            "check", "measured", "tolerance", ""
        )?;
        for c in &self.checks {
            writeln!(
                f,
                "{:<52} {:>12.3e} {:>10.1e}  {:<4}  {}",
                c.name,
                c.measured,
                c.tolerance,
                if c.passed { "ok" } else { "FAIL" },
                c.reference
            )?;
        }
        let failed = self.checks.iter().filter(|c| !c.passed).count();
        write!(f, "{} checks, {} failed", self.checks.len(), failed)
    }
}
