//! Command-line helpers shared by the examples (included with `#[path]`; not an example of
//! its own): every bad value is an error that names the flag and what it accepts, never a
//! panic, a silent saturation or a run that cannot end.

use std::path::{Path, PathBuf};
use std::str::FromStr;

/// A whole number ≥ 0 (a count, a seed, a thread count) given to `flag`.
pub fn whole<T: FromStr>(flag: &str, v: &str) -> Result<T, String>
where
    T::Err: std::fmt::Display,
{
    v.trim().parse().map_err(|e| format!("{flag} expects a whole number >= 0, got '{v}' ({e})"))
}

/// A number given to `flag` (its range is checked where it is used).
pub fn number(flag: &str, v: &str) -> Result<f64, String> {
    v.trim().parse().map_err(|_| format!("{flag} expects a number, got '{v}'"))
}

/// `x` as a message shows it: plain between 1e-3 and 1e6, in exponent form outside (a
/// value of 1e300 printed in full is 301 digits).
pub fn show(x: f64) -> String {
    if x == 0.0 || (1e-3..1e6).contains(&x.abs()) { format!("{x}") } else { format!("{x:e}") }
}

/// The whole steps of `dt` in `seconds` given to `flag`: refused when negative, not finite or
/// more than 2^53 steps (`drumdem::simulation::steps_in`), so a huge duration is an error,
/// not a loop that never ends.
pub fn steps(flag: &str, seconds: f64, dt: f64) -> Result<u64, String> {
    drumdem::simulation::steps_in(seconds, dt).map_err(|e| format!("{flag}: {e}"))
}

/// A step count given to `flag`, at most 2^53 (`drumdem::simulation::MAX_STEPS`).
pub fn step_count(flag: &str, v: &str) -> Result<u64, String> {
    let n: u64 = whole(flag, v)?;
    if n > drumdem::simulation::MAX_STEPS {
        return Err(format!("{flag} = {n} is more than 2^53 steps"));
    }
    Ok(n)
}

/// The output directory given to `flag`, created now (before any simulation runs), so that
/// a path that cannot be a directory fails at once, naming it.
pub fn out_dir(flag: &str, dir: impl AsRef<Path>) -> Result<PathBuf, String> {
    let dir = dir.as_ref();
    if dir.exists() && !dir.is_dir() {
        return Err(format!("{flag} {}: exists and is not a directory", dir.display()));
    }
    std::fs::create_dir_all(dir).map_err(|e| format!("{flag} {}: cannot create the directory: {e}", dir.display()))?;
    Ok(dir.to_path_buf())
}

/// The directory a file given to `flag` will be written into must exist: checked before
/// any simulation runs.
pub fn out_file(flag: &str, file: impl AsRef<Path>) -> Result<PathBuf, String> {
    let file = file.as_ref();
    let parent = match file.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    if !parent.is_dir() {
        return Err(format!("{flag} {}: the directory {} does not exist", file.display(), parent.display()));
    }
    if file.is_dir() {
        return Err(format!("{flag} {}: is a directory", file.display()));
    }
    Ok(file.to_path_buf())
}

/// One flag of an example's `--help`: the flag with its value, and what it sets (with its
/// units and default).
pub type Flag = (&'static str, &'static str);

/// `--help`: what the example does, its usage, and one line per flag (units and defaults),
/// printed to stdout; then the process exits with status 0.
pub fn help(about: &str, usage: &str, flags: &[Flag]) -> ! {
    println!("{about}\n\nusage: {usage}\n\nflags:");
    let width = flags.iter().map(|(f, _)| f.len()).max().unwrap_or(0).max("-h, --help".len());
    for (flag, what) in flags {
        println!("  {flag:<width$}  {what}");
    }
    println!("  {:<width$}  print this help and exit", "-h, --help");
    std::process::exit(0)
}

/// The flags of a drum run sampled every `sample` seconds, as the drum examples check them:
/// `--settle` finite and ≥ 0, `--batch` finite and ≥ `sample`, `--measure` at least two
/// batches, `--length` finite and > 0 (m), and `--dt` in (0, `sample`] s.
pub fn sampled_run(settle: f64, measure: f64, batch: f64, length: f64, dt: f64, sample: f64) -> Result<(), String> {
    let finite = settle.is_finite() && measure.is_finite() && batch.is_finite() && length.is_finite();
    if !(finite && settle >= 0.0 && batch >= sample && measure >= 2.0 * batch && length > 0.0) {
        return Err(format!(
            "--settle must be finite and >= 0, --batch finite and >= {sample} s, --measure at least two batches \
             ({} s), --length finite and > 0",
            show(2.0 * batch)
        ));
    }
    if !(dt.is_finite() && dt > 0.0 && dt <= sample) {
        return Err(format!("--dt: {dt:e} s: expected a time step in (0, {sample}] s (samples are {sample} s apart)"));
    }
    Ok(())
}
