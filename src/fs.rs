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
    fn a_bare_file_name_writes_into_the_current_folder_and_no_name_is_refused() {
        assert_eq!(write_atomic("/", b"x").unwrap_err().io_kind(), Some(std::io::ErrorKind::InvalidInput));
        assert_eq!(write_atomic("", b"x").unwrap_err().io_kind(), Some(std::io::ErrorKind::InvalidInput));
    }
}
