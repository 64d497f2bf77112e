//! Progress on stderr: indicatif bars with ETA on a terminal, plain lines otherwise.

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::io::IsTerminal;
use std::sync::Mutex;
use std::time::{Duration, Instant};

/// How progress is shown.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ProgressMode {
    /// indicatif bars (stderr is a terminal).
    Bars,
    /// One plain line now and then (stderr is a file or pipe, where indicatif draws nothing).
    Lines,
    /// Nothing (tests).
    Silent,
}

impl ProgressMode {
    /// Bars on a terminal, lines otherwise.
    pub fn detect() -> Self {
        if std::io::stderr().is_terminal() {
            ProgressMode::Bars
        } else {
            ProgressMode::Lines
        }
    }
}

/// Progress of one experiment, in work units (e.g. grid nodes evaluated), thread-safe.
#[derive(Debug)]
pub struct Task {
    name: String,
    mode: ProgressMode,
    bar: Option<ProgressBar>,
    total: u64,
    state: Mutex<(u64, Instant)>,
    start: Instant,
}

const LINE_EVERY: Duration = Duration::from_secs(3);

impl Task {
    /// Starts a task of `total` work units.
    pub fn new(mode: ProgressMode, name: &str, total: u64) -> Self {
        let bar = (mode == ProgressMode::Bars).then(|| {
            let bar = ProgressBar::with_draw_target(Some(total), ProgressDrawTarget::stderr());
            if let Ok(style) = ProgressStyle::with_template(
                "{prefix:>4} [{bar:40}] {percent:>3}% {elapsed_precise} ETA {eta_precise} {msg}",
            ) {
                bar.set_style(style.progress_chars("=> "));
            }
            bar.set_prefix(name.to_owned());
            bar
        });
        let now = Instant::now();
        Self {
            name: name.to_owned(),
            mode,
            bar,
            total: total.max(1),
            state: Mutex::new((0, now)),
            start: now,
        }
    }

    /// Adds `units` of completed work, with a short message about what finished.
    pub fn inc(&self, units: u64, msg: &str) {
        if let Some(bar) = &self.bar {
            bar.inc(units);
            bar.set_message(msg.to_owned());
            return;
        }
        let Ok(mut st) = self.state.lock() else {
            return;
        };
        st.0 += units;
        let now = Instant::now();
        if self.mode == ProgressMode::Lines
            && (now.duration_since(st.1) >= LINE_EVERY || st.0 >= self.total)
        {
            st.1 = now;
            let frac = (st.0 as f64 / self.total as f64).min(1.0);
            let elapsed = self.start.elapsed().as_secs_f64();
            let eta = if frac > 0.0 {
                elapsed * (1.0 - frac) / frac
            } else {
                f64::NAN
            };
            eprintln!(
                "[{}] {:>3.0}% elapsed {:.0}s ETA {:.0}s  {msg}",
                self.name,
                frac * 100.0,
                elapsed,
                eta
            );
        }
    }

    /// Prints a message above the bar (or as a line).
    pub fn println(&self, msg: &str) {
        match (&self.bar, self.mode) {
            (Some(bar), _) => bar.println(msg),
            (None, ProgressMode::Lines) => eprintln!("[{}] {msg}", self.name),
            _ => {}
        }
    }

    /// Ends the task; returns the elapsed wall time in seconds.
    pub fn finish(&self) -> f64 {
        let t = self.start.elapsed().as_secs_f64();
        if let Some(bar) = &self.bar {
            bar.finish_with_message(format!("done in {t:.1} s"));
        } else if self.mode == ProgressMode::Lines {
            eprintln!("[{}] done in {t:.1} s", self.name);
        }
        t
    }
}
