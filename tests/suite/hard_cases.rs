//! Numerical stability on hard cases. Each case either runs stably with a physical result or
//! stops with a typed error; none may produce NaN, lose a particle through a wall, or create
//! energy.

use drumdem::prelude::*;

const R: f64 = 1.5e-3;

fn all_finite(p: &Particles) -> bool {
    (0..p.len()).all(|i| {
        drumdem::math::is_finite(&p.positions()[i])
            && drumdem::math::is_finite(&p.velocities()[i])
            && drumdem::math::is_finite(&p.angular_velocities()[i])
    })
}

fn head_on(v_rel: f64, max_overlap: f64) -> (drumdem::Result<()>, f64, f64, Simulation) {
    let gap = 1e-5;
    let mut sim = SimulationBuilder::new()
        .gravity(Vec3::zeros())
        .threads(1)
        .dt(1e-6)
        .max_overlap_fraction(max_overlap)
        .add_particle(ParticleInit::at_rest(vec3(-R - gap, 0.0, 0.0), R).with_velocity(vec3(0.5 * v_rel, 0.0, 0.0)))
        .add_particle(ParticleInit::at_rest(vec3(R + gap, 0.0, 0.0), R).with_velocity(vec3(-0.5 * v_rel, 0.0, 0.0)))
        .build()
        .unwrap();
    let ke0 = sim.particles().kinetic_energy();
    let r = sim.run_steps(2000);
    let p = sim.particles();
    let e = (p.velocities()[1].x - p.velocities()[0].x) / v_rel;
    (r, ke0, e, sim)
}

#[test]
fn fast_head_on_impacts_are_physical_or_refused() {
    // 5 m/s closing speed: peak overlap ≈ 0.45 r, inside the default guard; the linear law's
    // restitution does not depend on speed.
    let (r, ke0, e, sim) = head_on(5.0, 0.5);
    r.unwrap();
    let e0 = LinearSpringDashpot::table1().restitution();
    println!("5 m/s: e = {e:.4} (closed form {e0:.4})");
    assert!((e / e0 - 1.0).abs() < 0.01);
    assert!(sim.particles().kinetic_energy() < ke0);
    // 10 m/s: peak overlap ≈ 0.9 r. The default guard refuses it with a typed error …
    let (r, _, _, sim) = head_on(10.0, 0.5);
    let err = r.unwrap_err();
    println!("10 m/s, default guard: {err}");
    assert!(matches!(err, Error::ExcessiveOverlap { .. }));
    assert!(all_finite(sim.particles()));
    // … and with the guard opened to 1.0 r it completes with the same restitution.
    let (r, ke0, e, sim) = head_on(10.0, 1.0);
    r.unwrap();
    println!("10 m/s, guard 1.0 r: e = {e:.4}");
    assert!((e / e0 - 1.0).abs() < 0.01);
    assert!(sim.particles().kinetic_energy() < ke0);
}

#[test]
fn coincident_centres_stop_with_a_typed_error() {
    // Refused where they are given since issue 18 (they used to fail at the first step with
    // `ExcessiveOverlap`): the builder names both particles.
    for offset in [0.0, 1e-12, 1e-9] {
        let err = SimulationBuilder::new()
            .gravity(Vec3::zeros())
            .threads(1)
            .add_particle(ParticleInit::at_rest(vec3(0.0, 0.0, 0.0), R))
            .add_particle(ParticleInit::at_rest(vec3(offset, 0.0, 0.0), R))
            .build()
            .unwrap_err();
        println!("offset {offset:e}: {err}");
        assert!(matches!(err, Error::InitialOverlap { id: 0, other: 1, .. }), "{err:?}");
    }
}

#[test]
fn particle_created_overlapping_the_shell_is_pushed_back_without_gaining_energy() {
    // 20 % of the radius into the shell: the spring pushes it out; the kinetic energy it
    // gains is bounded by the stored elastic energy ½ k_n δ².
    let delta = 0.2 * R;
    let mut sim = SimulationBuilder::new()
        .geometry(Drum::capped(0.02, 0.03, 0.0))
        .gravity(Vec3::zeros())
        .threads(1)
        .add_particle(ParticleInit::at_rest(vec3(0.02 - R + delta, 0.0, 0.015), R))
        .build()
        .unwrap();
    sim.run_steps(5000).unwrap();
    let ke = sim.particles().kinetic_energy();
    let stored = 0.5 * 1000.0 * delta * delta;
    let x = sim.particles().positions()[0];
    println!("KE after release {ke:.3e} J, stored {stored:.3e} J, x = {:.5} m", x.x);
    assert!(ke < stored);
    assert!(x.x + R < 0.02, "still inside the shell");
}

#[test]
fn time_step_above_the_stability_limit_is_refused_or_reported() {
    // Built normally, dt > t_col/30 is refused.
    let b = || SimulationBuilder::new().geometry(Drum::capped(0.02, 0.03, 0.0)).fill(Fill::lattice(300)).seed(4);
    assert!(matches!(b().dt(1.5e-4).build().unwrap_err(), Error::TimeStepTooLarge { .. }));
    // Opted out, AB3 at dt = 1.5e-4 s (ω₀ dt ≈ 1.1, beyond its stability limit ≈ 0.72) blows
    // up: the run must stop with a typed error, never continue with NaN.
    for dt in [1.5e-4, 3e-4] {
        let mut sim = b().dt(dt).allow_large_dt().build().unwrap();
        let r = sim.run_steps(20_000);
        println!("dt = {dt:e}: {r:?}");
        let err = r.expect_err("an unstable run must be reported");
        assert!(matches!(err, Error::ExcessiveOverlap { .. } | Error::NonFiniteState { .. }));
    }
    // At the limit itself (t_col/30) the same bed runs and loses energy.
    let mut sim = b().dt(1.3e-5).build().unwrap();
    let ke0 = sim.particles().kinetic_energy();
    sim.run_steps(20_000).unwrap();
    assert!(sim.particles().kinetic_energy() < ke0);
    assert!(all_finite(sim.particles()));
}

/// Mechanical energy of a bed in a capped drum of radius `radius` and length `length`
/// under Table 1's law (J): kinetic, gravitational (from the simulation's g), the normal
/// springs' k_n δ²/2 of every pair and of the shell and plates, and the tangential springs'
/// k_t |s|²/2 of every pair and wall history. The sum is a bookkeeping of the discrete state,
/// exact only to the stored springs' half-step lead (the midpoint update) and the
/// integrator's phase error, both of the order of ω dt times the energy in motion.
fn mechanical_energy(sim: &Simulation<LinearSpringDashpot, Drum<Capped>>, radius: f64, length: f64) -> [f64; 4] {
    let (p, law, wall_law, g) = (sim.particles(), sim.law(), sim.wall_law(), sim.gravity());
    let kinetic = p.kinetic_energy();
    let gravity: f64 = p.positions().iter().zip(p.masses()).map(|(x, m)| -m * g.dot(x)).sum();
    let pairs: f64 = sim.contacts().iter().map(|c| 0.5 * law.kn * c.overlap * c.overlap).sum();
    let walls: f64 = p
        .positions()
        .iter()
        .zip(p.radii())
        .map(|(x, &r)| {
            let shell = ((x.x * x.x + x.y * x.y).sqrt() + r - radius).max(0.0);
            let plates = (r - x.z).max(0.0).powi(2) + (x.z + r - length).max(0.0).powi(2);
            0.5 * wall_law.kn * (shell * shell + plates)
        })
        .sum();
    let springs = sim.pair_history().iter().map(|s| 0.5 * law.kt * s.norm_squared()).sum::<f64>()
        + sim.wall_history().iter().map(|s| 0.5 * wall_law.kt * s.norm_squared()).sum::<f64>();
    [kinetic, gravity, pairs + walls, springs]
}

#[test]
fn deep_static_bed_does_not_creep_or_gain_energy() {
    // A bed about 10 layers deep at rest in a capped drum, settled, then 20 000 more steps.
    let mut sim = SimulationBuilder::new()
        .geometry(Drum::capped(0.025, 0.02, 0.0))
        .fill(Fill::lattice(700))
        .seed(5)
        .build()
        .unwrap();
    sim.run_for(1.5).unwrap();
    let ke0 = sim.particles().kinetic_energy();
    let x0: Vec<Vec3> = sim.particles().positions().to_vec();
    let total = |e: [f64; 4]| e.iter().sum::<f64>();
    let e0 = mechanical_energy(&sim, 0.025, 0.02);
    let mut ke_max: f64 = 0.0;
    let mut rise: f64 = f64::NEG_INFINITY;
    for _ in 0..200 {
        sim.run_steps(100).unwrap();
        ke_max = ke_max.max(sim.particles().kinetic_energy());
        rise = rise.max(total(mechanical_energy(&sim, 0.025, 0.02)) - total(e0));
    }
    let e1 = mechanical_energy(&sim, 0.025, 0.02);
    println!(
        "mechanical energy [kinetic, gravity, normal springs, tangential springs] settled {e0:?}, \
         after 20 000 steps {e1:?} J: fell by {:.3e} J, largest rise over the settled value {rise:.3e} J",
        total(e0) - total(e1)
    );
    let mut moved: Vec<f64> = sim.particles().positions().iter().zip(&x0).map(|(a, b)| (a - b).norm()).collect();
    moved.sort_by(f64::total_cmp);
    let (p50, p99, max) = (moved[moved.len() / 2], moved[moved.len() * 99 / 100], moved[moved.len() - 1]);
    println!(
        "KE settled {ke0:.3e} J, largest over 20 000 more steps {ke_max:.3e} J; displacement median {p50:.2e} m, 99th percentile {p99:.2e} m, max {max:.2e} m"
    );
    assert!(ke0 < 1e-8, "bed did not settle: {ke0}");
    // The dissipative contacts create no energy: over the 0.2 s the total (kinetic energy
    // alone may grow, fed by the springs and gravity: it more than doubled) falls, and
    // sampled every 100 steps it never rises above the settled value by more than a tenth of
    // the energy in motion, the bookkeeping's own imprecision (measured: it fell by 2.0e-13
    // J, and rose at most 8.4e-15 J above the settled value, 4.6 % of the settled kinetic
    // energy; a dashpot of the wrong sign would feed it without bound).
    assert!(total(e1) < total(e0), "energy grew in a static bed: {:.3e} J", total(e1) - total(e0));
    let allowance = 0.1 * ke0;
    assert!(rise <= allowance, "energy rose {rise:.3e} J above the settled value (allowed {allowance:.1e} J)");
    // The bulk does not creep: 99 % of the particles move less than 1 µm in 0.2 s. (Free
    // spheres on the surface may still roll: the model has no rolling resistance.)
    assert!(p99 < 1e-6, "static bed crept: 99th percentile {p99} m");
}

/// Two spheres sliding past each other along z, touching; their pair is placed across the
/// periodic seam (z0 = 0) or in the middle of the cell (z0 = L/2). Returns the relative
/// velocity and spin history.
fn seam_pair(z0: f64) -> Vec<[f64; 4]> {
    let l = 0.03;
    let overlap = 2e-5;
    let mut sim = SimulationBuilder::new()
        .geometry(Drum::periodic(0.02, l, 0.0))
        .gravity(Vec3::zeros())
        .threads(1)
        .dt(1e-6)
        .add_particle(
            ParticleInit::at_rest(vec3(0.0, 0.0, z0 - R + 0.5 * overlap), R).with_velocity(vec3(0.02, 0.0, 0.3)),
        )
        .add_particle(
            ParticleInit::at_rest(vec3(0.0, 0.0, z0 + R - 0.5 * overlap), R).with_velocity(vec3(-0.02, 0.0, 0.3)),
        )
        .build()
        .unwrap();
    let mut out = Vec::new();
    for _ in 0..400 {
        sim.step().unwrap();
        let p = sim.particles();
        let (a, b) = (p.index_of(0).unwrap(), p.index_of(1).unwrap());
        let dz = p.unwrapped_z(b) - p.unwrapped_z(a);
        out.push([p.velocities()[a].x, p.velocities()[b].x, p.angular_velocities()[a].y, dz]);
    }
    out
}

#[test]
fn contacts_across_the_periodic_seam_behave_as_anywhere_else() {
    // The pair straddles z = 0 and drifts across it (0.3 m/s for 0.4 ms) while in contact:
    // the seam must be invisible: same forces, history carried across the wrap.
    let at_seam = seam_pair(1e-5);
    let in_middle = seam_pair(0.015);
    let mut worst: f64 = 0.0;
    for (a, b) in at_seam.iter().zip(&in_middle) {
        for k in 0..4 {
            worst = worst.max((a[k] - b[k]).abs() / (b[k].abs() + 1e-6));
        }
    }
    println!("largest relative difference seam vs middle: {worst:e}");
    assert!(worst < 1e-6);
    // The contact actually acted: the x velocities changed sign or at least changed.
    assert!((at_seam.last().unwrap()[0] - 0.02).abs() > 1e-3);
}

#[test]
fn sticking_contacts_stay_bounded_over_long_times() {
    // A settled bed in a drum turning very slowly: contacts stick with tiny relative
    // velocities for a long time; the stored springs must stay within the Coulomb bound.
    let law = LinearSpringDashpot::table1();
    let mut sim = SimulationBuilder::new()
        .geometry(Drum::capped(0.02, 0.02, 1e-3))
        .fill(Fill::lattice(400))
        .seed(6)
        .build()
        .unwrap();
    sim.run_for(1.5).unwrap();
    let p = sim.particles();
    let mut worst: f64 = 0.0;
    let mut stuck = 0;
    for ((i, j), h) in sim.neighbours().pairs().zip(sim.pair_history()) {
        let (i, j) = (i as usize, j as usize);
        let d = sim.geometry().min_image(p.positions()[i] - p.positions()[j]);
        let delta = p.radii()[i] + p.radii()[j] - d.norm();
        if delta > 0.0 && h.norm() > 0.0 {
            stuck += 1;
            worst = worst.max(law.kt * h.norm() / (law.mu * law.kn * delta));
        }
    }
    println!("{stuck} contacts with springs; largest k_t|δt| / (μ k_n δn) = {worst:.3}");
    assert!(stuck > 100);
    assert!(worst <= 1.0 + 1e-9, "a spring exceeds the Coulomb bound");
    assert!(all_finite(p));
}

#[test]
fn cataracting_drum_keeps_every_particle_inside() {
    // Froude number Ω²R/g = 1: particles are thrown across the drum.
    let r: f64 = 0.02;
    let omega = (9.81f64 / r).sqrt();
    let mut sim = SimulationBuilder::new()
        .geometry(Drum::capped(r, 0.02, omega))
        .fill(Fill::lattice(300))
        .seed(7)
        .build()
        .unwrap();
    sim.run_for(1.0).unwrap();
    let p = sim.particles();
    assert!(all_finite(p));
    let speed = drumdem::measure::max_speed(p);
    println!("Froude 1: max speed {speed:.3} m/s (shell speed {:.3} m/s)", omega * r);
    for i in 0..p.len() {
        let x = p.positions()[i];
        assert!((x.x * x.x + x.y * x.y).sqrt() < r, "particle {} left through the shell", p.ids()[i]);
        assert!(x.z > 0.0 && x.z < 0.02, "particle {} left through an end plate", p.ids()[i]);
    }
    assert!(speed < 5.0 * omega * r, "unphysical speeds");
}

/// After every step, a pair that did not touch when the step's forces were evaluated holds no
/// tangential spring, and neither does a particle that did not touch the shell: the engine
/// clears only the contacts that ended since the evaluation before, so a missed one would
/// carry a stale spring into a later contact.
fn check_ended_contacts_hold_no_history(sim: &Simulation<LinearSpringDashpot, Drum<Periodic>>, before: &[Vec3]) {
    use drumdem::geometry::Geometry;
    let p = sim.particles();
    let g = sim.geometry();
    for ((i, j), h) in sim.neighbours().pairs().zip(sim.pair_history()) {
        let (i, j) = (i as usize, j as usize);
        let d = g.min_image(before[i] - before[j]);
        let reach = p.radii()[i] + p.radii()[j];
        if d.norm_squared() >= reach * reach {
            assert_eq!(*h, Vec3::zeros(), "pair ({i}, {j}) apart but holds a spring");
        }
    }
    for (i, h) in sim.wall_history().iter().enumerate() {
        let mut shell = false;
        g.wall_contacts(&before[i], p.radii()[i], &drumdem::WallClock::new(sim.time(), sim.phase()), |c| {
            shell |= c.frictional
        });
        if !shell {
            assert_eq!(*h, Vec3::zeros(), "particle {i} off the shell but holds a spring");
        }
    }
}

#[test]
fn ended_contacts_hold_no_history_step_by_step_and_in_runs() {
    use std::sync::{Arc, Mutex};
    // A fast drum (Froude 0.3) stirs the bed, so contacts start and end every step.
    let r: f64 = 0.02;
    let mut sim = SimulationBuilder::new()
        .geometry(Drum::periodic(r, 0.02, (0.3 * 9.81 / r).sqrt()))
        .fill(Fill::lattice(500))
        .seed(8)
        .threads(2)
        .build()
        .unwrap();
    sim.run_steps(3000).unwrap();
    let mut checked = 0;
    // One step at a time (rayon's blocks): the touching lists stay valid between rebuilds.
    for _ in 0..100 {
        let before = sim.particles().positions().to_vec();
        let builds = sim.neighbours().builds();
        sim.step().unwrap();
        if sim.neighbours().builds() == builds {
            check_ended_contacts_hold_no_history(&sim, &before);
            checked += 1;
        }
    }
    // Runs of five steps (the thread team; its plan at the start of a run clears the lists,
    // so from the second step on they are valid). The observer keeps the positions after
    // the fourth step, which the fifth step's forces saw.
    let frames: Arc<Mutex<Vec<Vec<Vec3>>>> = Arc::default();
    let store = Arc::clone(&frames);
    sim.attach(1, move |f: &Frame<'_>| {
        let mut s = store.lock().unwrap();
        s.push(f.particles.positions().to_vec());
        if s.len() > 2 {
            s.remove(0);
        }
    })
    .unwrap();
    for _ in 0..60 {
        let builds = sim.neighbours().builds();
        sim.run_steps(5).unwrap();
        if sim.neighbours().builds() == builds {
            let before = frames.lock().unwrap()[0].clone();
            check_ended_contacts_hold_no_history(&sim, &before);
            checked += 1;
        }
    }
    assert!(checked > 100, "only {checked} steps without a rebuild were checked");
}

/// A law that refuses anything but a real contact: positive, finite overlap and finite
/// kinematics (the engine's batches must never hand it an unused lane).
#[derive(Debug, Clone, Copy, PartialEq)]
struct RealContactsOnly(LinearSpringDashpot);

impl ContactLaw for RealContactsOnly {
    type History = Vec3;
    fn force(&self, k: &drumdem::contact::Kinematics, h: &mut Vec3, dt: f64) -> Vec3 {
        assert!(k.overlap > 0.0 && k.overlap < 1e-3, "law called with overlap {}", k.overlap);
        assert!(k.effective_mass > 0.0 && drumdem::math::is_finite(&k.velocity));
        self.0.force(k, h, dt)
    }
    fn normal_force(&self, k: &drumdem::contact::Kinematics) -> f64 {
        assert!(k.overlap > 0.0 && k.overlap < 1e-3, "law called with overlap {}", k.overlap);
        self.0.normal_force(k)
    }
    fn collision_time(&self, c: &drumdem::contact::CollisionScale) -> f64 {
        self.0.collision_time(c)
    }
    fn validate(&self) -> drumdem::Result<()> {
        self.0.validate()
    }
}

fn checked_drum<E: drumdem::geometry::Ends>(drum: Drum<E>, threads: usize) -> Simulation<RealContactsOnly, Drum<E>> {
    let law = RealContactsOnly(LinearSpringDashpot::table1());
    SimulationBuilder::new()
        .geometry(drum)
        .law(law)
        .wall_law(law)
        .fill(Fill::lattice(400))
        .seed(9)
        .threads(threads)
        .build()
        .unwrap()
}

#[test]
fn the_law_sees_only_real_contacts() {
    // Periodic (pair batches, cross-block pairs on 2 threads, shell batches) and capped (end
    // plates one by one), one step at a time and in runs.
    for threads in [1, 2] {
        let mut sim = checked_drum(Drum::periodic(0.02, 0.02, rpm(10.0)), threads);
        sim.run_steps(500).unwrap();
        for _ in 0..20 {
            sim.step().unwrap();
        }
        checked_drum(Drum::capped(0.02, 0.02, rpm(10.0)), threads).run_steps(500).unwrap();
    }
}
