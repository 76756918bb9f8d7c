//! Checkpoints: restart then continue is bitwise identical to an uninterrupted run (any
//! thread count); other versions, truncated or corrupted files and other scenes are refused
//! without touching the running simulation.

use drumdem::prelude::*;

fn builder(threads: usize) -> SimulationBuilder<LinearSpringDashpot, Drum<Periodic>> {
    SimulationBuilder::new()
        .geometry(Drum::periodic(0.02, 0.03, rpm(10.0)))
        .fill(Fill::lattice(400))
        .seed(9)
        .threads(threads)
}

fn state<G: Geometry>(sim: &Simulation<LinearSpringDashpot, G>) -> Vec<u64> {
    let p = sim.particles();
    let mut out = vec![sim.steps(), sim.time().to_bits()];
    for i in 0..p.len() {
        out.push(p.ids()[i] as u64);
        out.push(p.images()[i] as u64);
        for v in [p.positions()[i], p.velocities()[i], p.angular_velocities()[i], p.forces()[i], p.torques()[i]] {
            out.extend(v.iter().map(|c| c.to_bits()));
        }
    }
    out.extend(sim.pair_history().iter().flat_map(|h| h.iter().map(|c| c.to_bits())));
    out.extend(sim.wall_history().iter().flat_map(|h| h.iter().map(|c| c.to_bits())));
    out
}

/// An observer with state: counts its calls and sums the kinetic energy it saw.
#[derive(Default)]
struct Tally {
    calls: u64,
    energy: f64,
}
impl Observer for Tally {
    fn observe(&mut self, f: &Frame<'_>) {
        self.calls += 1;
        self.energy += f.particles.kinetic_energy();
    }
    fn save(&self) -> Option<Vec<u8>> {
        Some([self.calls.to_le_bytes(), self.energy.to_le_bytes()].concat())
    }
    fn load(&mut self, b: &[u8]) -> drumdem::Result<()> {
        if b.len() != 16 {
            return Err(Error::checkpoint("tally state"));
        }
        self.calls = u64::from_le_bytes(b[..8].try_into().unwrap());
        self.energy = f64::from_le_bytes(b[8..].try_into().unwrap());
        Ok(())
    }
}

#[test]
fn restart_is_bitwise_identical_to_an_uninterrupted_run() {
    let mut a = builder(1).build().unwrap();
    let ta = a.attach(100, Tally::default()).unwrap();
    // An odd step count: the AB3 history ring is then in its second orientation.
    a.run_steps(1501).unwrap();
    let path = std::env::temp_dir().join(format!("drumdem-ck-{}.bin", std::process::id()));
    a.save_checkpoint(&path).unwrap();
    a.run_steps(1499).unwrap();

    for threads in [1, 2] {
        let mut b = builder(threads).build().unwrap();
        let tb = b.attach(100, Tally::default()).unwrap();
        b.restore_checkpoint(&path).unwrap();
        assert_eq!(b.steps(), 1501);
        b.run_steps(1499).unwrap();
        assert!(state(&a) == state(&b), "restart with {threads} threads differs from the uninterrupted run");
        let (x, y) = (a.observer::<Tally>(ta).unwrap(), b.observer::<Tally>(tb).unwrap());
        assert_eq!((x.calls, x.energy.to_bits()), (y.calls, y.energy.to_bits()), "observer state");
    }
    std::fs::remove_file(&path).unwrap();
}

#[test]
fn damaged_or_foreign_checkpoints_are_refused_and_change_nothing() {
    let mut a = builder(1).build().unwrap();
    a.run_steps(300).unwrap();
    let good = a.checkpoint_bytes();
    let mut b = builder(1).build().unwrap();
    b.run_steps(10).unwrap();
    let before = state(&b);

    let mut truncated = good.clone();
    truncated.truncate(good.len() / 2);
    let mut corrupted = good.clone();
    let mid = good.len() / 2;
    corrupted[mid] ^= 0x40;
    let mut version = good.clone();
    version[8..12].copy_from_slice(&99u32.to_le_bytes());
    let cases = [
        ("truncated", truncated, "truncated"),
        ("corrupted", corrupted, "corrupted"),
        ("other version", version, "format version 99, this build reads versions 1 to 5"),
        ("not a checkpoint", b"hello world, this is not a checkpoint".to_vec(), "bad magic"),
    ];
    for (what, bytes, expect) in cases {
        let err = b.restore_bytes(&bytes).unwrap_err();
        println!("{what}: {err}");
        assert!(err.to_string().contains(expect), "{what}: {err}");
        assert!(state(&b) == before, "{what}: a refused checkpoint changed the simulation");
    }

    // Another scene: a different time step.
    let mut c = builder(1).dt(5e-6).build().unwrap();
    let err = c.restore_bytes(&good).unwrap_err();
    println!("other scene: {err}");
    assert!(err.to_string().contains("another scene"));

    // The good one restores.
    b.restore_bytes(&good).unwrap();
    assert!(state(&b) == state(&a));
}

#[test]
fn dispersion_sampling_resumes_bitwise() {
    // The reproduction's pattern on a small scene: sample axial displacements, checkpoint
    // mid-run, resume in a fresh simulation; the series must equal the uninterrupted one.
    use drumdem::dispersion::{AxialSampler, Tracked};
    let sampler = || AxialSampler::new(Tracked::All, 5, 4);
    let mut a = builder(1).build().unwrap();
    let ia = a.attach(50, sampler()).unwrap();
    a.run_steps(1000).unwrap();
    let bytes = a.checkpoint_bytes();
    a.run_steps(1000).unwrap();
    let mut b = builder(2).build().unwrap();
    let ib = b.attach(50, sampler()).unwrap();
    b.restore_bytes(&bytes).unwrap();
    b.run_steps(1000).unwrap();
    let (sa, sb) = (a.observer::<AxialSampler>(ia).unwrap(), b.observer::<AxialSampler>(ib).unwrap());
    assert_eq!(sa.origins(), 4);
    for k in 0..4 {
        assert_eq!(sa.origin_series(k), sb.origin_series(k), "origin {k}");
    }
    assert!(sa.origin_series(0).unwrap().len() > 30);
}

#[test]
fn a_checkpoint_taken_before_the_first_step_restores() {
    // No pair list exists yet: restoring must not plan force blocks over it.
    let mut a = builder(2).build().unwrap();
    let bytes = a.checkpoint_bytes();
    let mut b = builder(2).build().unwrap();
    b.restore_bytes(&bytes).unwrap();
    a.run_steps(200).unwrap();
    b.run_steps(200).unwrap();
    assert!(state(&a) == state(&b), "restart from step 0 differs from the uninterrupted run");
}

/// Saves a state and refuses every state it is given.
struct Picky;
impl Observer for Picky {
    fn observe(&mut self, _: &Frame<'_>) {}
    fn save(&self) -> Option<Vec<u8>> {
        Some(vec![1])
    }
    fn load(&mut self, _: &[u8]) -> drumdem::Result<()> {
        Err(Error::checkpoint("picky"))
    }
}

#[test]
fn an_observer_that_refuses_its_state_leaves_the_others_unchanged() {
    let mut a = builder(1).build().unwrap();
    a.attach(10, Tally::default()).unwrap();
    a.attach(10, Picky).unwrap();
    a.run_steps(200).unwrap();
    let bytes = a.checkpoint_bytes();
    let mut b = builder(1).build().unwrap();
    let tb = b.attach(10, Tally::default()).unwrap();
    b.attach(10, Picky).unwrap();
    b.run_steps(30).unwrap();
    let (before, tally) = (state(&b), b.observer::<Tally>(tb).map(|t| (t.calls, t.energy.to_bits())).unwrap());
    let err = b.restore_bytes(&bytes).unwrap_err();
    assert!(err.to_string().contains("picky"), "{err}");
    assert!(state(&b) == before, "the simulation changed");
    let after = b.observer::<Tally>(tb).map(|t| (t.calls, t.energy.to_bits())).unwrap();
    assert_eq!(after, tally, "the first observer kept the refused checkpoint's state");
}

#[test]
fn a_restore_with_other_observers_says_what_to_do() {
    let mut a = builder(1).build().unwrap();
    a.attach(10, Tally::default()).unwrap();
    a.run_steps(50).unwrap();
    let bytes = a.checkpoint_bytes();
    // None attached: refused, naming both counts and the two ways on.
    let mut b = builder(1).build().unwrap();
    let err = b.restore_bytes(&bytes).unwrap_err().to_string();
    println!("{err}");
    assert!(err.contains("1 observers saved, 0 attached"), "{err}");
    assert!(err.contains("attach the same observers") && err.contains("restore_state_from"), "{err}");
    // The way it offers: the state continues, the observers are this simulation's.
    b.restore_state_from(&bytes).unwrap();
    assert_eq!(b.steps(), 50);
    assert_eq!(state(&b), state(&a));
}

#[test]
fn a_refusal_names_each_setting_that_differs_with_both_values() {
    let mut a = builder(1).build().unwrap();
    a.run_steps(20).unwrap();
    let bytes = a.checkpoint_bytes();
    // Another drum speed and another gravity: two settings, two lines.
    let mut b = builder(1)
        .geometry(Drum::periodic(0.02, 0.03, rpm(20.0)))
        .gravity(drumdem::math::vec3(0.0, -9.0, 0.0))
        .build()
        .unwrap();
    let err = b.restore_bytes(&bytes).unwrap_err();
    let text = err.to_string();
    println!("{text}");
    let lines: Vec<&str> = text.lines().skip(1).filter(|l| l.starts_with("  ")).collect();
    assert_eq!(lines.len(), 2, "one line per setting: {text}");
    assert!(lines[0].contains("geometry omega: 1.0472 in the checkpoint, 2.0944 here"), "{text}");
    assert!(lines[1].contains("gravity 1: -9.81 in the checkpoint, -9 here"), "{text}");
    assert!(text.len() < 400, "{} characters: {text}", text.len());
    assert!(text.contains("restore_state_from"), "both carry over: {text}");
    assert!(matches!(err, Error::CheckpointMismatch { field: "geometry", carries_over: true, .. }));
}

#[test]
fn a_staged_run_restores_plainly_at_its_current_speed() {
    // The guide's stage workflow: build at rest, let the bed settle, then turn the drum. A
    // checkpoint taken after the speed change restores into a simulation built the same way
    // (at rest) and continues at the saved speed, bit for bit.
    let at_rest = || builder(1).geometry(Drum::periodic(0.02, 0.03, 0.0));
    let mut a = at_rest().build().unwrap();
    a.run_steps(200).unwrap();
    a.set_drum_speed(rpm(10.0)).unwrap();
    a.run_steps(100).unwrap();
    let bytes = a.checkpoint_bytes();
    let mut b = at_rest().build().unwrap();
    b.restore_bytes(&bytes).unwrap();
    assert_eq!(b.state_hash(), a.state_hash());
    a.run_steps(150).unwrap();
    b.run_steps(150).unwrap();
    assert_eq!(state(&b), state(&a), "continued at 10 rpm, as the saved run");
    assert_eq!(b.phase(), a.phase());
    // A simulation built at another speed still differs in its scene and is refused.
    let mut c = builder(1).geometry(Drum::periodic(0.02, 0.03, rpm(20.0))).build().unwrap();
    let text = c.restore_bytes(&bytes).unwrap_err().to_string();
    assert!(text.contains("geometry omega: 0 in the checkpoint, 2.0944 here"), "{text}");
}
