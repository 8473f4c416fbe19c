//! Terminal progress bar with ETA (hidden off a terminal or when asked).
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

pub struct Progress(ProgressBar);

impl Progress {
    pub fn new(show: bool, stage: &str, len: u64) -> Progress {
        let bar = ProgressBar::with_draw_target(
            Some(len),
            if show {
                ProgressDrawTarget::stderr()
            } else {
                ProgressDrawTarget::hidden()
            },
        );
        bar.set_style(
            ProgressStyle::with_template(
                "{prefix:>12} [{elapsed_precise}] {bar:30} {pos}/{len} steps, ETA {eta} {msg}",
            )
            .expect("static template")
            .progress_chars("=> "),
        );
        bar.set_prefix(stage.to_string());
        Progress(bar)
    }
    pub fn update(&self, step: u64, msg: &str) {
        self.0.set_position(step);
        self.0.set_message(msg.to_string());
    }
    pub fn finish(&self) {
        self.0.finish_and_clear();
    }
}
