//! Measurement helpers shared by the examples (included with `#[path]`; not an example of
//! its own): CPU time, threads, batch means.

/// This process's CPU time (user + system), s, where /proc/self/stat can be read (Linux;
/// its clock ticks are USER_HZ = 100 per second).
pub fn cpu_seconds() -> Option<f64> {
    let stat = std::fs::read_to_string("/proc/self/stat").ok()?;
    // Fields after the command name (which is in parentheses and may hold spaces).
    let rest = &stat[stat.rfind(')')? + 2..];
    let f: Vec<&str> = rest.split_whitespace().collect();
    let utime: f64 = f.get(11)?.parse().ok()?;
    let stime: f64 = f.get(12)?.parse().ok()?;
    Some((utime + stime) / 100.0)
}

/// The threads a run uses: `requested`, or all cores for 0.
pub fn threads(requested: usize) -> usize {
    if requested > 0 { requested } else { std::thread::available_parallelism().map_or(1, usize::from) }
}

/// Mean and standard error of the batch means of `x` in batches of `batch` samples.
pub fn batch_mean(x: &[f64], batch: usize) -> (f64, f64) {
    let means: Vec<f64> = x.chunks_exact(batch).map(|c| c.iter().sum::<f64>() / batch as f64).collect();
    let k = means.len() as f64;
    let mean = means.iter().sum::<f64>() / k;
    let var = means.iter().map(|m| (m - mean).powi(2)).sum::<f64>() / (k - 1.0);
    (mean, (var / k).sqrt())
}
