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
        }
    }

    pub fn update(&self, step: u64, msg: &str) {
        match &self.bar {
            Some(bar) => {
                bar.set_position(step);
                bar.set_message(msg.to_string());
            }
            None if !self.quiet && self.last_line.get().elapsed() >= LINE_EVERY => {
                self.last_line.set(Instant::now());
                let el = self.start.elapsed().as_secs_f64();
                let eta = el / step.max(1) as f64 * self.len.saturating_sub(step) as f64;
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
