//! Issue 36, item 4: an output that cannot be written stops the run with the error by
//! default (a ParaView frame, a mixing CSV; the `drum` example then exits non-zero), and a
//! user can opt into warn-and-continue. The full-disk case runs the `drum` example on a
//! tmpfs of 3 MB where `mount` is allowed (root); the folder-removed case runs everywhere.

use std::path::{Path, PathBuf};

use drumdem::OutputFailure;
use drumdem::mixing::{Lacey, MixingLog};
use drumdem::prelude::*;
use drumdem::vtk::VtkOutput;

fn scratch(tag: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("drumdem-outfail-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn sim() -> Simulation<LinearSpringDashpot, Drum<Periodic>> {
    SimulationBuilder::new()
        .geometry(Drum::periodic(0.02, 0.02, rpm(10.0)))
        .fill(Fill::lattice(60))
        .threads(1)
        .build()
        .unwrap()
}

#[test]
fn a_frame_that_cannot_be_written_stops_the_run_unless_told_to_go_on() {
    for policy in [OutputFailure::Stop, OutputFailure::Warn] {
        let dir = scratch(&format!("{policy:?}"));
        let mut s = sim();
        let id = s.attach(10, VtkOutput::new(dir.join("frames")).unwrap().on_failure(policy)).unwrap();
        s.run_steps(10).unwrap();
        // The folder disappears (a removed mount, a cleaned scratch space): the next frame fails.
        std::fs::remove_dir_all(dir.join("frames")).unwrap();
        let r = s.run_steps(30);
        let out = s.observer::<VtkOutput>(id).unwrap();
        assert_eq!(out.frames().len(), 2, "{policy:?}: frames 0 and 10 were written");
        assert!(out.error().is_some_and(|e| e.contains("particles_00000020.vtp")), "{:?}", out.error());
        match policy {
            OutputFailure::Stop => {
                let err = r.unwrap_err();
                println!("stop: {err}");
                assert_eq!(err.io_kind(), Some(std::io::ErrorKind::NotFound), "{err:?}");
                // The step completed: the state is the one after the step of the failed frame.
                assert_eq!(s.steps(), 20);
            }
            _ => {
                r.unwrap();
                assert_eq!(s.steps(), 40);
            }
        }
        std::fs::remove_dir_all(&dir).unwrap();
    }
}

#[test]
fn a_mixing_csv_that_cannot_be_written_stops_the_run() {
    let dir = scratch("csv");
    let mut s = sim();
    let log =
        MixingLog::new(Lacey::new(0, 0.01).unwrap(), 1, 2, (0.0, 0.02)).unwrap().with_csv(dir.join("csv")).unwrap();
    s.attach(10, log).unwrap();
    std::fs::remove_dir_all(dir.join("csv")).unwrap();
    let err = s.run_steps(10).unwrap_err();
    println!("{err}");
    assert!(err.to_string().contains("mixing.csv"), "{err}");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A tmpfs mounted for the test, unmounted when dropped.
struct Tmpfs(PathBuf);

impl Tmpfs {
    fn mount(dir: &Path, size: &str) -> Option<Self> {
        std::fs::create_dir_all(dir).ok()?;
        let ok = std::process::Command::new("mount")
            .args(["-t", "tmpfs", "-o", &format!("size={size}"), "tmpfs"])
            .arg(dir)
            .stderr(std::process::Stdio::null())
            .status()
            .is_ok_and(|s| s.success());
        ok.then(|| Tmpfs(dir.to_path_buf()))
    }
}

impl Drop for Tmpfs {
    fn drop(&mut self) {
        let _ = std::process::Command::new("umount").arg(&self.0).status();
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// The `drum` example built beside this test (cargo builds the examples for `cargo test`).
fn drum_example() -> PathBuf {
    let exe = std::env::current_exe().unwrap();
    let release = exe.parent().and_then(Path::parent).unwrap();
    release.join("examples").join(format!("drum{}", std::env::consts::EXE_SUFFIX))
}

#[test]
fn drum_on_a_full_disk_exits_non_zero_and_can_be_told_to_go_on() {
    let dir = std::env::temp_dir().join(format!("drumdem-full-disk-{}", std::process::id()));
    // 3 MB: the drum's surface and the first frame of 11 220 particles (1.9 MB) fit, the
    // second frame does not.
    let Some(disk) = Tmpfs::mount(&dir, "3m") else {
        println!("skipped: cannot mount a tmpfs here (not root); the folder-removed test covers the library");
        return;
    };
    let drum = drum_example();
    assert!(drum.exists(), "{} is built with the tests", drum.display());
    let run = |extra: &[&str]| {
        let _ = std::fs::remove_dir_all(disk.0.join("vtk"));
        let out = std::process::Command::new(&drum)
            .args(["--seconds", "0.003", "--every", "0.001", "--threads", "1", "--quiet", "--vtk"])
            .arg(disk.0.join("vtk"))
            .args(["--vtk-every", "0.001"])
            .args(extra)
            .output()
            .unwrap();
        (out.status.code(), String::from_utf8_lossy(&out.stderr).into_owned())
    };
    let (code, stderr) = run(&[]);
    println!("drum --vtk on a full disk: exit {code:?}, stderr: {stderr}");
    assert_eq!(code, Some(1), "{stderr}");
    assert!(stderr.contains("No space left") || stderr.to_lowercase().contains("full"), "{stderr}");
    // The frames written before the disk filled are listed and complete; no temporary left.
    let names: Vec<String> = std::fs::read_dir(disk.0.join("vtk"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert!(names.iter().all(|n| !n.ends_with(".tmp")), "{names:?}");
    let pvd = std::fs::read_to_string(disk.0.join("vtk/particles.pvd")).unwrap();
    assert!(pvd.contains("particles_00000000.vtp") && !pvd.contains("particles_00000100.vtp"), "{pvd}");
    let (code, stderr) = run(&["--warn-output"]);
    println!("with --warn-output: exit {code:?}, stderr: {stderr}");
    assert_eq!(code, Some(0), "{stderr}");
    assert!(stderr.contains("warning") && stderr.contains("No space left"), "{stderr}");
}
