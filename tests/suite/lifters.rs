//! Lifters: contact forces against the closed-form sphere–plane and sphere–edge overlaps,
//! one history per face and edge, and no particle inside a lifter over a run at 30 rpm.

use std::sync::{Arc, Mutex};

use drumdem::geometry::{LifterDrum, LifterFeature, Lifters};
use drumdem::prelude::*;

const R: f64 = 1.5e-3;

fn still_drum() -> LifterDrum<Periodic> {
    LifterDrum::new(Drum::periodic(0.05, 0.02, 0.0), Lifters::new(6, 0.008, 0.004))
}

/// One sphere at rest at `x`, no gravity: the force after one step is the contact's.
fn force_on_one_sphere(x: Vec3) -> Vec3 {
    let mut sim = SimulationBuilder::new()
        .geometry(still_drum())
        .gravity(Vec3::zeros())
        .add_particle(ParticleInit::at_rest(x, R))
        .threads(1)
        .build()
        .unwrap();
    sim.run_steps(1).unwrap();
    sim.particles().forces()[0]
}

#[test]
fn tip_face_force_is_the_sphere_plane_spring() {
    let kn = LinearSpringDashpot::table1().kn;
    // Lifter 0 points along +x: its tip face is the plane x = R_drum − h = 0.042 m.
    let delta = 2e-5;
    let f = force_on_one_sphere(vec3(0.042 - R + delta, 0.001, 0.01));
    let expected = vec3(-kn * delta, 0.0, 0.0);
    assert!((f - expected).norm() <= 1e-9 * kn * delta, "{f} against {expected}");
}

#[test]
fn tip_edge_force_is_the_sphere_line_spring() {
    let kn = LinearSpringDashpot::table1().kn;
    // The counter-clockwise tip edge is the line x = 0.042, y = 0.002 (along z). A centre at
    // distance R − δ from it, at 30° from the tip face's normal, is pushed along that
    // direction by k_n δ.
    let (delta, a) = (3e-5, 30f64.to_radians());
    let dir = vec3(-a.cos(), a.sin(), 0.0);
    let x = vec3(0.042, 0.002, 0.01) + dir * (R - delta);
    let f = force_on_one_sphere(x);
    assert!((f - dir * (kn * delta)).norm() <= 1e-9 * kn * delta, "{f} against {}", dir * kn * delta);
    // The same centre seen by the geometry: the edge, with that overlap.
    let c = still_drum().lifter_contact(&x, R, 0.0).unwrap();
    assert_eq!(c.feature, LifterFeature::EdgeCcw);
    assert!((c.overlap - delta).abs() < 1e-15);
}

#[test]
fn each_face_and_edge_drives_its_own_spring() {
    // A sphere pressed onto the clockwise side face of lifter 0 (the plane y = −0.002,
    // x in [0.042, 0.05]) by gravity, at its resting overlap, and sliding along z.
    let g = 5.0;
    let rest = 2500.0 * 4.0 / 3.0 * std::f64::consts::PI * R.powi(3) * g / LinearSpringDashpot::table1().kn;
    let mut sim = SimulationBuilder::new()
        .geometry(still_drum())
        .gravity(vec3(0.0, g, 0.0))
        .add_particle(
            ParticleInit::at_rest(vec3(0.046, -0.002 - R + rest, 0.01), R).with_velocity(vec3(0.0, 0.0, 0.01)),
        )
        .threads(1)
        .build()
        .unwrap();
    // The shell, then a slot for the tip faces, one for the side faces, one for the tip
    // edges, however many lifters.
    assert_eq!(sim.wall_slots(), 4);
    sim.run_steps(300).unwrap();
    let h = sim.wall_history();
    let side_cw = 2; // the shell's slot, the tip faces', the side faces'
    for (k, s) in h.iter().enumerate() {
        if k == side_cw {
            assert!(s.norm() > 0.0 && s.z != 0.0, "the side face's spring {s} follows the sliding");
            assert!(s.y.abs() <= 1e-12 * s.norm(), "{s} leaves the face's plane");
        } else {
            assert_eq!(*s, Vec3::zeros(), "slot {k} holds {s}");
        }
    }
}

/// The particles' largest overlap with a lifter (as a fraction of the radius), whether a
/// centre was ever inside a lifter, and the fraction of samples above the axis.
fn run_at_30_rpm(lifters: bool, seconds: f64) -> (f64, bool, f64) {
    let drum = Drum::periodic(0.03, 0.012, rpm(30.0));
    let geometry = LifterDrum::new(drum, Lifters::new(4, 0.006, 0.003));
    let seen = Arc::new(Mutex::new((0.0f64, false, 0usize, 0usize)));
    let watch = {
        let seen = seen.clone();
        move |f: &Frame<'_>| {
            let mut s = seen.lock().unwrap();
            let p = f.particles;
            for (x, &r) in p.positions().iter().zip(p.radii()) {
                if let Some(c) = geometry.lifter_contact(x, r, f.phase) {
                    s.0 = s.0.max(c.overlap / r);
                }
                s.1 |= geometry.lifter_contact(x, 0.0, f.phase).is_some();
                s.2 += usize::from(x.y > 0.0);
                s.3 += 1;
            }
        }
    };
    let fill = Fill::lattice(260);
    let seed = 3;
    let n = if lifters {
        let mut sim = SimulationBuilder::new().geometry(geometry).fill(fill).seed(seed).threads(1).build().unwrap();
        sim.attach(500, watch).unwrap();
        sim.run_for(seconds).unwrap();
        sim.particles().len()
    } else {
        let mut sim = SimulationBuilder::new().geometry(drum).fill(fill).seed(seed).threads(1).build().unwrap();
        sim.attach(500, watch).unwrap();
        sim.run_for(seconds).unwrap();
        sim.particles().len()
    };
    assert_eq!(n, 260);
    let s = seen.lock().unwrap();
    (s.0, s.1, s.2 as f64 / s.3 as f64)
}

#[test]
fn no_particle_ends_inside_a_lifter_at_30_rpm() {
    // One and a half revolutions at 30 rpm (3 s), sampled every 5 ms.
    let (overlap, inside, lifted) = run_at_30_rpm(true, 3.0);
    assert!(!inside, "a centre entered a lifter");
    assert!(overlap < 0.05, "largest lifter overlap {overlap} of a radius");
    // The lifters carry particles up: far more of them above the axis than in the
    // smooth drum.
    let (_, _, smooth) = run_at_30_rpm(false, 2.0);
    eprintln!("above the axis: {lifted} with lifters, {smooth} without; overlap {overlap}");
    assert!(lifted > 0.02 && lifted > 3.0 * smooth, "above the axis: {lifted} with lifters, {smooth} without");
}

#[test]
fn bad_lifters_are_refused_by_the_builder() {
    let err = SimulationBuilder::new()
        .geometry(LifterDrum::new(Drum::periodic(0.03, 0.012, 1.0), Lifters::new(4, 0.04, 0.003)))
        .fill(Fill::lattice(50))
        .build()
        .unwrap_err()
        .to_string();
    assert!(err.contains("lifter height"), "{err}");
    // A particle placed inside a lifter's bar is stopped at the first step, naming the wall.
    let mut sim = SimulationBuilder::new()
        .geometry(still_drum())
        .add_particle(ParticleInit::at_rest(vec3(0.046, 0.0, 0.01), R))
        .threads(1)
        .build()
        .unwrap();
    let err = sim.run_steps(1).unwrap_err().to_string();
    assert!(err.contains("lifter 0"), "{err}");
    // The geometry's own methods, called on lifters that were never validated, answer
    // without panicking (f64::clamp panicked on a negative thickness or a lifter higher
    // than the radius; the wall number overflowed u16).
    for lifters in [Lifters::new(4, 0.008, -0.004), Lifters::new(4, 0.08, 0.004), Lifters::new(4, f64::NAN, 0.004)] {
        let d = LifterDrum::new(Drum::capped(0.05, 0.1, 0.0), lifters);
        let _ = d.lifter_contact(&vec3(0.045, 0.0, 0.05), 0.0015, 0.0);
    }
    assert_eq!(LifterDrum::<Periodic>::lifter_wall(13_106, LifterFeature::EdgeCw).0, 65_535);
    assert_eq!(LifterDrum::<Periodic>::lifter_wall(13_107, LifterFeature::Tip).0, u16::MAX);
    assert_eq!(LifterDrum::<Periodic>::lifter_wall(u16::MAX, LifterFeature::EdgeCw).0, u16::MAX);
}

#[test]
fn a_lifter_drum_gives_the_same_bits_on_any_thread_count_and_across_a_restart() {
    let geometry = LifterDrum::new(Drum::periodic(0.03, 0.012, rpm(30.0)), Lifters::new(4, 0.006, 0.003));
    let build = |threads| {
        SimulationBuilder::new().geometry(geometry).fill(Fill::lattice(260)).seed(4).threads(threads).build().unwrap()
    };
    let mut one = build(1);
    one.run_steps(3000).unwrap();
    // Particles are on the lifters by now: their slots hold springs.
    let loaded = one.wall_history().chunks(one.wall_slots()).filter(|h| h[1..].iter().any(|s| s.norm() > 0.0)).count();
    assert!(loaded > 0, "no particle touches a lifter");
    let ckpt = std::env::temp_dir().join(format!("drumdem-lifters-{}.ckpt", std::process::id()));
    one.save_checkpoint(&ckpt).unwrap();
    one.run_steps(3000).unwrap();
    let mut two = build(2);
    two.run_steps(6000).unwrap();
    assert_eq!(one.state_hash(), two.state_hash());
    let mut again = build(2);
    again.restore_checkpoint(&ckpt).unwrap();
    again.run_steps(3000).unwrap();
    assert_eq!(again.state_hash(), one.state_hash());
    std::fs::remove_file(&ckpt).unwrap();
}

#[test]
fn a_checkpoint_restored_into_other_lifters_is_refused_naming_the_particle_and_the_lifter() {
    let build = |count: u16, height: f64| {
        let geometry = LifterDrum::new(Drum::periodic(0.03, 0.012, rpm(30.0)), Lifters::new(count, height, 0.003));
        SimulationBuilder::new().geometry(geometry).fill(Fill::lattice(260)).seed(3).threads(1).build().unwrap()
    };
    let mut four = build(4, 0.006);
    four.run_for(0.3).unwrap();
    let ckpt = four.checkpoint_bytes();
    // The same walls: restored, plainly and as a continuation.
    build(4, 0.006).restore_bytes(&ckpt).unwrap();
    build(4, 0.006).restore_state_from(ckpt.as_slice()).unwrap();
    // Six lifters, or taller ones, cut through the bed the four-lifter run left.
    for (count, height) in [(6, 0.006), (4, 0.015)] {
        let mut other = build(count, height);
        let before = other.state_hash();
        let err = other.restore_state_from(ckpt.as_slice()).unwrap_err();
        println!("{count} lifters of {height} m: {err}");
        assert!(
            matches!(&err, drumdem::Error::CheckpointValue { id: Some(_), field: "overlap with a wall (m)", .. }),
            "{err:?}"
        );
        assert!(err.to_string().contains("lifter"), "names the lifter: {err}");
        assert_eq!(other.state_hash(), before, "nothing changed");
    }
}
