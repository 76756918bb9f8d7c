//! Issue 18, restart side: a restore checks every value it reads and names the particle and
//! the field; a checkpoint's state continues under changed settings (`restore_state_from`),
//! and a plain restore into another scene names the setting that differs.

use super::framing::frame;
use drumdem::prelude::*;

fn builder() -> SimulationBuilder<LinearSpringDashpot, Drum<Periodic>> {
    SimulationBuilder::new().geometry(Drum::periodic(0.02, 0.02, rpm(10.0))).fill(Fill::lattice(40)).seed(5).threads(1)
}

/// Byte offsets of the values in a checkpoint's payload (see `src/simulation/restart.rs`:
/// fingerprint, step, time, angle, then the per-particle arrays, each length-prefixed).
struct Layout {
    step: usize,
    time: usize,
    phase: usize,
    ids: usize,
    positions: usize,
    velocities: usize,
    spins: usize,
    radii: usize,
    masses: usize,
    inv_masses: usize,
    inv_inertias: usize,
    forces: usize,
    torques: usize,
}

fn layout(payload: &[u8], n: usize) -> Layout {
    let fp = u64::from_le_bytes(payload[..8].try_into().unwrap()) as usize;
    let mut o = 8 + fp;
    let (step, time, phase) = (o, o + 8, o + 16);
    o += 24;
    let mut next = |bytes_each: usize| {
        let at = o + 8;
        o += 8 + bytes_each * n;
        at
    };
    let ids = next(4);
    let (positions, velocities, spins) = (next(24), next(24), next(24));
    let (radii, masses, inv_masses, inv_inertias) = (next(8), next(8), next(8), next(8));
    let _images = next(4);
    let (forces, torques) = (next(24), next(24));
    Layout {
        step,
        time,
        phase,
        ids,
        positions,
        velocities,
        spins,
        radii,
        masses,
        inv_masses,
        inv_inertias,
        forces,
        torques,
    }
}

/// A checkpoint with one 8-byte (or 4-byte id) value replaced, hash recomputed.
fn mutated(good: &[u8], at: usize, bytes: &[u8]) -> Vec<u8> {
    let mut payload = good[20..good.len() - 8].to_vec();
    payload[at..at + bytes.len()].copy_from_slice(bytes);
    frame(good, &payload)
}

#[test]
fn restore_refuses_invalid_values_naming_particle_and_field() {
    let mut a = builder().build().unwrap();
    a.run_steps(50).unwrap();
    let good = a.checkpoint_bytes();
    let n = a.particles().len();
    let l = layout(&good[20..good.len() - 8], n);
    let ids = a.particles().ids().to_vec();
    let f = |x: f64| x.to_le_bytes().to_vec();
    let m3 = a.particles().masses()[3];
    // (what, offset, new bytes, expected id, expected field fragment)
    type Case<'a> = (&'a str, usize, Vec<u8>, Option<u32>, &'a str);
    let cases: Vec<Case> = vec![
        ("duplicate id", l.ids + 4, ids[0].to_le_bytes().to_vec(), Some(ids[0]), "id (a duplicate)"),
        ("id out of range", l.ids + 8, 1000u32.to_le_bytes().to_vec(), Some(1000), "id"),
        ("negative radius", l.radii + 3 * 8, f(-1e-3), Some(ids[3]), "radius"),
        ("infinite radius", l.radii + 3 * 8, f(f64::INFINITY), Some(ids[3]), "radius"),
        ("infinite mass", l.masses + 3 * 8, f(f64::INFINITY), Some(ids[3]), "mass"),
        ("zero mass", l.masses + 3 * 8, f(0.0), Some(ids[3]), "mass"),
        ("mass too dense", l.masses + 3 * 8, f(1e300), Some(ids[3]), "density"),
        ("mass inconsistent with its inverse", l.masses + 3 * 8, f(2.0 * m3), Some(ids[3]), "inverse mass"),
        ("zero inverse mass", l.inv_masses + 3 * 8, f(0.0), Some(ids[3]), "inverse mass"),
        ("NaN inverse inertia", l.inv_inertias + 3 * 8, f(f64::NAN), Some(ids[3]), "inverse moment of inertia"),
        ("NaN position", l.positions + 5 * 24 + 8, f(f64::NAN), Some(ids[5]), "position"),
        ("position outside the drum", l.positions + 5 * 24, f(1.0), Some(ids[5]), "position"),
        ("z outside the periodic cell", l.positions + 5 * 24 + 16, f(0.5), Some(ids[5]), "position z"),
        ("infinite velocity", l.velocities + 6 * 24, f(f64::INFINITY), Some(ids[6]), "velocity"),
        ("axial speed crossing the period", l.velocities + 6 * 24 + 16, f(1e12), Some(ids[6]), "axial velocity"),
        ("NaN spin", l.spins + 7 * 24 + 16, f(f64::NAN), Some(ids[7]), "angular velocity"),
        ("NaN force", l.forces + 8 * 24, f(f64::NAN), Some(ids[8]), "force"),
        ("infinite torque", l.torques + 9 * 24 + 8, f(f64::NEG_INFINITY), Some(ids[9]), "torque"),
        ("NaN time", l.time, f(f64::NAN), None, "time"),
        ("time not step · dt", l.time, f(1.0), None, "time"),
        ("infinite shell angle", l.phase, f(f64::INFINITY), None, "shell angle"),
        ("step u64::MAX", l.step, u64::MAX.to_le_bytes().to_vec(), None, "step"),
    ];
    let mut b = builder().build().unwrap();
    b.run_steps(7).unwrap();
    let before = b.state_hash();
    for (what, at, bytes, id, field) in cases {
        let err = b.restore_bytes(&mutated(&good, at, &bytes)).expect_err(what);
        println!("{what}: {err}");
        match &err {
            Error::CheckpointValue { id: got, field: name, .. } => {
                assert_eq!(*got, id, "{what}: {err}");
                assert!(name.contains(field), "{what}: field {name:?} lacks {field:?}");
            }
            e => panic!("{what}: not a CheckpointValue: {e:?}"),
        }
        if let Some(id) = id {
            assert!(err.to_string().contains(&format!("particle {id}: ")), "{what}: {err}");
        }
        assert_eq!(b.state_hash(), before, "{what}: a refused checkpoint changed the simulation");
        assert_eq!(b.steps(), 7);
    }
    // The unchanged checkpoint restores.
    b.restore_bytes(&good).unwrap();
    assert_eq!(b.state_hash(), a.state_hash());
}

#[test]
fn unreadable_checkpoint_file_is_an_io_error() {
    let mut b = builder().build().unwrap();
    let err = b.restore_checkpoint("/nonexistent-folder-drumdem/x.ckpt").unwrap_err();
    assert_eq!(err.io_kind(), Some(std::io::ErrorKind::NotFound), "{err:?}");
    assert!(err.to_string().contains("/nonexistent-folder-drumdem/x.ckpt"), "{err}");
    let err = b.restore_state_from("/nonexistent-folder-drumdem/x.ckpt").unwrap_err();
    assert_eq!(err.io_kind(), Some(std::io::ErrorKind::NotFound), "{err:?}");
}

#[test]
fn plain_restore_names_the_setting_that_differs() {
    let mut a = builder().build().unwrap();
    a.run_steps(20).unwrap();
    let good = a.checkpoint_bytes();
    let law = LinearSpringDashpot { mu: 0.9, ..LinearSpringDashpot::table1() };
    type Sim = Simulation<LinearSpringDashpot, Drum<Periodic>>;
    let cases: Vec<(&str, Sim, &str, &str)> = vec![
        ("dt", builder().dt(5e-6).build().unwrap(), "1e-5", "5e-6"),
        ("law", builder().law(law).build().unwrap(), "mu: 0.7", "mu: 0.9"),
        ("geometry", builder().geometry(Drum::periodic(0.02, 0.02, rpm(20.0))).build().unwrap(), "omega", "omega"),
        ("gravity", builder().gravity(vec3(0.0, -1.0, 0.0)).build().unwrap(), "-9.81", "-1.0"),
        ("particle count", builder().fill(Fill::lattice(41)).build().unwrap(), "40", "41"),
    ];
    for (field, mut sim, theirs, ours) in cases {
        let before = sim.state_hash();
        let err = sim.restore_bytes(&good).unwrap_err();
        let msg = err.to_string();
        println!("{field}: {msg}");
        match &err {
            Error::CheckpointMismatch { field: f, checkpoint, current, .. } => {
                assert_eq!(*f, field, "{msg}");
                assert!(checkpoint.contains(theirs) && current.contains(ours), "{msg}");
            }
            e => panic!("{field}: {e:?}"),
        }
        assert!(msg.contains("another scene") && msg.len() < 600, "{msg}");
        assert_eq!(sim.state_hash(), before);
    }
}

#[test]
fn a_settled_bed_continues_at_another_speed_and_friction() {
    let at_rest = || {
        SimulationBuilder::new().geometry(Drum::periodic(0.02, 0.02, 0.0)).fill(Fill::lattice(150)).seed(9).threads(1)
    };
    let mut settle = at_rest().build().unwrap();
    settle.run_steps(3000).unwrap();
    let saved = settle.checkpoint_bytes();
    let springs = settle.pair_history().iter().filter(|h| h.norm() > 0.0).count();
    assert!(springs > 0, "the settled bed has tangential springs");

    let law = LinearSpringDashpot { mu: 0.8, ..LinearSpringDashpot::table1() };
    let spin = || at_rest().geometry(Drum::periodic(0.02, 0.02, rpm(10.0))).law(law);
    let mut sim = spin().build().unwrap();
    // A plain restore refuses, naming the geometry (its speed differs) ...
    let err = sim.restore_bytes(&saved).unwrap_err();
    assert!(matches!(err, Error::CheckpointMismatch { field: "geometry", carries_over: true, .. }), "{err:?}");
    assert!(err.to_string().contains("restore_state_from"), "{err}");
    // ... the explicit continuation takes the state.
    sim.restore_state_from(&saved).unwrap();
    assert_eq!(sim.steps(), 3000);
    assert_eq!(sim.time(), settle.time());
    assert_eq!(sim.phase(), settle.phase());
    assert_eq!(sim.particles().positions(), settle.particles().positions(), "bit for bit");
    assert_eq!(sim.particles().velocities(), settle.particles().velocities());
    assert_eq!(sim.particles().ids(), settle.particles().ids());
    assert_eq!(sim.pair_history(), settle.pair_history(), "the springs carry over");
    assert_eq!(sim.wall_history(), settle.wall_history());
    assert_eq!(sim.law().mu, 0.8);
    assert_eq!(sim.geometry().omega, rpm(10.0));
    sim.step().unwrap();
    // The first step starts from the saved positions: the same as continuing the settled
    // run for one step would give, up to the changed friction and shell speed. (The changed
    // geometry rebuilds the pair list at that step, which may reorder the particles: match
    // them by id.)
    let (p, q) = (sim.particles(), settle.particles());
    let at = |id: u32| q.ids().iter().position(|&i| i == id).unwrap();
    let moved = p.ids().iter().zip(p.positions()).map(|(&id, a)| (a - q.positions()[at(id)]).norm());
    assert!(moved.fold(0.0, f64::max) < 1e-4);
    sim.run_steps(500).unwrap();
    assert_eq!(sim.steps(), 3501);

    // Through a file, and at another time step: the clock continues at the saved time.
    let path = std::env::temp_dir().join(format!("drumdem-continue-{}.ckpt", std::process::id()));
    settle.save_checkpoint(&path).unwrap();
    let mut half = spin().dt(5e-6).build().unwrap();
    half.restore_state_from(&path).unwrap();
    assert_eq!(half.steps(), 6000);
    assert!((half.time() - settle.time()).abs() < 1e-15, "{} {}", half.time(), settle.time());
    assert_eq!(half.particles().positions(), settle.particles().positions());
    half.run_steps(200).unwrap();
    std::fs::remove_file(&path).unwrap();

    // What cannot carry over is refused, naming it, and changes nothing.
    let mut more = at_rest().fill(Fill::lattice(151)).build().unwrap();
    let before = more.state_hash();
    let err = more.restore_state_from(&saved).unwrap_err();
    println!("{err}");
    match &err {
        Error::CheckpointMismatch { field: "particle count", checkpoint, current, carries_over: false, .. } => {
            assert_eq!((checkpoint.as_str(), current.as_str()), ("150", "151"));
        }
        e => panic!("{e:?}"),
    }
    assert!(err.to_string().contains("particle count: 150 in the checkpoint, 151 here"), "{err}");
    assert_eq!(more.state_hash(), before);
    let mut capped = at_rest().geometry(Drum::capped(0.02, 0.02, 0.0)).build().unwrap();
    let err = capped.restore_state_from(&saved).unwrap_err();
    assert!(matches!(err, Error::CheckpointMismatch { field: "geometry", carries_over: false, .. }), "{err:?}");
    let mut skin = at_rest().skin(0.5e-3).build().unwrap();
    let err = skin.restore_state_from(&saved).unwrap_err();
    assert!(matches!(err, Error::CheckpointMismatch { field: "skin", .. }), "{err:?}");
    // (Velocity Verlet takes the explicit spring update: the midpoint one is refused with it.)
    let mut verlet =
        at_rest().law(LinearSpringDashpot::table1_explicit()).integrator(VelocityVerlet::new()).build().unwrap();
    let err = verlet.restore_state_from(&saved).unwrap_err();
    assert!(matches!(err, Error::CheckpointMismatch { field: "integrator", .. }), "{err:?}");
    // A narrower drum that leaves particles outside is refused by the value checks.
    let mut narrow = at_rest().geometry(Drum::periodic(0.012, 0.02, 0.0)).fill(Fill::lattice(150)).build().unwrap();
    let err = narrow.restore_state_from(&saved).unwrap_err();
    assert!(matches!(err, Error::CheckpointValue { id: Some(_), .. }), "{err:?}");
}

#[test]
fn a_state_continued_in_a_shorter_period_finds_the_pairs_across_the_new_seam() {
    // Two spheres 11.5 mm apart along the axis: apart in a 20 mm period, 0.1 mm into each
    // other across the seam of a 14.4 mm one. The pair list in the checkpoint was built for
    // 20 mm; continuing in 14.4 mm must list (and push apart) the pair at the first step.
    let r = 1.5e-3;
    let two = |length: f64| {
        SimulationBuilder::new()
            .geometry(Drum::periodic(0.02, length, 0.0))
            .gravity(Vec3::zeros())
            .add_particle(ParticleInit::at_rest(vec3(0.0, 0.0, 0.001), r))
            .add_particle(ParticleInit::at_rest(vec3(0.0, 0.0, 0.0125), r))
            .threads(1)
            .build()
            .unwrap()
    };
    let mut long = two(0.02);
    long.run_steps(3).unwrap();
    assert!(long.particles().velocities().iter().all(|v| v.norm() == 0.0), "apart in 20 mm");
    let mut short = two(0.0144);
    short.restore_state_from(long.checkpoint_bytes().as_slice()).unwrap();
    short.run_steps(1).unwrap();
    let p = short.particles();
    let v = |id: u32| p.velocities()[p.ids().iter().position(|&i| i == id).unwrap()];
    // The first sphere is pushed towards +z (away from the image of the second below it).
    assert!(v(0).z > 0.0 && v(1).z < 0.0, "no contact across the new seam: {:?} {:?}", v(0), v(1));
}

#[test]
fn restore_refuses_a_pair_list_whose_rows_do_not_hold_their_pairs() {
    // Several force blocks (2 threads, 400 particles), so that a pair moved to another row
    // reached a block that does not hold its first particle (a panic at the first step).
    let b = || {
        SimulationBuilder::new()
            .geometry(Drum::periodic(0.03, 0.03, rpm(10.0)))
            .fill(Fill::lattice(400))
            .seed(5)
            .threads(2)
    };
    let mut a = b().build().unwrap();
    a.run_steps(50).unwrap();
    let good = a.checkpoint_bytes();
    let n = a.particles().len();
    let nl = a.neighbours();
    let m = nl.first().len();
    assert!(m > 100, "{m} listed pairs");
    let l = layout(&good[20..good.len() - 8], n);
    // After the torques: the species and clump-id columns, then the list's skin, build
    // count and rows.
    let rows = l.torques + 24 * n + 2 * (8 + 4 * n) + 8 + 8 + 8;
    let pairs = rows + 4 * (n + 1) + 8;
    let seconds = pairs + 4 * m + 8;
    let u = |x: u32| x.to_le_bytes().to_vec();
    let payload = &good[20..good.len() - 8];
    let read = |at: usize| u32::from_le_bytes(payload[at..at + 4].try_into().unwrap());
    // The offsets are those of the list (checked against the list itself).
    assert_eq!((read(rows), read(rows + 4)), (0, nl.row_start(1) as u32));
    assert_eq!((read(pairs + 4 * (m - 1)), read(seconds + 4 * (m - 1))), (nl.first()[m - 1], nl.second()[m - 1]));
    // The rows starting after slot 0: the first row with pairs (and the empty ones before
    // it) start at slot 1, so slot 0's pair is in no row (in no block: never evaluated).
    let i0 = (0..n).find(|&i| nl.row_start(i + 1) > nl.row_start(i)).unwrap();
    let late: Vec<u8> = (0..=i0).flat_map(|_| u(1)).collect();
    let row_with_two = (0..n).find(|&i| nl.row_start(i + 1) - nl.row_start(i) >= 2).unwrap();
    let k = nl.row_start(row_with_two);
    let cases: Vec<(&str, usize, Vec<u8>)> = vec![
        ("rows starting after slot 0", rows, late),
        ("the last pair's first particle in row 0", pairs + 4 * (m - 1), u(0)),
        ("a row's partners out of order", seconds + 4 * k, u(nl.second()[k + 1])),
    ];
    for (what, at, bytes) in cases {
        let mut c = b().build().unwrap();
        let before = c.state_hash();
        let err = c.restore_bytes(&mutated(&good, at, &bytes)).expect_err(what).to_string();
        assert!(err.contains("pair list"), "{what}: {err}");
        assert_eq!(c.state_hash(), before, "{what}: changed the simulation");
        c.run_steps(5).unwrap();
    }
    // The untouched checkpoint restores.
    b().build().unwrap().restore_bytes(&good).unwrap();
}

#[test]
fn restore_refuses_a_non_finite_integrator_history() {
    // The Adams–Bashforth history follows its level (u64) and its length (6 vectors per
    // particle, u64); a NaN there passed the restore and failed only at the next step.
    let mut a = builder().build().unwrap();
    a.run_steps(20).unwrap();
    let good = a.checkpoint_bytes();
    let n = a.particles().len();
    let payload = &good[20..good.len() - 8];
    let mut key = 2u64.to_le_bytes().to_vec();
    key.extend_from_slice(&((6 * n) as u64).to_le_bytes());
    let at = payload.windows(16).position(|w| w == key.as_slice()).expect("the AB3 history's header") + 16;
    let mut b = builder().build().unwrap();
    let before = b.state_hash();
    let err = b.restore_bytes(&mutated(&good, at + 8, &f64::NAN.to_le_bytes())).unwrap_err();
    assert!(err.to_string().contains("AB3 history: a non-finite value"), "{err}");
    assert_eq!(b.state_hash(), before);
    b.restore_bytes(&good).unwrap();
}
