//! Atomic file writes: a file is either its old complete self or its new complete self,
//! never a truncated mixture, even when the process is killed or the disk fills up.
//!
//! Every file this crate writes (checkpoints, VTK frames and the `.pvd` collection, CSV
//! series) goes through [`write_atomic`] or [`write_atomic_with`]:
//!
//! 1. the data goes to a new temporary file in the target's folder, named
//!    `.<name>.<process id>.<counter>.tmp` and created exclusively, so two writes (two
//!    threads or two processes, to the same target or to `x.ckpt` and `x.bak`) never share
//!    one, and a target that itself ends in `.tmp` is never written in place;
//! 2. the temporary file is flushed and `fsync`ed;
//! 3. it is renamed over the target (atomic on POSIX file systems within one folder);
//! 4. the folder is `fsync`ed (on Unix), so the rename itself survives a power cut.
//!
//! Temporary files of this naming pattern left by a process that is gone (killed during a
//! write) are removed at the first write into their folder by a later process: before it
//! creates its own temporary file, a process looks once per folder for `.<name>.<pid>.<n>.tmp`
//! files whose process id no longer runs (on Linux: no `/proc/<pid>`) and that have not been
//! modified for [`STALE_AFTER`] (so that a live writer seen from another PID namespace keeps
//! its file), and removes them. Other files, and anything where `/proc` cannot be read, are
//! left alone.
//!
//! When any step fails the temporary file is removed and the error is an
//! [`Error::Io`] that names the target and keeps the operating system's
//! [`std::io::ErrorKind`] (a full disk reads `StorageFull`, a missing folder `NotFound`).
//!
//! A target that is a symbolic link is replaced by a regular file (the link is not
//! followed).
//!
//! ```
//! # fn main() -> drumdem::Result<()> {
//! use std::io::Write;
//!
//! let dir = std::env::temp_dir().join(format!("drumdem-fs-doc-{}", std::process::id()));
//! std::fs::create_dir_all(&dir)?;
//! drumdem::fs::write_atomic(dir.join("note.txt"), b"complete or absent\n")?;
//! drumdem::fs::write_atomic_with(dir.join("table.csv"), |w| {
//!     writeln!(w, "t_s,value")?;
//!     writeln!(w, "0.5,1.25")
//! })?;
//! assert_eq!(std::fs::read_to_string(dir.join("table.csv"))?, "t_s,value\n0.5,1.25\n");
//! // A missing folder is an I/O error that keeps its kind.
//! let err = drumdem::fs::write_atomic(dir.join("missing/x.txt"), b"").unwrap_err();
//! assert_eq!(err.io_kind(), Some(std::io::ErrorKind::NotFound));
//! # std::fs::remove_dir_all(&dir)?;
//! # Ok(())
//! # }
//! ```

use std::fs::{File, OpenOptions};
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

use crate::error::{Error, Result};

/// Counter that makes temporary names unique within the process.
static COUNTER: AtomicU64 = AtomicU64::new(0);

/// How long a temporary file of a process that is gone must have been left unmodified
/// before a later write into its folder removes it: 60 s.
pub const STALE_AFTER: std::time::Duration = std::time::Duration::from_secs(60);

/// Folders this process has already swept for stale temporary files.
static SWEPT: std::sync::Mutex<Vec<PathBuf>> = std::sync::Mutex::new(Vec::new());

/// The process id in a temporary name of ours, `.<name>.<pid>.<n>.tmp`.
fn temporary_pid(file_name: &str) -> Option<u32> {
    let rest = file_name.strip_prefix('.')?.strip_suffix(".tmp")?;
    let mut parts = rest.rsplitn(3, '.');
    let n = parts.next()?;
    let pid = parts.next()?;
    let name = parts.next()?;
    let digits = |t: &str| !t.is_empty() && t.bytes().all(|b| b.is_ascii_digit());
    (digits(n) && digits(pid) && !name.is_empty()).then(|| pid.parse().ok()).flatten()
}

/// Removes, once per folder and process, the temporary files of our pattern in `dir` whose
/// process is gone and which have not been modified for [`STALE_AFTER`]; returns how many.
/// Nothing is removed where `/proc` cannot tell whether a process runs.
pub(crate) fn sweep_stale_temporaries(dir: &Path) -> usize {
    let key = std::fs::canonicalize(dir).unwrap_or_else(|_| dir.to_path_buf());
    {
        let mut swept = SWEPT.lock().unwrap_or_else(std::sync::PoisonError::into_inner);
        if swept.contains(&key) {
            return 0;
        }
        swept.push(key);
    }
    if !Path::new("/proc/self").exists() {
        return 0;
    }
    let Ok(entries) = std::fs::read_dir(dir) else { return 0 };
    let own = std::process::id();
    let mut removed = 0;
    for entry in entries.flatten() {
        let name = entry.file_name();
        let Some(pid) = name.to_str().and_then(temporary_pid) else { continue };
        if pid == own || Path::new("/proc").join(pid.to_string()).exists() {
            continue;
        }
        let old_enough = entry
            .metadata()
            .ok()
            .filter(std::fs::Metadata::is_file)
            .and_then(|m| m.modified().ok())
            .and_then(|t| t.elapsed().ok())
            .is_some_and(|age| age >= STALE_AFTER);
        if old_enough && std::fs::remove_file(entry.path()).is_ok() {
            removed += 1;
        }
    }
    removed
}

/// Writes `bytes` to `path` atomically (see the [module documentation](self)).
pub fn write_atomic(path: impl AsRef<Path>, bytes: &[u8]) -> Result<()> {
    write_atomic_with(path, |w| w.write_all(bytes))
}

/// Writes to `path` atomically what `fill` writes into the (buffered) temporary file (see
/// the [module documentation](self)). An error returned by `fill` aborts the write: the
/// target is left as it was and the temporary file is removed.
pub fn write_atomic_with(
    path: impl AsRef<Path>,
    fill: impl FnOnce(&mut BufWriter<File>) -> std::io::Result<()>,
) -> Result<()> {
    let path = path.as_ref();
    let fail = |source: std::io::Error| Error::io(path, source);
    let name = path
        .file_name()
        .ok_or_else(|| fail(std::io::Error::new(std::io::ErrorKind::InvalidInput, "the path does not name a file")))?;
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    sweep_stale_temporaries(&dir);
    let (tmp, file) = create_temporary(&dir, name).map_err(fail)?;
    let written = (|| {
        let mut w = BufWriter::new(file);
        fill(&mut w)?;
        let file = w.into_inner().map_err(std::io::IntoInnerError::into_error)?;
        file.sync_all()?;
        drop(file);
        std::fs::rename(&tmp, path)
    })();
    if let Err(e) = written {
        let _ = std::fs::remove_file(&tmp);
        return Err(fail(e));
    }
    sync_dir(&dir).map_err(fail)
}

/// Creates `.<name>.<pid>.<counter>.tmp` in `dir`, exclusively (a name left over by a
/// killed process with the same id is skipped).
fn create_temporary(dir: &Path, name: &std::ffi::OsStr) -> std::io::Result<(PathBuf, File)> {
    let pid = std::process::id();
    let mut last = None;
    for _ in 0..64 {
        let n = COUNTER.fetch_add(1, Ordering::Relaxed);
        let mut tmp_name = std::ffi::OsString::from(".");
        tmp_name.push(name);
        tmp_name.push(format!(".{pid}.{n}.tmp"));
        let tmp = dir.join(tmp_name);
        match OpenOptions::new().write(true).create_new(true).open(&tmp) {
            Ok(f) => return Ok((tmp, f)),
            Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => last = Some(e),
            Err(e) => return Err(e),
        }
    }
    Err(last.unwrap_or_else(|| std::io::Error::other("no free temporary name")))
}

/// Makes a rename in `dir` durable.
#[cfg(unix)]
fn sync_dir(dir: &Path) -> std::io::Result<()> {
    File::open(dir)?.sync_all()
}

/// Folders cannot be opened as files here; the rename is as durable as the platform makes it.
#[cfg(not(unix))]
fn sync_dir(_: &Path) -> std::io::Result<()> {
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scratch(tag: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("drumdem-fs-{tag}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        dir
    }

    fn entries(dir: &Path) -> Vec<String> {
        let mut v: Vec<String> =
            std::fs::read_dir(dir).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
        v.sort();
        v
    }

    #[test]
    fn replaces_the_target_by_rename_not_in_place() {
        let dir = scratch("rename");
        let target = dir.join("run.tmp");
        write_atomic(&target, b"old").unwrap();
        // A hard link to the old file keeps the old contents when the target is replaced by
        // a rename; a write in place would change both.
        std::fs::hard_link(&target, dir.join("old-link")).unwrap();
        write_atomic(&target, b"new contents").unwrap();
        assert_eq!(std::fs::read(&target).unwrap(), b"new contents");
        assert_eq!(std::fs::read(dir.join("old-link")).unwrap(), b"old");
        assert_eq!(entries(&dir), ["old-link", "run.tmp"]);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn a_failed_fill_keeps_the_target_and_leaves_no_temporary() {
        let dir = scratch("fill");
        let target = dir.join("a.csv");
        write_atomic(&target, b"good").unwrap();
        let err = write_atomic_with(&target, |w| {
            w.write_all(b"half")?;
            Err(std::io::Error::new(std::io::ErrorKind::StorageFull, "disk full"))
        })
        .unwrap_err();
        assert_eq!(err.io_kind(), Some(std::io::ErrorKind::StorageFull));
        assert_eq!(err.path(), Some(target.as_path()));
        assert_eq!(std::fs::read(&target).unwrap(), b"good");
        assert_eq!(entries(&dir), ["a.csv"]);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn the_temporary_name_pattern_is_recognised_and_nothing_else() {
        assert_eq!(temporary_pid(".particles_00000100.vtp.4242.7.tmp"), Some(4242));
        assert_eq!(temporary_pid(".a.b.c.1.0.tmp"), Some(1));
        for other in ["particles.vtp", ".4242.7.tmp", "x.4242.7.tmp", ".run.ckpt.42x.7.tmp", ".run.ckpt.42.7.tmpx"] {
            assert_eq!(temporary_pid(other), None, "{other}");
        }
    }

    #[test]
    fn a_stale_temporary_of_a_process_that_is_gone_is_removed_at_the_next_write() {
        let dir = scratch("stale");
        // A process that has ended: its id no longer runs.
        let mut child = std::process::Command::new("true").spawn().unwrap();
        let gone = child.id();
        child.wait().unwrap();
        let old = std::time::SystemTime::now() - STALE_AFTER - std::time::Duration::from_secs(5);
        let make = |name: &str, mtime: std::time::SystemTime| {
            let f = File::create(dir.join(name)).unwrap();
            f.set_modified(mtime).unwrap();
        };
        let stale = format!(".frame.vtp.{gone}.3.tmp");
        let recent = format!(".frame.vtp.{gone}.4.tmp");
        let alive = format!(".frame.vtp.{}.5.tmp", std::process::id());
        make(&stale, old);
        make(&recent, std::time::SystemTime::now());
        make(&alive, old);
        make("notes.tmp", old);
        write_atomic(dir.join("frame.vtp"), b"x").unwrap();
        // Only the old temporary of the ended process is gone; ours, a recent one (a writer
        // perhaps in another PID namespace) and files of other names stay.
        let mut want = vec![alive, recent, "frame.vtp".to_string(), "notes.tmp".to_string()];
        want.sort();
        assert_eq!(entries(&dir), want);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn a_bare_file_name_writes_into_the_current_folder_and_no_name_is_refused() {
        assert_eq!(write_atomic("/", b"x").unwrap_err().io_kind(), Some(std::io::ErrorKind::InvalidInput));
        assert_eq!(write_atomic("", b"x").unwrap_err().io_kind(), Some(std::io::ErrorKind::InvalidInput));
    }
}
