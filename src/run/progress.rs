//! Progress with ETA: an indicatif bar on a terminal; off a terminal (batch jobs, logs) a line
//! every 15 s of wall time.
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::cell::Cell;
use std::time::{Duration, Instant};

pub struct Progress {
    bar: Option<ProgressBar>,
    stage: String,
    len: u64,
    start: Instant,
    last_line: Cell<Instant>,
    quiet: bool,
    /// What `len` counts: "steps", or a unit of simulated time.
    unit: &'static str,
    /// The position of the first update: a resumed stage starts part-way, and its rate is
    /// that of the steps since.
    first: Cell<Option<u64>>,
}

const LINE_EVERY: Duration = Duration::from_secs(15);

impl Progress {
    /// `terminal`: draw a bar; otherwise log lines unless `quiet`.
    pub fn new(terminal: bool, quiet: bool, stage: &str, len: u64) -> Progress {
        Progress::in_time(terminal, quiet, stage, len, "steps")
    }

    /// Progress counted in `unit` (e.g. simulated ms) instead of steps.
    pub fn in_time(
        terminal: bool,
        quiet: bool,
        stage: &str,
        len: u64,
        unit: &'static str,
    ) -> Progress {
        let bar = (terminal && !quiet).then(|| {
            let bar = ProgressBar::with_draw_target(Some(len), ProgressDrawTarget::stderr());
            bar.set_style(
                ProgressStyle::with_template(&format!(
                    "{{prefix:>12}} [{{elapsed_precise}}] {{bar:30}} {{pos}}/{{len}} {unit}, ETA {{eta}} {{msg}}"
                ))
                .expect("static template")
                .progress_chars("=> "),
            );
            bar.set_prefix(stage.to_string());
            bar
        });
        let now = Instant::now();
        Progress {
            bar,
            stage: stage.into(),
            len,
            start: now,
            last_line: Cell::new(now),
            quiet,
            unit,
            first: Cell::new(None),
        }
    }

    pub fn update(&self, step: u64, msg: &str) {
        let fresh = self.first.get().is_none();
        let first = self.first.get().unwrap_or(step);
        self.first.set(Some(first));
        match &self.bar {
            Some(bar) => {
                bar.set_position(step);
                if fresh {
                    // The rate from here on, not from a jump to a resumed stage's position.
                    bar.reset_eta();
                }
                bar.set_message(msg.to_string());
            }
            None if !self.quiet && self.last_line.get().elapsed() >= LINE_EVERY => {
                self.last_line.set(Instant::now());
                let el = self.start.elapsed().as_secs_f64();
                let eta = eta(el, first, step, self.len);
                let done = match self.unit {
                    "steps" => format!("step {step}/{}", self.len),
                    unit => format!("{step}/{} {unit}", self.len),
                };
                eprintln!(
                    "  {} {done} ({el:.0} s, ETA {eta:.0} s at most) {msg}",
                    self.stage
                );
            }
            None => {}
        }
    }

    pub fn finish(&self) {
        if let Some(bar) = &self.bar {
            bar.finish_and_clear();
        }
    }
}

/// Seconds left for `len` at the rate since position `first`, reached `elapsed` s ago.
fn eta(elapsed: f64, first: u64, step: u64, len: u64) -> f64 {
    elapsed / step.saturating_sub(first).max(1) as f64 * len.saturating_sub(step) as f64
}

#[cfg(test)]
mod tests {
    #[test]
    fn a_resumed_stage_is_timed_from_where_it_resumed() {
        // Resumed at step 500 of 1000: 100 steps in 10 s leave 400 steps, 40 s.
        assert_eq!(super::eta(10.0, 500, 600, 1000), 40.0);
        assert_eq!(super::eta(10.0, 0, 100, 1000), 90.0);
    }
}
