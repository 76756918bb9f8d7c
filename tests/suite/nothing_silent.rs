//! Issue 36, items 1 and 2: no step returns `Ok` with a non-finite state (the periodic wrap
//! included, for every integrator), spins and stored forces are bounded where they are read,
//! and every integer a checkpoint holds is checked against what the state can reach
//! (an image count at `i32::MAX`, a build count at 2^64 − 1), with a structured fuzz test
//! that edits every field of a checkpoint.

#[path = "../common/framing.rs"]
mod framing;
use framing::frame;
use std::panic::{AssertUnwindSafe, catch_unwind};

use drumdem::geometry::{Aabb, WallClock, WallContact};
use drumdem::prelude::*;

/// FNV-1a, 64 bit: the checkpoint framing hash (see the top of `src/checkpoint.rs`).
fn scene() -> Simulation<LinearSpringDashpot, Drum<Periodic>> {
    SimulationBuilder::new()
        .geometry(Drum::periodic(0.02, 0.02, rpm(10.0)))
        .fill(Fill::lattice(40))
        .seed(11)
        .threads(1)
        .build()
        .unwrap()
}

/// How a checkpoint field is stored.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Kind {
    U64,
    F64,
    Bytes,
    U32s,
    I32s,
    F64s,
    Vecs,
}

/// One field of a checkpoint's payload: its name, kind, the offset of its length prefix
/// (arrays) or value, and the offset and count of its elements (each 4 or 8 bytes).
#[derive(Debug, Clone)]
struct Field {
    name: &'static str,
    kind: Kind,
    at: usize,
    elements: usize,
    count: usize,
}

impl Field {
    fn width(&self) -> usize {
        match self.kind {
            Kind::U32s | Kind::I32s => 4,
            Kind::Bytes => 1,
            _ => 8,
        }
    }
}

/// The fields of a checkpoint of [`scene`] (AB3, one observer slot count), in the order
/// `src/simulation/restart.rs` writes them.
fn layout(payload: &[u8]) -> Vec<Field> {
    use Kind::*;
    let order: [(&str, Kind); 30] = [
        ("fingerprint", Bytes),
        ("step", U64),
        ("time", F64),
        ("phase", F64),
        ("ids", U32s),
        ("positions", Vecs),
        ("velocities", Vecs),
        ("angular velocities", Vecs),
        ("radii", F64s),
        ("masses", F64s),
        ("inverse masses", F64s),
        ("inverse inertias", F64s),
        ("images", I32s),
        ("forces", Vecs),
        ("torques", Vecs),
        ("species", U32s),
        ("clump ids", U32s),
        ("skin", F64),
        ("builds", U64),
        ("row starts", U32s),
        ("pair firsts", U32s),
        ("pair seconds", U32s),
        ("reference positions", Vecs),
        ("pair history", F64s),
        ("wall history", F64s),
        ("AB3 level", U64),
        ("AB3 history", Vecs),
        ("observer count", U64),
        ("drum speed", F64),
        ("clump count", U64),
    ];
    let word = |at: usize| u64::from_le_bytes(payload[at..at + 8].try_into().unwrap()) as usize;
    let mut at = 0;
    let mut out = Vec::new();
    for (name, kind) in order {
        let (elements, count, bytes) = match kind {
            U64 | F64 => (at, 1, 8),
            Bytes => (at + 8, word(at), 8 + word(at)),
            U32s | I32s => (at + 8, word(at), 8 + 4 * word(at)),
            F64s => (at + 8, word(at), 8 + 8 * word(at)),
            Vecs => (at + 8, 3 * word(at), 8 + 24 * word(at)),
        };
        out.push(Field { name, kind, at, elements, count });
        at += bytes;
    }
    assert_eq!(at, payload.len(), "the layout covers the whole payload");
    out
}

fn field<'a>(fields: &'a [Field], name: &str) -> &'a Field {
    fields.iter().find(|f| f.name == name).unwrap()
}

/// A checkpoint with bytes `value` written at `at` of the payload.
fn edited(good: &[u8], at: usize, value: &[u8]) -> Vec<u8> {
    let mut payload = good[20..good.len() - 8].to_vec();
    payload[at..at + value.len()].copy_from_slice(value);
    frame(good, &payload)
}

#[test]
fn a_spin_of_1e308_in_a_data_file_is_refused_with_the_atom_and_the_bound() {
    let text = "t\n\n1 atoms\n1 atom types\n\nAtoms\n\n1 1 3e-3 2500 0 0 0.01\n\nVelocities\n\n1 0 0 0 0 0 1e308\n";
    let err = drumdem::io::parse_lammps_data(text).unwrap_err().to_string();
    println!("{err}");
    assert!(err.contains("atom 1") && err.contains("angular velocity") && err.contains("6.6667e6"), "{err}");
    // A spin within the bound still reads.
    let ok = text.replace("1e308", "1e3");
    assert_eq!(drumdem::io::parse_lammps_data(&ok).unwrap()[0].init.angular_velocity.z, 1e3);
    // Given to the builder directly: refused too, here by the step rule (0.2 rad per step).
    let spin = |w: f64, large_dt: bool| {
        let mut b = SimulationBuilder::new()
            .geometry(Drum::periodic(0.02, 0.02, 0.0))
            .add_particle(ParticleInit::at_rest(vec3(0.0, 0.0, 0.01), 1.5e-3).with_angular_velocity(vec3(0.0, 0.0, w)))
            .threads(1);
        if large_dt {
            b = b.allow_large_dt();
        }
        b.build().map(|_| ())
    };
    let err = spin(1e308, false).unwrap_err();
    assert!(matches!(err, Error::InvalidParticle { id: 0, field: "angular velocity (rad/s)", .. }), "{err:?}");
    assert!(err.to_string().contains("2.0000e4"), "{err}");
    assert!(spin(1.9e4, false).is_ok());
    assert!(spin(2.1e4, false).is_err());
    // Without the time-step check, the surface-speed bound still holds: 1e4 m/s / 1.5 mm.
    assert!(spin(2.1e4, true).is_ok());
    let err = spin(1e308, true).unwrap_err().to_string();
    assert!(err.contains("6.6667e6") && err.contains("surface speed"), "{err}");
}

/// A periodic drum whose counter is at its limit: the wrap refuses every crossing, as
/// `Drum::wrap` does when the image count would leave the range of `i32`.
#[derive(Debug, Clone)]
struct CounterAtLimit(Drum<Periodic>);

impl Geometry for CounterAtLimit {
    fn period(&self) -> Option<f64> {
        self.0.period()
    }
    fn min_image(&self, d: Vec3) -> Vec3 {
        self.0.min_image(d)
    }
    fn wrap(&self, z: f64, _image: &mut i32) -> f64 {
        if (0.0..self.0.period().unwrap_or(0.0)).contains(&z) { z } else { f64::NAN }
    }
    fn wall_contacts(&self, x: &Vec3, r: f64, t: &WallClock, f: impl FnMut(WallContact)) {
        self.0.wall_contacts(x, r, t, f)
    }
    fn bounds(&self) -> Option<Aabb> {
        self.0.bounds()
    }
    fn validate(&self, r_max: f64, cutoff: f64) -> drumdem::Result<()> {
        self.0.validate(r_max, cutoff)
    }
    fn contains(&self, x: &Vec3) -> bool {
        self.0.contains(x)
    }
    fn lattice_sites(&self, spacing: f64, r_max: f64, gravity: &Vec3) -> Option<Vec<Vec3>> {
        self.0.lattice_sites(spacing, r_max, gravity)
    }
}

/// Runs a particle moving at 1 m/s along the axis through the seam of a 2 cm cell (it
/// crosses in step 101 of 1e-4 s): the step of the crossing must fail, naming the particle,
/// the position and that step, and no observer may see the NaN.
fn crossing_fails<I: Integrator + Clone>(integrator: I) {
    let name = integrator.name();
    let mut sim = SimulationBuilder::new()
        .geometry(CounterAtLimit(Drum::periodic(0.02, 0.02, 0.0)))
        .law(LinearSpringDashpot::table1_explicit())
        .integrator(integrator)
        .gravity(Vec3::zeros())
        .add_particle(ParticleInit::at_rest(vec3(0.0, 0.0, 0.00995), 1.5e-3).with_velocity(vec3(0.0, 0.0, 1.0)))
        .dt(1e-4)
        .allow_large_dt()
        .threads(1)
        .build()
        .unwrap();
    let seen_nan = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
    let flag = std::sync::Arc::clone(&seen_nan);
    sim.attach(1, move |f: &Frame| {
        if !f.particles.positions()[0].z.is_finite() {
            flag.store(true, std::sync::atomic::Ordering::SeqCst);
        }
    })
    .unwrap();
    let mut failed = None;
    for _ in 0..200 {
        if let Err(e) = sim.step() {
            failed = Some(e);
            break;
        }
        let z = sim.particles().positions()[0].z;
        assert!(z.is_finite(), "{name}: step {} returned Ok with z = {z}", sim.steps());
    }
    let err = failed.unwrap_or_else(|| panic!("{name}: the crossing never failed"));
    println!("{name}: {err}");
    match err {
        Error::NonFiniteState { id: 0, what: "position", step } => assert_eq!(step, 101, "{name}"),
        e => panic!("{name}: {e:?}"),
    }
    assert!(!seen_nan.load(std::sync::atomic::Ordering::SeqCst), "{name}: an observer saw the NaN frame");
}

#[test]
fn a_wrap_that_cannot_count_fails_its_own_step_for_every_integrator() {
    crossing_fails(AdamsBashforth3::new());
    crossing_fails(VelocityVerlet::new());
    crossing_fails(SymplecticEuler::new());
}

#[test]
fn an_image_count_at_i32_max_is_refused_on_restore() {
    let mut sim = scene();
    sim.run_steps(5).unwrap();
    let good = sim.checkpoint_bytes();
    let fields = layout(&good[20..good.len() - 8]);
    let images = field(&fields, "images");
    let before = sim.state_hash();
    for (value, ok) in [(i32::MAX, false), (i32::MIN, false), ((1 << 30) + 1, false), (1 << 30, true), (-7, true)] {
        let bytes = edited(&good, images.elements + 4 * 3, &value.to_le_bytes());
        let r = sim.restore_bytes(&bytes);
        println!("image {value}: {r:?}");
        if ok {
            r.unwrap();
            assert_eq!(sim.particles().images()[3], value);
            sim.restore_bytes(&good).unwrap();
        } else {
            let err = r.unwrap_err();
            assert!(
                matches!(&err, Error::CheckpointValue { field: "periodic image count", range, .. } if range.contains("2^30")),
                "{err:?}"
            );
            assert_eq!(sim.state_hash(), before, "a refused restore changes nothing");
        }
    }
    // A capped drum never counts an image.
    let mut capped = SimulationBuilder::new()
        .geometry(Drum::capped(0.02, 0.02, rpm(10.0)))
        .fill(Fill::lattice(40))
        .seed(11)
        .threads(1)
        .build()
        .unwrap();
    let good = capped.checkpoint_bytes();
    let fields = layout(&good[20..good.len() - 8]);
    let bytes = edited(&good, field(&fields, "images").elements, &1i32.to_le_bytes());
    let err = capped.restore_bytes(&bytes).unwrap_err();
    assert!(matches!(err, Error::CheckpointValue { field: "periodic image count", .. }), "{err:?}");
}

#[test]
fn a_build_count_at_the_limit_is_refused_and_never_wraps() {
    let mut sim = scene();
    sim.run_steps(5).unwrap();
    let good = sim.checkpoint_bytes();
    let fields = layout(&good[20..good.len() - 8]);
    let builds = field(&fields, "builds");
    for value in [u64::MAX, 1 << 53] {
        let err = sim.restore_bytes(&edited(&good, builds.at, &value.to_le_bytes())).unwrap_err();
        println!("builds {value}: {err}");
        assert!(matches!(err, Error::CheckpointValue { field: "neighbour-list build count", .. }), "{err:?}");
    }
    // One below the limit restores; the next build is refused with the counter named, and
    // the count is left as it was (no wrap, no panic).
    let last = (1u64 << 53) - 1;
    sim.restore_bytes(&edited(&good, builds.at, &last.to_le_bytes())).unwrap();
    assert_eq!(sim.neighbours().builds(), last);
    let err = sim.run_steps(1000).unwrap_err();
    println!("{err}");
    assert!(matches!(err, Error::CounterLimit { name: "neighbour-list build count", value, .. } if value == last));
    assert_eq!(sim.neighbours().builds(), last);
}

#[test]
fn stored_spins_forces_and_torques_are_bounded_on_restore() {
    let mut sim = scene();
    sim.run_steps(5).unwrap();
    let good = sim.checkpoint_bytes();
    let fields = layout(&good[20..good.len() - 8]);
    for (name, value, field_name) in [
        ("angular velocities", 1e308, "angular velocity (rad/s)"),
        ("angular velocities", 2.1e4, "angular velocity (rad/s)"),
        ("forces", 1e300, "force magnitude (N)"),
        ("torques", -1e300, "torque magnitude (N m)"),
    ] {
        let f = field(&fields, name);
        let err = sim.restore_bytes(&edited(&good, f.elements + 8 * 7, &f64::to_le_bytes(value))).unwrap_err();
        println!("{name} = {value:e}: {err}");
        assert!(matches!(err, Error::CheckpointValue { field, .. } if field == field_name), "{err:?}");
    }
    // A spin within the step rule restores.
    let f = field(&fields, "angular velocities");
    sim.restore_bytes(&edited(&good, f.elements + 8 * 7, &f64::to_le_bytes(1.9e4))).unwrap();
}

#[test]
fn stored_springs_longer_than_the_contact_are_refused_on_restore() {
    let mut sim = scene();
    sim.run_steps(5).unwrap();
    let good = sim.checkpoint_bytes();
    let fields = layout(&good[20..good.len() - 8]);
    let radii = sim.particles().radii();
    let (r_min, r_max) = radii.iter().fold((f64::MAX, 0f64), |(a, b), &r| (a.min(r), b.max(r)));
    // A pair spring's x component (the pair list's 3rd pair) and a wall spring's, each at
    // 1e308, just beyond the limit (summed radii, a wall's: the diameter), and within it.
    for name in ["pair history", "wall history"] {
        let f = field(&fields, name);
        assert!(f.count >= 9, "{name} holds springs");
        let at = f.elements + 8 * 6;
        for value in [1e308, -1e308, 2.1 * r_max] {
            let err = sim.restore_bytes(&edited(&good, at, &f64::to_le_bytes(value))).unwrap_err();
            println!("{name} = {value:e}: {err}");
            assert!(
                matches!(&err, Error::CheckpointValue { field: "tangential spring length (m)", id: Some(_), .. }),
                "{err:?}"
            );
            assert!(err.to_string().contains("m:"), "the message states the bound: {err}");
        }
        sim.restore_bytes(&edited(&good, at, &f64::to_le_bytes(0.5 * r_min))).unwrap();
        sim.run_steps(2).unwrap();
    }
}

/// Values to write into an element of each kind.
fn specials(kind: Kind, n: u64) -> Vec<Vec<u8>> {
    match kind {
        Kind::U64 => {
            [0, 1, 2, 3, n, 1 << 53, u64::MAX, u64::MAX - 1].iter().map(|v| v.to_le_bytes().to_vec()).collect()
        }
        Kind::U32s | Kind::Bytes => {
            [0u32, 1, n as u32 - 1, n as u32, u32::MAX].iter().map(|v| v.to_le_bytes().to_vec()).collect()
        }
        Kind::I32s => {
            [i32::MAX, i32::MIN, -1, 1 << 30, (1 << 30) + 1].iter().map(|v| v.to_le_bytes().to_vec()).collect()
        }
        Kind::F64 | Kind::F64s | Kind::Vecs => {
            [f64::NAN, f64::INFINITY, -f64::INFINITY, 1e308, -1e308, 0.0, -0.0, 1e-300, 1e30, -1.0, 0.5]
                .iter()
                .map(|v| v.to_le_bytes().to_vec())
                .collect()
        }
    }
}

#[test]
fn every_field_of_a_checkpoint_edited_is_refused_or_steps_soundly() {
    let mut source = scene();
    source.run_steps(60).unwrap();
    let good = source.checkpoint_bytes();
    let payload = good[20..good.len() - 8].to_vec();
    let fields = layout(&payload);
    let n = source.particles().len() as u64;
    let mut target = scene();
    let (mut ok, mut refused) = (0usize, 0usize);
    let mut problems: Vec<String> = Vec::new();
    for f in &fields {
        // The value, every element of an array (at most 240, spread over it), and the
        // length prefix of an array.
        let mut edits: Vec<(usize, Vec<u8>, String)> = Vec::new();
        let stride = f.count.div_ceil(240).max(1);
        let mut picks: Vec<usize> = (0..f.count).step_by(stride).collect();
        if f.count > 0 && picks.last() != Some(&(f.count - 1)) {
            picks.push(f.count - 1);
        }
        if f.kind != Kind::Bytes {
            for &k in &picks {
                for v in specials(f.kind, n) {
                    let at = f.elements + k * f.width();
                    let desc = format!("{} [{k}] = {v:02x?}", f.name);
                    edits.push((at, v[..f.width().min(v.len())].to_vec(), desc));
                }
            }
        }
        if !matches!(f.kind, Kind::U64 | Kind::F64) {
            for v in [0u64, f.count as u64 + 1, f.count.saturating_sub(1) as u64, u64::MAX] {
                edits.push((f.at, v.to_le_bytes().to_vec(), format!("{} length = {v}", f.name)));
            }
        }
        for (at, value, desc) in edits {
            let mut m = payload.clone();
            m[at..at + value.len()].copy_from_slice(&value);
            let file = frame(&good, &m);
            match catch_unwind(AssertUnwindSafe(|| target.restore_bytes(&file))) {
                Err(_) => problems.push(format!("{desc}: the restore panicked")),
                Ok(Err(e)) => {
                    if !matches!(
                        e,
                        Error::Checkpoint { .. } | Error::CheckpointValue { .. } | Error::CheckpointMismatch { .. }
                    ) {
                        problems.push(format!("{desc}: refused with an untyped error {e:?}"));
                    }
                    refused += 1;
                }
                Ok(Ok(())) => {
                    ok += 1;
                    // What the restore accepted is a state a run can reach.
                    let p = target.particles();
                    if target.neighbours().builds() >= 1 << 53 {
                        problems.push(format!("{desc}: accepted {} builds", target.neighbours().builds()));
                    }
                    if p.images().iter().any(|im| im.unsigned_abs() > 1 << 30) {
                        problems.push(format!("{desc}: accepted an image count beyond 2^30"));
                    }
                    if p.angular_velocities().iter().any(|w| w.amax() > 2e4) {
                        problems.push(format!("{desc}: accepted a spin beyond 0.2 rad per step"));
                    }
                    // An accepted state steps: each step is Ok with a finite state, or an
                    // error; never a panic, never Ok with NaN.
                    for s in 0..3 {
                        match catch_unwind(AssertUnwindSafe(|| target.step())) {
                            Err(_) => {
                                problems.push(format!("{desc}: step {s} panicked"));
                                break;
                            }
                            Ok(Err(_)) => break,
                            Ok(Ok(())) => {
                                let p = target.particles();
                                let finite = [p.positions(), p.velocities(), p.angular_velocities()]
                                    .iter()
                                    .all(|c| c.iter().all(|x| x.iter().all(|v| v.is_finite())));
                                if !finite {
                                    problems.push(format!("{desc}: step {s} returned Ok with a non-finite state"));
                                    break;
                                }
                            }
                        }
                    }
                    target.restore_bytes(&good).unwrap();
                }
            }
        }
    }
    println!("structured checkpoint fuzz: {} fields, {ok} accepted, {refused} refused", fields.len());
    assert!(problems.is_empty(), "{problems:#?}");
    assert!(ok > 50 && refused > 500, "the edits reach both outcomes: {ok} / {refused}");
}

#[test]
fn flags_of_the_integrator_and_the_observers_are_zero_or_one() {
    // Velocity Verlet's "forces evaluated" flag: the word before the observer count, the
    // drum speed and the clump count, the payload's last three words.
    let mut vv = SimulationBuilder::new()
        .geometry(Drum::periodic(0.02, 0.02, rpm(10.0)))
        .law(LinearSpringDashpot::table1_explicit())
        .integrator(VelocityVerlet::new())
        .fill(Fill::lattice(40))
        .threads(1)
        .build()
        .unwrap();
    vv.run_steps(3).unwrap();
    let good = vv.checkpoint_bytes();
    let at = good.len() - 28 - 32;
    for (v, ok) in [(0u64, true), (1, true), (2, false), (u64::MAX, false)] {
        let r = vv.restore_bytes(&edited(&good, at, &v.to_le_bytes()));
        assert_eq!(r.is_ok(), ok, "flag {v}: {r:?}");
    }
    vv.restore_bytes(&good).unwrap();
    // An observer's "state saved" flag: the payload's last word but the drum speed and the
    // clump count for a stateless observer.
    let mut sim = scene();
    sim.attach(10, |_: &Frame| {}).unwrap();
    let good = sim.checkpoint_bytes();
    let at = good.len() - 28 - 24;
    let err = sim.restore_bytes(&edited(&good, at, &2u64.to_le_bytes())).unwrap_err();
    assert!(err.to_string().contains("observer state flag 2"), "{err}");
    sim.restore_bytes(&edited(&good, at, &0u64.to_le_bytes())).unwrap();
}
