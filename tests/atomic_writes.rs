//! Every file drumdem writes is replaced atomically: a unique temporary file in the same
//! folder, then a rename; a failed write leaves no temporary file and keeps the operating
//! system's error kind.

use std::io::ErrorKind;
use std::path::{Path, PathBuf};

use drumdem::prelude::*;
use drumdem::vtk::VtkOutput;

fn scratch(tag: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("drumdem-atomic-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// The folder's entries, sorted.
fn entries(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> =
        std::fs::read_dir(dir).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
    v.sort();
    v
}

fn small() -> Simulation<LinearSpringDashpot, Drum<Periodic>> {
    SimulationBuilder::new()
        .geometry(Drum::periodic(0.02, 0.02, rpm(10.0)))
        .fill(Fill::lattice(60))
        .seed(5)
        .threads(1)
        .build()
        .unwrap()
}

#[test]
fn a_checkpoint_named_run_tmp_is_replaced_not_written_in_place() {
    let dir = scratch("runtmp");
    let target = dir.join("run.tmp");
    let mut sim = small();
    sim.save_checkpoint(&target).unwrap();
    let first = std::fs::read(&target).unwrap();
    // A second name for the first file: a write in place would change it too.
    std::fs::hard_link(&target, dir.join("first")).unwrap();
    sim.run_steps(20).unwrap();
    sim.save_checkpoint(&target).unwrap();
    assert_eq!(std::fs::read(dir.join("first")).unwrap(), first, "run.tmp was rewritten in place");
    assert_eq!(std::fs::read(&target).unwrap(), sim.checkpoint_bytes());
    let mut other = small();
    other.restore_checkpoint(&target).unwrap();
    assert_eq!(other.steps(), 20);
    assert_eq!(entries(&dir), ["first", "run.tmp"], "no temporary file is left");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn two_threads_saving_ckpt_and_bak_at_once_never_collide() {
    let dir = scratch("threads");
    let bytes = small().checkpoint_bytes();
    let (a, b) = (dir.join("x.ckpt"), dir.join("x.bak"));
    let errors: Vec<String> = std::thread::scope(|s| {
        // One simulation per thread (a simulation's observers need not be Sync).
        let run = |path: PathBuf| {
            s.spawn(move || {
                let sim = small();
                (0..300).filter_map(|_| sim.save_checkpoint(&path).err()).map(|e| e.to_string()).collect()
            })
        };
        let (ha, hb) = (run(a.clone()), run(b.clone()));
        let mut e: Vec<String> = ha.join().unwrap();
        e.extend(hb.join().unwrap());
        e
    });
    assert!(errors.is_empty(), "{} errors in 600 saves, first: {}", errors.len(), errors[0]);
    assert_eq!(std::fs::read(&a).unwrap(), bytes);
    assert_eq!(std::fs::read(&b).unwrap(), bytes);
    assert_eq!(entries(&dir), ["x.bak", "x.ckpt"]);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn failed_checkpoint_writes_keep_the_error_kind_and_leave_nothing_behind() {
    let dir = scratch("fail");
    let sim = small();
    // A missing folder.
    let err = sim.save_checkpoint(dir.join("missing/x.ckpt")).unwrap_err();
    assert_eq!(err.io_kind(), Some(ErrorKind::NotFound), "{err:?}");
    assert!(err.to_string().contains("missing/x.ckpt"), "{err}");
    // A folder replaced by a file.
    std::fs::write(dir.join("plain"), b"not a folder").unwrap();
    let err = sim.save_checkpoint(dir.join("plain/x.ckpt")).unwrap_err();
    assert_eq!(err.io_kind(), Some(ErrorKind::NotADirectory), "{err:?}");
    // A target that is a (non-empty) folder: the temporary file is written, the rename
    // fails, and the temporary file must go.
    std::fs::create_dir_all(dir.join("x.ckpt/inner")).unwrap();
    let err = sim.save_checkpoint(dir.join("x.ckpt")).unwrap_err();
    assert!(err.io_kind().is_some(), "an I/O error, not a refused checkpoint: {err:?}");
    assert!(!matches!(err, Error::Checkpoint { .. }));
    assert_eq!(entries(&dir), ["plain", "x.ckpt"], "no temporary file is left");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// The `file` attributes of a `.pvd` collection, checking that it is a complete document.
fn listed_frames(pvd: &Path) -> Vec<String> {
    let text = std::fs::read_to_string(pvd).unwrap();
    assert!(text.starts_with("<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\""), "{text}");
    assert!(text.ends_with("</Collection>\n</VTKFile>\n"), "{text}");
    text.split("<DataSet ")
        .skip(1)
        .map(|tag| {
            let at = tag.find("file=\"").unwrap() + 6;
            tag[at..at + tag[at..].find('"').unwrap()].to_string()
        })
        .collect()
}

#[test]
fn the_collection_lists_only_complete_frames_and_is_replaced_by_rename() {
    let dir = scratch("vtk");
    let mut sim = small();
    // The frame of step 20 cannot be written: its name is taken by a non-empty folder. (The
    // run goes on past it by choice, OutputFailure::Warn; by default it would stop there,
    // tests/output_failure.rs.)
    std::fs::create_dir_all(dir.join("particles_00000020.vtp/blocked")).unwrap();
    let id = sim.attach(10, VtkOutput::new(&dir).unwrap().on_failure(drumdem::OutputFailure::Warn)).unwrap();
    sim.run_steps(10).unwrap();
    let pvd = dir.join("particles.pvd");
    std::fs::hard_link(&pvd, dir.join("snapshot.pvd")).unwrap();
    sim.run_steps(30).unwrap();
    let out = sim.observer::<VtkOutput>(id).unwrap();
    let err = out.error().expect("the blocked frame is reported");
    assert!(err.contains("particles_00000020.vtp"), "{err}");
    let listed = listed_frames(&pvd);
    assert_eq!(
        listed,
        ["particles_00000000.vtp", "particles_00000010.vtp", "particles_00000030.vtp", "particles_00000040.vtp"]
    );
    for f in &listed {
        let data = std::fs::read(dir.join(f)).unwrap();
        assert!(data.ends_with(b"</AppendedData>\n</VTKFile>\n"), "{f} is complete");
    }
    // The collection of step 10 was replaced, not rewritten in place.
    assert_eq!(listed_frames(&dir.join("snapshot.pvd")), ["particles_00000000.vtp", "particles_00000010.vtp"]);
    assert!(entries(&dir).iter().all(|e| !e.ends_with(".tmp")), "no temporary file is left: {:?}", entries(&dir));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn csv_series_are_written_atomically() {
    use drumdem::dispersion::{Sample, write_csv};
    let dir = scratch("csv");
    let path = dir.join("series.csv");
    let s = |t: f64| Sample { t, mean: 0.0, msd: 1e-6 * t, corrected: 1e-6 * t };
    write_csv(&path, &[s(1.0)]).unwrap();
    std::fs::hard_link(&path, dir.join("before")).unwrap();
    write_csv(&path, &[s(1.0), s(2.0)]).unwrap();
    assert_eq!(std::fs::read_to_string(dir.join("before")).unwrap().lines().count(), 2);
    assert_eq!(std::fs::read_to_string(&path).unwrap().lines().count(), 3);
    let err = write_csv(dir.join("no/such/series.csv"), &[s(1.0)]).unwrap_err();
    assert_eq!(err.io_kind(), Some(ErrorKind::NotFound));
    assert_eq!(entries(&dir), ["before", "series.csv"]);
    std::fs::remove_dir_all(&dir).unwrap();
}

/// An observer whose saved state cannot be produced: its `save` panics.
struct PanicsOnSave;

impl Observer for PanicsOnSave {
    fn observe(&mut self, _: &Frame<'_>) {}
    fn save(&self) -> Option<Vec<u8>> {
        panic!("this observer cannot save")
    }
}

#[test]
fn an_observer_that_panics_while_saving_leaves_no_file_behind() {
    // The checkpoint is streamed into its temporary file; the observers' states are taken
    // before that file is opened, so a panic in one leaves nothing half-written.
    let dir = scratch("panic");
    let target = dir.join("run.ckpt");
    let mut sim = small();
    sim.save_checkpoint(&target).unwrap();
    let good = std::fs::read(&target).unwrap();
    sim.attach(1, PanicsOnSave).unwrap();
    let r = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| sim.save_checkpoint(&target)));
    assert!(r.is_err(), "the observer's panic reaches the caller");
    assert_eq!(entries(&dir), ["run.ckpt"], "no temporary file is left");
    assert_eq!(std::fs::read(&target).unwrap(), good, "the old checkpoint is kept");
    std::fs::remove_dir_all(&dir).unwrap();
}
