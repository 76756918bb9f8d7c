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

    /// The line for `frame`, `elapsed` wall seconds after the first frame seen at simulated
    /// time `t0` and step `step0` (`None` before any time has passed).
    fn line(&self, frame: &Frame<'_>, elapsed: f64, t0: f64, step0: u64) -> String {
        let label = if self.label.is_empty() { String::new() } else { format!("{}: ", self.label) };
        let mut s = format!("{label}t = {:.3} / {:.3} s", frame.time, self.until);
        if self.until > 0.0 && self.until.is_finite() {
            s.push_str(&format!(" ({:.1} %)", 100.0 * frame.time / self.until));
        }
        let simulated = frame.time - t0;
        if elapsed > 0.0 && simulated > 0.0 {
            let rate = simulated / elapsed;
            let steps = (frame.step - step0) as f64 * frame.particles.len() as f64 / elapsed;
            s.push_str(&format!(", {} simulated s per wall s, {steps:.3e} particle-steps/s", significant(rate)));
            let left = (self.until - frame.time) / rate;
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
        let now = Instant::now();
        let (t_start, t0, step0) = *self.start.get_or_insert((now, frame.time, frame.step));
        if self.last.is_some_and(|last| now - last < self.every) {
            return;
        }
        if self.last.is_none() {
            // The first frame only starts the clock.
            self.last = Some(now);
            return;
        }
        self.last = Some(now);
        eprintln!("{}", self.line(frame, (now - t_start).as_secs_f64(), t0, step0));
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::prelude::*;

    #[test]
    fn the_line_gives_time_rate_and_eta() {
        let sim = SimulationBuilder::new()
            .geometry(Drum::periodic(0.02, 0.02, rpm(10.0)))
            .fill(Fill::lattice(100))
            .threads(1)
            .build()
            .unwrap();
        let p = Progress::new(10.0).label("drum");
        let frame = Frame { step: 125_000, time: 1.25, dt: 1e-5, phase: 0.0, particles: sim.particles() };
        // 1.25 s simulated in 15.04 s of wall time from t = 0: 0.0831 s per s, 8.75 s left.
        let line = p.line(&frame, 15.04, 0.0, 0);
        assert_eq!(
            line,
            format!(
                "drum: t = 1.250 / 10.000 s (12.5 %), 0.0831 simulated s per wall s, {:.3e} particle-steps/s, ETA 1 min 45 s",
                125_000.0 * 100.0 / 15.04
            )
        );
        assert_eq!(Progress::new(1.0).line(&frame, 0.0, 1.25, 125_000), "t = 1.250 / 1.000 s (125.0 %)");
        assert_eq!(duration(7325.0), "2 h 02 min");
        assert_eq!(duration(3.0 * 86_400.0 + 4.0 * 3600.0), "3 d 4 h");
        assert_eq!(significant(12.345), "12.3");
        assert_eq!(significant(0.000123456), "0.000123");
    }
}
