//! A scene file runs without the caller naming the geometry type (`Scene::build`, a
//! `Box<dyn AnySimulation>`), bitwise as the typed builder would.

use drumdem::scene::Scene;

fn scene(ends: &str) -> Scene {
    Scene::from_toml(&format!(
        "[drum]\nradius_m = 0.02\nlength_m = 0.03\nends = \"{ends}\"\n[particles]\ncount = 300\nseed = 4\n[run]\nthreads = 2\n"
    ))
    .unwrap()
}

#[test]
fn a_scene_runs_behind_a_trait_object_with_the_typed_bits() {
    for ends in ["periodic", "capped"] {
        let s = scene(ends);
        let mut dynamic = s.build().unwrap();
        dynamic.run_steps(400).unwrap();
        let typed = if ends == "periodic" {
            let mut t = s.periodic_builder().unwrap().build().unwrap();
            t.run_steps(400).unwrap();
            t.state_hash()
        } else {
            let mut t = s.capped_builder().unwrap().build().unwrap();
            t.run_steps(400).unwrap();
            t.state_hash()
        };
        assert_eq!(dynamic.state_hash(), typed, "{ends}");
        assert!(dynamic.describe().contains(if ends == "periodic" { "Periodic" } else { "Capped" }));
        assert_eq!(dynamic.steps(), 400);
    }
}

#[test]
fn observers_checkpoints_and_speed_changes_go_through_the_trait_object() {
    use std::sync::{Arc, Mutex};
    let s = scene("capped");
    let mut a = s.build().unwrap();
    let seen = Arc::new(Mutex::new(0u32));
    let count = Arc::clone(&seen);
    a.attach_boxed(10, Box::new(move |_: &drumdem::Frame<'_>| *count.lock().unwrap() += 1)).unwrap();
    a.run_steps(100).unwrap();
    assert_eq!(*seen.lock().unwrap(), 11, "once at attach, then every 10 steps");
    let dir = std::env::temp_dir().join(format!("drumdem-scene-dyn-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    a.save_checkpoint(&dir.join("a.ckpt")).unwrap();
    let mut b = s.build().unwrap();
    b.attach_boxed(10, Box::new(|_: &drumdem::Frame<'_>| {})).unwrap();
    b.restore_checkpoint(&dir.join("a.ckpt")).unwrap();
    assert_eq!(a.state_hash(), b.state_hash());
    a.set_drum_speed(0.0).unwrap();
    drumdem::vtk::write_surface_mesh(dir.join("drum.vtp"), &a.surface().unwrap(), a.time()).unwrap();
    std::fs::remove_dir_all(&dir).unwrap();
}
