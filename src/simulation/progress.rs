//! A progress observer: plain lines on standard error with the simulated time, the rate and
//! the time left, for runs embedded in other programs (no terminal control codes, so the
//! lines read the same in a log file).

use std::time::{Duration, Instant};

use super::observer::{Frame, Observer};

/// Prints one line to standard error at most every [`Progress::every`] of wall time (10 s
/// by default) while a run advances to `until` seconds of simulated time:
///
/// ```text
/// drum: t = 1.250 / 10.000 s (12.5 %), 0.0831 simulated s per wall s, 1.38e6 particle-steps/s, ETA 1 min 45 s
/// ```
///
/// The rate is measured since the observer was attached (or since its first frame), so a
/// run resumed from a checkpoint reports its own rate. Attach it with an interval of a few
/// hundred steps: it reads the clock at every frame it sees.
///
/// ```
/// use drumdem::prelude::*;
/// use drumdem::simulation::Progress;
/// let mut sim = SimulationBuilder::new()
///     .geometry(Drum::periodic(0.02, 0.02, rpm(10.0)))
///     .fill(Fill::lattice(200))
///     .threads(1)
///     .build()?;
/// sim.attach(100, Progress::new(0.002).label("doc").every(3600.0))?;
/// sim.run_for(0.002)?;
/// # Ok::<(), drumdem::Error>(())
/// ```
#[derive(Debug, Clone)]
pub struct Progress {
    until: f64,
    every: Duration,
    label: String,
    start: Option<(Instant, f64, u64)>,
    last: Option<Instant>,
}

impl Progress {
    /// Progress towards `until` seconds of simulated time (the run's end, s).
    pub fn new(until: f64) -> Self {
        Progress { until, every: Duration::from_secs(10), label: String::new(), start: None, last: None }
    }

    /// Wall time between lines, s (default 10; a negative or NaN value prints at every
    /// frame).
    pub fn every(mut self, seconds: f64) -> Self {
        self.every = Duration::try_from_secs_f64(seconds).unwrap_or(Duration::ZERO);
        self
    }

    /// A name at the start of each line (e.g. the scene's).
    pub fn label(mut self, label: impl Into<String>) -> Self {
        self.label = label.into();
        self
    }

    /// Moves the run's end to `until` s of simulated time (a runner whose stages end early
    /// or late).
    pub fn set_until(&mut self, until: f64) {
        self.until = until;
    }

    /// The line due now for a run at simulated time `time` (s) and step `step`, of
    /// `particles` particles, or `None` when the last one is less than [`Self::every`] old:
    /// what the observer prints, for a loop that drives its run itself (a scene runner,
    /// whose checkpoints must not carry an extra observer). The first call only starts the
    /// clock.
    ///
    /// ```
    /// use drumdem::simulation::Progress;
    /// let mut p = Progress::new(2.0).every(-1.0); // a line at every call
    /// assert_eq!(p.line_due(0.0, 0, 100), None);
    /// std::thread::sleep(std::time::Duration::from_millis(5));
    /// let line = p.line_due(1.0, 1000, 100).unwrap();
    /// assert!(line.starts_with("t = 1.000 / 2.000 s (50.0 %), "), "{line}");
    /// ```
    pub fn line_due(&mut self, time: f64, step: u64, particles: usize) -> Option<String> {
        let now = Instant::now();
        let (t_start, t0, step0) = *self.start.get_or_insert((now, time, step));
        match self.last {
            // The first call only starts the clock.
            None => {
                self.last = Some(now);
                None
            }
            Some(last) if now - last < self.every => None,
            Some(_) => {
                self.last = Some(now);
                Some(self.line(time, step, particles, (now - t_start).as_secs_f64(), t0, step0))
            }
        }
    }

    /// The line at `time` and `step`, `elapsed` wall seconds after the first one seen at
    /// simulated time `t0` and step `step0`.
    fn line(&self, time: f64, step: u64, particles: usize, elapsed: f64, t0: f64, step0: u64) -> String {
        let label = if self.label.is_empty() { String::new() } else { format!("{}: ", self.label) };
        let mut s = format!("{label}t = {:.3} / {:.3} s", time, self.until);
        if self.until > 0.0 && self.until.is_finite() {
            s.push_str(&format!(" ({:.1} %)", 100.0 * time / self.until));
        }
        let simulated = time - t0;
        if elapsed > 0.0 && simulated > 0.0 {
            let rate = simulated / elapsed;
            let steps = step.saturating_sub(step0) as f64 * particles as f64 / elapsed;
            s.push_str(&format!(", {} simulated s per wall s, {steps:.3e} particle-steps/s", significant(rate)));
            let left = (self.until - time) / rate;
            if left.is_finite() && left >= 0.0 {
                s.push_str(&format!(", ETA {}", duration(left)));
            }
        }
        s
    }
}

/// `x` to 3 significant digits.
fn significant(x: f64) -> String {
    if x == 0.0 || !x.is_finite() {
        return format!("{x}");
    }
    let digits = (2 - x.abs().log10().floor() as i32).max(0) as usize;
    format!("{x:.digits$}")
}

/// A wall-clock duration for people: `45 s`, `3 min 20 s`, `2 h 05 min`, `3 d 4 h`.
fn duration(seconds: f64) -> String {
    let s = seconds.round() as u64;
    match s {
        0..60 => format!("{s} s"),
        60..3600 => format!("{} min {:02} s", s / 60, s % 60),
        3600..86_400 => format!("{} h {:02} min", s / 3600, s % 3600 / 60),
        _ => format!("{} d {} h", s / 86_400, s % 86_400 / 3600),
    }
}

impl Observer for Progress {
    fn observe(&mut self, frame: &Frame<'_>) {
        if let Some(line) = self.line_due(frame.time, frame.step, frame.particles.len()) {
            eprintln!("{line}");
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_line_gives_time_rate_and_eta() {
        let p = Progress::new(10.0).label("drum");
        // 1.25 s simulated in 15.04 s of wall time from t = 0: 0.0831 s per s, 8.75 s left.
        let line = p.line(1.25, 125_000, 100, 15.04, 0.0, 0);
        assert_eq!(
            line,
            format!(
                "drum: t = 1.250 / 10.000 s (12.5 %), 0.0831 simulated s per wall s, {:.3e} particle-steps/s, ETA 1 min 45 s",
                125_000.0 * 100.0 / 15.04
            )
        );
        assert_eq!(Progress::new(1.0).line(1.25, 125_000, 100, 0.0, 1.25, 125_000), "t = 1.250 / 1.000 s (125.0 %)");
        assert_eq!(duration(7325.0), "2 h 02 min");
        assert_eq!(duration(3.0 * 86_400.0 + 4.0 * 3600.0), "3 d 4 h");
        assert_eq!(significant(12.345), "12.3");
        assert_eq!(significant(0.000123456), "0.000123");
    }

    #[test]
    fn a_line_is_due_once_per_interval_and_follows_a_moved_end() {
        let mut p = Progress::new(1.0).every(3600.0);
        assert_eq!(p.line_due(0.0, 0, 10), None, "the first call starts the clock");
        assert_eq!(p.line_due(0.5, 50, 10), None, "not due within the hour");
        let mut q = Progress::new(1.0).every(0.0);
        assert_eq!(q.line_due(0.0, 0, 10), None);
        std::thread::sleep(Duration::from_millis(2));
        q.set_until(4.0);
        let line = q.line_due(1.0, 100, 10).unwrap();
        assert!(line.starts_with("t = 1.000 / 4.000 s (25.0 %), "), "{line}");
        assert!(line.contains("ETA"), "{line}");
    }
}
