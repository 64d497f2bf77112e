//! Where the joints stood still: a streaming detector over the joint states.
//!
//! A joint state's speed is the largest joint change per second against the newest earlier
//! state at least [`SPEED_WINDOW`] older (a difference over a window, not between neighbours:
//! at 500 Hz a neighbour difference turns encoder noise of 10⁻⁵ rad into 0.005 rad/s). A run of
//! states whose speed is below the threshold is a still interval; it becomes a candidate sample
//! when it lasts at least the dwell time, and is rejected as too short otherwise. A silence of
//! the joint states longer than the gap limit ends a run: the arm may have moved unseen.
//!
//! Memory: the states of one speed window and one running sum, whatever the bag's length.

use std::collections::VecDeque;

/// Seconds over which a joint state's speed is measured.
pub const SPEED_WINDOW: f64 = 0.1;

/// A still interval of the joints: when, and the mean joint vector over it.
#[derive(Debug, Clone, PartialEq)]
pub struct Still {
    /// First joint stamp of the interval, seconds.
    pub start: f64,
    /// Last joint stamp, seconds.
    pub end: f64,
    /// The mean of the joint states over the interval, robot joint order.
    pub joints: Vec<f64>,
    /// How many joint states it holds.
    pub states: usize,
}

/// The detector's state.
#[derive(Debug)]
pub(crate) struct Detector {
    speed: f64,
    dwell: f64,
    max_gap: f64,
    window: VecDeque<(f64, Vec<f64>)>,
    run: Option<Run>,
    /// Accepted intervals, in time order.
    pub(crate) still: Vec<Still>,
    /// Runs of at least two states shorter than the dwell: `(start, end)`.
    pub(crate) too_short: Vec<(f64, f64)>,
    /// States dropped because their stamp did not increase.
    pub(crate) out_of_order: u64,
    last: Option<f64>,
}

#[derive(Debug)]
struct Run {
    start: f64,
    end: f64,
    sum: Vec<f64>,
    states: usize,
}

impl Detector {
    pub(crate) fn new(speed: f64, dwell: f64, max_gap: f64) -> Self {
        Detector {
            speed,
            dwell,
            max_gap,
            window: VecDeque::new(),
            run: None,
            still: Vec::new(),
            too_short: Vec::new(),
            out_of_order: 0,
            last: None,
        }
    }

    /// Feeds the joint state `q` stamped `t` seconds.
    pub(crate) fn push(&mut self, t: f64, q: &[f64]) {
        if let Some(last) = self.last {
            if t <= last {
                self.out_of_order += 1;
                return;
            }
            if t - last > self.max_gap {
                self.close();
                self.window.clear();
            }
        }
        self.last = Some(t);
        // Keep the newest state at least a window older than `t`, and everything after it.
        while self.window.len() >= 2 && t - self.window[1].0 >= SPEED_WINDOW {
            self.window.pop_front();
        }
        let still = match self.window.front() {
            Some((t0, q0)) if t - t0 >= SPEED_WINDOW => {
                let dt = t - t0;
                q.iter()
                    .zip(q0)
                    .all(|(a, b)| (a - b).abs() / dt < self.speed)
            }
            _ => false,
        };
        self.window.push_back((t, q.to_vec()));
        if !still {
            self.close();
            return;
        }
        match &mut self.run {
            Some(run) => {
                run.end = t;
                run.states += 1;
                for (s, v) in run.sum.iter_mut().zip(q) {
                    *s += v;
                }
            }
            None => {
                self.run = Some(Run {
                    start: t,
                    end: t,
                    sum: q.to_vec(),
                    states: 1,
                });
            }
        }
    }

    /// Ends the current run, if any (a moving state, a silence, the end of the bag).
    pub(crate) fn close(&mut self) {
        let Some(run) = self.run.take() else {
            return;
        };
        if run.end - run.start >= self.dwell {
            let n = run.states as f64;
            self.still.push(Still {
                start: run.start,
                end: run.end,
                joints: run.sum.iter().map(|s| s / n).collect(),
                states: run.states,
            });
        } else if run.states >= 2 {
            self.too_short.push((run.start, run.end));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A joint that moves for 1 s, stands for 2 s, moves for 1 s, stands for 0.3 s, moves,
    /// sampled at 200 Hz.
    #[test]
    fn finds_the_dwell_and_rejects_the_short_stop() {
        let mut d = Detector::new(0.01, 0.5, 0.25);
        let position = |t: f64| match t {
            t if t < 1.0 => t,
            t if t < 3.0 => 1.0,
            t if t < 4.0 => 1.0 + (t - 3.0),
            t if t < 4.3 => 2.0,
            t => 2.0 + (t - 4.3),
        };
        for k in 0..1200 {
            let t = k as f64 / 200.0;
            d.push(t, &[position(t), -0.5]);
        }
        d.close();
        assert_eq!(d.still.len(), 1, "{:?}", d.still);
        let s = &d.still[0];
        // Still from a window after the stop (1.0 + 0.1 s) to the last state before moving.
        assert!(
            (s.start - 1.1).abs() < 0.006 && (s.end - 2.995).abs() < 0.006,
            "{s:?}"
        );
        assert_eq!(s.joints, vec![1.0, -0.5]);
        assert_eq!(d.too_short.len(), 1);
        let (a, b) = d.too_short[0];
        assert!(
            (a - 4.1).abs() < 0.006 && (b - 4.295).abs() < 0.006,
            "{a} {b}"
        );
    }

    #[test]
    fn a_silence_ends_the_run_and_old_stamps_are_dropped() {
        let mut d = Detector::new(0.01, 0.5, 0.25);
        for k in 0..200 {
            d.push(k as f64 * 0.01, &[0.0]);
        }
        d.push(1.0, &[0.0]);
        d.push(0.5, &[0.0]);
        assert_eq!(d.out_of_order, 2);
        // A second of silence, then the same pose: a new run that needs its own window.
        for k in 0..30 {
            d.push(3.0 + k as f64 * 0.01, &[0.0]);
        }
        d.close();
        assert_eq!(d.still.len(), 1);
        assert!((d.still[0].end - 1.99).abs() < 1e-9);
        assert_eq!(d.too_short.len(), 1);
    }
}
