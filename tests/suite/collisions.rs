//! Binary collisions against the closed form of the linear spring–dashpot with the
//! no-attraction cutoff (docs/model.md): restitution, time until the normal force vanishes,
//! time until the overlap ends; sphere–sphere and sphere–shell; and the tangential impulse
//! of a grossly sliding oblique impact, which tells the paper's Coulomb cap μ k_n δ_n apart
//! from μ F_n.

use drumdem::prelude::*;

const R: f64 = 1.5e-3;

/// Measured quantities of one head-on collision.
#[derive(Debug)]
struct Measured {
    restitution: f64,
    force_time: f64,
    overlap_time: f64,
}

/// Runs a collision with `overlap(sim)` and `normal_velocity(sim)` read-outs, recording the
/// overlap of the state each force was evaluated at.
fn run_collision<G: Geometry>(
    mut sim: Simulation<LinearSpringDashpot, G>,
    overlap: impl Fn(&Particles) -> f64,
    normal_force: impl Fn(&Particles) -> f64,
    approach_speed: impl Fn(&Particles) -> f64,
) -> Measured {
    let dt = sim.dt();
    let v_in = approach_speed(sim.particles());
    let (mut first, mut force_end, mut overlap_end) = (None, None, None);
    for n in 0..200_000u64 {
        let delta = overlap(sim.particles());
        sim.step().unwrap();
        let f = normal_force(sim.particles());
        if first.is_none() && delta > 0.0 {
            first = Some(n);
        }
        if let Some(n0) = first {
            if force_end.is_none() && n > n0 && f <= 0.0 {
                force_end = Some(n);
            }
            if overlap_end.is_none() && delta <= 0.0 {
                overlap_end = Some(n);
                break;
            }
        }
    }
    let n0 = first.expect("contact happened") as f64;
    Measured {
        restitution: -approach_speed(sim.particles()) / v_in,
        force_time: (force_end.unwrap() as f64 - n0) * dt,
        overlap_time: (overlap_end.unwrap() as f64 - n0) * dt,
    }
}

/// Head-on collision of two 3 mm spheres closing at 0.5 m/s. Contact begins a fraction
/// `phase` of a step before step 4, so the first overlap seen is `phase · v · dt`.
fn pair_collision(dt: f64, phase: f64) -> Measured {
    pair_collision_with(LinearSpringDashpot::table1(), dt, phase)
}

/// As [`pair_collision`], under `law`.
fn pair_collision_with(law: LinearSpringDashpot, dt: f64, phase: f64) -> Measured {
    let v = 0.25;
    let gap = 0.5 * 2.0 * v * dt * (4.0 - phase);
    let sim = SimulationBuilder::new()
        .gravity(Vec3::zeros())
        .dt(dt)
        .threads(1)
        .law(law)
        .add_particle(ParticleInit::at_rest(vec3(-R - gap, 0.0, 0.0), R).with_velocity(vec3(v, 0.0, 0.0)))
        .add_particle(ParticleInit::at_rest(vec3(R + gap, 0.0, 0.0), R).with_velocity(vec3(-v, 0.0, 0.0)))
        .build()
        .unwrap();
    run_collision(
        sim,
        |p| 2.0 * R - (p.positions()[1] - p.positions()[0]).norm(),
        |p| -p.forces()[0].x,
        |p| p.velocities()[0].x - p.velocities()[1].x,
    )
}

/// A 3 mm sphere hitting the resting shell radially at 0.25 m/s, contact beginning a
/// fraction `phase` of a step before step 4.
fn shell_collision(dt: f64, phase: f64) -> Measured {
    let drum = Drum::capped(0.05, 0.152, 0.0);
    let v = 0.25;
    let gap = v * dt * (4.0 - phase);
    let sim = SimulationBuilder::new()
        .geometry(drum)
        .gravity(Vec3::zeros())
        .dt(dt)
        .threads(1)
        .add_particle(ParticleInit::at_rest(vec3(0.05 - R - gap, 0.0, 0.076), R).with_velocity(vec3(v, 0.0, 0.0)))
        .build()
        .unwrap();
    run_collision(sim, |p| p.positions()[0].x + R - 0.05, |p| -p.forces()[0].x, |p| p.velocities()[0].x)
}

#[test]
fn closed_form_constants() {
    // docs/model.md: e = 0.54419 with the cutoff; F_n returns to zero after 3.677e-4 s (pair) and
    // 5.200e-4 s (shell) for 3 mm spheres of 2500 kg/m³.
    let law = LinearSpringDashpot::table1();
    let m = 2500.0 * std::f64::consts::PI / 6.0 * 3e-3f64.powi(3);
    approx::assert_relative_eq!(law.restitution(), 0.54419, max_relative = 2e-5);
    approx::assert_relative_eq!(law.force_duration(m / 2.0), 3.677e-4, max_relative = 3e-4);
    approx::assert_relative_eq!(law.force_duration(m), 5.200e-4, max_relative = 3e-4);
}

/// The closed form against a direct integration of m ẍ = −max(0, k x + c ẋ) (RK4, 2·10⁵
/// steps per collision), for damping ratios on both sides of 1/√2, where ω_d² − β² changes
/// sign (a one-argument arctangent gets the wrong branch there).
#[test]
fn closed_form_matches_direct_integration_for_any_damping_ratio() {
    for eta in [0.0, 0.22, 0.5, 0.7, 0.72, 0.9, 0.99] {
        let law = LinearSpringDashpot { eta_n: eta, ..LinearSpringDashpot::table1() };
        let (kn, m) = (law.kn, 1.0e-5);
        let c = 2.0 * eta * (kn * m).sqrt();
        let accel = |x: f64, v: f64| -((kn * x + c * v).max(0.0)) / m;
        let t_ref = std::f64::consts::PI * (m / kn).sqrt();
        let h = t_ref / 2.0e5;
        let (mut x, mut v, mut t) = (0.0f64, 1.0f64, 0.0f64);
        // Integrate until the normal force returns to zero (after the first step).
        loop {
            let (k1x, k1v) = (v, accel(x, v));
            let (k2x, k2v) = (v + 0.5 * h * k1v, accel(x + 0.5 * h * k1x, v + 0.5 * h * k1v));
            let (k3x, k3v) = (v + 0.5 * h * k2v, accel(x + 0.5 * h * k2x, v + 0.5 * h * k2v));
            let (k4x, k4v) = (v + h * k3v, accel(x + h * k3x, v + h * k3v));
            let (xn, vn) =
                (x + h / 6.0 * (k1x + 2.0 * k2x + 2.0 * k3x + k4x), v + h / 6.0 * (k1v + 2.0 * k2v + 2.0 * k3v + k4v));
            if kn * xn + c * vn <= 0.0 {
                // Linear interpolation of the force's zero within the step.
                let (f0, f1) = (kn * x + c * v, kn * xn + c * vn);
                let s = f0 / (f0 - f1);
                t += s * h;
                v += s * (vn - v);
                break;
            }
            (x, v, t) = (xn, vn, t + h);
            assert!(t < 10.0 * t_ref, "eta {eta}: the force never returned to zero");
        }
        let (tc, e) = drumdem::contact::cutoff_collision(kn, eta, m);
        approx::assert_relative_eq!(tc, t, max_relative = 1e-4);
        approx::assert_relative_eq!(e, -v, max_relative = 1e-4);
        // API checks, not physics: the law's restitution() and force_duration() are this
        // closed form's (the physics is the RK4 comparison above).
        approx::assert_relative_eq!(law.restitution(), e, max_relative = 1e-12);
        approx::assert_relative_eq!(law.force_duration(m), tc);
    }
}

/// Where contact starts within a step changes the discrete result at first order in dt;
/// every phase must meet the tolerance.
const PHASES: [f64; 5] = [0.01, 0.25, 0.5, 0.75, 0.99];

#[test]
fn head_on_pair_restitution_and_contact_time() {
    let e0 = LinearSpringDashpot::table1().restitution();
    for (dt, tol) in [(1e-5, 0.02), (1e-6, 0.003)] {
        for phase in PHASES {
            let m = pair_collision(dt, phase);
            println!("pair dt={dt:e} phase={phase}: {m:?} (closed form e={e0:.5})");
            assert!((m.restitution / e0 - 1.0).abs() < tol, "dt={dt}: e={} vs {e0}", m.restitution);
            assert!((m.force_time - 3.677e-4).abs() <= 2.0 * dt, "dt={dt}: force time {}", m.force_time);
            assert!((m.overlap_time - 4.261e-4).abs() <= 2.0 * dt, "dt={dt}: overlap time {}", m.overlap_time);
        }
    }
}

/// The engine's head-on pair collision against the closed form with the cutoff, for damping
/// ratios from none to heavy, on both sides of 1/√2 (where the closed form changes branch):
/// within 2e-3 of e at dt = 1e-6 s and within 5e-4 at 2.5e-7 s (first order in dt; 1.1e-3
/// and 2.7e-4 measured at the worst contact phase), the
/// force lasting the closed form's time to two steps.
#[test]
fn pair_restitution_follows_the_closed_form_for_any_damping_ratio() {
    let m = 2500.0 * 4.0 / 3.0 * std::f64::consts::PI * R.powi(3);
    for eta in [0.0, 0.5, 0.72, 0.9] {
        let law = LinearSpringDashpot { eta_n: eta, ..LinearSpringDashpot::table1() };
        let (tc, e) = drumdem::contact::cutoff_collision(law.kn, eta, m / 2.0);
        for (dt, tol) in [(1e-6, 2e-3), (2.5e-7, 5e-4)] {
            for phase in PHASES {
                let got = pair_collision_with(law, dt, phase);
                println!(
                    "eta {eta} dt {dt:e} phase {phase}: e {:.5} (closed form {e:.5}), force time {:.4e} ({tc:.4e})",
                    got.restitution, got.force_time
                );
                assert!((got.restitution - e).abs() < tol, "eta {eta}, dt {dt}: e = {} against {e}", got.restitution);
                assert!((got.force_time - tc).abs() <= 2.0 * dt, "eta {eta}, dt {dt}: force time {}", got.force_time);
            }
        }
    }
}

#[test]
fn ab3_restitution_converges_at_first_order_as_stated() {
    // docs/model.md: a correct AB3 gives e ≈ 0.5532 at 1e-5 s, 0.5488 at 5e-6 s, 0.5451 at 1e-6 s
    // (contact starting just after a step, so the first overlap seen is almost v·dt).
    let e0 = LinearSpringDashpot::table1().restitution();
    let mut errors = Vec::new();
    for (dt, expect) in [(1e-5, 0.5532), (5e-6, 0.5488), (1e-6, 0.5451)] {
        let e = pair_collision(dt, 0.999).restitution;
        println!("dt={dt:e}: e={e:.5} (docs/model.md {expect})");
        assert!((e - expect).abs() < 2e-4, "dt={dt}: e={e} expected {expect}");
        errors.push(e - e0);
    }
    // First order: the error shrinks in proportion to dt.
    let order = (errors[0] / errors[2]).ln() / 10f64.ln();
    println!("observed order {order:.2}");
    assert!((order - 1.0).abs() < 0.1, "observed order {order}");
}

#[test]
fn sphere_shell_restitution_and_contact_time() {
    let e0 = LinearSpringDashpot::table1().restitution();
    for (dt, tol) in [(1e-5, 0.02), (1e-6, 0.003)] {
        for phase in PHASES {
            let m = shell_collision(dt, phase);
            println!("shell dt={dt:e}: {m:?}");
            assert!((m.restitution / e0 - 1.0).abs() < tol, "dt={dt}: e={} vs {e0}", m.restitution);
            assert!((m.force_time - 5.200e-4).abs() <= 2.0 * dt, "dt={dt}: force time {}", m.force_time);
            assert!((m.overlap_time - 6.027e-4).abs() <= 2.0 * dt, "dt={dt}: overlap time {}", m.overlap_time);
        }
    }
}

/// Tangential impulse of an 85° impact on the shell, sliding along the (straight) axis.
/// Returns (J_t / (μ m v_n), μ k_n ∫δ dt / (μ m v_n)).
fn oblique_impulse(cap: CoulombCap) -> (f64, f64) {
    let dt = 1e-6;
    let law = LinearSpringDashpot { cap, ..LinearSpringDashpot::table1() };
    let vn = 0.1;
    let vt = vn * 85f64.to_radians().tan();
    let mut sim = SimulationBuilder::new()
        .geometry(Drum::periodic(0.05, 0.152, 0.0))
        .law(law)
        .gravity(Vec3::zeros())
        .dt(dt)
        .threads(1)
        .add_particle(ParticleInit::at_rest(vec3(0.05 - R - 1e-6, 0.0, 0.076), R).with_velocity(vec3(vn, 0.0, vt)))
        .build()
        .unwrap();
    let m = sim.particles().masses()[0];
    let vz0 = sim.particles().velocities()[0].z;
    let mut integral = 0.0;
    let mut touched = false;
    for _ in 0..100_000 {
        let delta = sim.particles().positions()[0].x + R - 0.05;
        sim.step().unwrap();
        if delta > 0.0 {
            integral += delta * dt;
            touched = true;
        } else if touched {
            break;
        }
        // Gross sliding throughout: the contact point keeps moving along +z.
        let p = sim.particles();
        let slip = p.velocities()[0].z + (p.angular_velocities()[0].cross(&vec3(R, 0.0, 0.0))).z;
        assert!(slip > 0.0, "contact stuck");
    }
    let jt = m * (vz0 - sim.particles().velocities()[0].z);
    let scale = law.mu * m * vn;
    (jt / scale, law.mu * law.kn * integral / scale)
}

#[test]
fn oblique_sliding_impulse_uses_the_elastic_cap() {
    let (jt, elastic) = oblique_impulse(CoulombCap::Elastic);
    println!("paper cap: J_t/(mu m v_n) = {jt:.4}, mu k_n int(delta)/(mu m v_n) = {elastic:.4}");
    assert!((jt / elastic - 1.0).abs() < 0.005, "impulse {jt} vs mu kn int delta {elastic}");
    assert!((jt - 1.4915).abs() < 0.01, "J_t = {jt} mu m v_n, expected 1.4915");
    let (jt_total, _) = oblique_impulse(CoulombCap::TotalNormal);
    println!("mu F_n cap: J_t/(mu m v_n) = {jt_total:.4}");
    assert!((jt_total - 1.5442).abs() < 0.012, "J_t = {jt_total} mu m v_n, expected 1.5442");
    assert!(jt_total - jt > 0.04, "the two caps must be distinguishable");
}

#[test]
fn hard_impact_is_reported_not_silently_wrong() {
    // 20 m/s head-on: the overlap exceeds half a radius; the step must fail with a typed error.
    let mut sim = SimulationBuilder::new()
        .gravity(Vec3::zeros())
        .threads(1)
        .add_particle(ParticleInit::at_rest(vec3(-R - 1e-5, 0.0, 0.0), R).with_velocity(vec3(10.0, 0.0, 0.0)))
        .add_particle(ParticleInit::at_rest(vec3(R + 1e-5, 0.0, 0.0), R).with_velocity(vec3(-10.0, 0.0, 0.0)))
        .build()
        .unwrap();
    let err = sim.run_steps(1000).unwrap_err();
    println!("{err}");
    assert!(matches!(err, Error::ExcessiveOverlap { .. }), "{err:?}");
}

/// Head-on restitution with integrator `I`, contact beginning half a step before step 4.
fn restitution_with<I: Integrator + Clone>(integrator: I, dt: f64) -> f64 {
    let v = 0.25;
    let gap = v * dt * 3.5;
    // The explicit spring update for every integrator (the midpoint one is refused with
    // velocity Verlet and symplectic Euler).
    let mut sim = SimulationBuilder::new()
        .law(LinearSpringDashpot::table1_explicit())
        .integrator(integrator)
        .gravity(Vec3::zeros())
        .dt(dt)
        .threads(1)
        .add_particle(ParticleInit::at_rest(vec3(-R - gap, 0.0, 0.0), R).with_velocity(vec3(v, 0.0, 0.0)))
        .add_particle(ParticleInit::at_rest(vec3(R + gap, 0.0, 0.0), R).with_velocity(vec3(-v, 0.0, 0.0)))
        .build()
        .unwrap();
    sim.run_for(1.5e-3).unwrap();
    let p = sim.particles();
    (p.velocities()[1].x - p.velocities()[0].x) / (2.0 * v)
}

#[test]
fn every_integrator_converges_to_the_closed_form_restitution() {
    let e0 = LinearSpringDashpot::table1().restitution();
    let mut errors = Vec::new();
    for dt in [1e-5, 1e-6] {
        let ab3 = restitution_with(AdamsBashforth3::new(), dt);
        let vv = restitution_with(VelocityVerlet::new(), dt);
        let se = restitution_with(SymplecticEuler::new(), dt);
        println!("dt={dt:e}: AB3 {ab3:.6}, VV {vv:.6}, SE {se:.6} (closed form {e0:.6})");
        // Measured relative errors: AB3 6.6e-4 at 1e-5 s, 3.7e-6 at 1e-6 s; VV and SE
        // 4.8e-3 and 4.5e-4.
        let tol = if dt > 5e-6 { 0.01 } else { 1e-3 };
        for (name, e) in [("AB3", ab3), ("VV", vv), ("SE", se)] {
            assert!((e / e0 - 1.0).abs() < tol, "{name} at dt={dt}: e={e}");
        }
        errors.push([ab3, vv, se].map(|e| (e / e0 - 1.0).abs()));
    }
    // Converges: ten times smaller a step, at least five times smaller an error (the
    // contact's start within a step makes it first order at worst).
    for (k, name) in ["AB3", "VV", "SE"].iter().enumerate() {
        assert!(
            errors[1][k] < errors[0][k] / 5.0,
            "{name} does not converge: {:.2e} then {:.2e}",
            errors[0][k],
            errors[1][k]
        );
    }
}

/// Tangential spring after the first step of a contact that already touches at t = 0 with a
/// tangential velocity v_t well below sliding: it must be v_t dt (one increment), for every
/// integrator.
fn first_spring<I: Integrator + Clone>(integrator: I) -> f64 {
    let dt = 1e-6;
    // The explicit spring update for every integrator (the midpoint one is refused with
    // velocity Verlet and symplectic Euler).
    let mut sim = SimulationBuilder::new()
        .law(LinearSpringDashpot::table1_explicit())
        .integrator(integrator)
        .gravity(Vec3::zeros())
        .dt(dt)
        .threads(1)
        .add_particle(ParticleInit::at_rest(vec3(-R + 1e-5, 0.0, 0.0), R).with_velocity(vec3(0.0, 0.005, 0.0)))
        .add_particle(ParticleInit::at_rest(vec3(R - 1e-5, 0.0, 0.0), R).with_velocity(vec3(0.0, -0.005, 0.0)))
        .build()
        .unwrap();
    sim.step().unwrap();
    sim.pair_history()[0].norm() / (0.01 * dt)
}

#[test]
fn springs_advance_once_per_step_for_every_integrator() {
    for (name, ratio) in [
        ("AB3", first_spring(AdamsBashforth3::new())),
        ("VV", first_spring(VelocityVerlet::new())),
        ("SE", first_spring(SymplecticEuler::new())),
    ] {
        println!("{name}: spring after one step = {ratio:.6} v_t dt");
        assert!((ratio - 1.0).abs() < 0.01, "{name}: spring advanced by {ratio} v_t dt");
    }
}
