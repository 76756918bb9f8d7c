//! Hertz–Mindlin against Hertz theory: contact time, largest overlap and peak force of an
//! undamped impact, and the restitution its damping gives against a fine-step integration of
//! the same equation, for sphere–sphere and sphere–wall impacts at several speeds and e.

use drumdem::contact::{CollisionScale, FrictionLimit, HertzMindlin, Material};
use drumdem::prelude::*;

const R: f64 = 1.5e-3;
const RHO: f64 = 2500.0;
/// The test material's Young's modulus (Pa) and Poisson ratio.
const E: f64 = 1e7;
const NU: f64 = 0.3;

fn mass() -> f64 {
    RHO * 4.0 / 3.0 * std::f64::consts::PI * R.powi(3)
}

fn law(e: f64) -> HertzMindlin {
    let m = Material::new("test glass", E, NU, e, 0.5);
    HertzMindlin::mixed(&m, &m).unwrap()
}

/// E* of two spheres of the test material, from the material's inputs (not the crate's):
/// 1/E* = 2 (1 − ν²)/E, Pa.
fn e_star() -> f64 {
    E / (2.0 * (1.0 - NU * NU))
}

/// Undamped Hertz contact time 2.868 (m*²/(R* E*² v))^(1/5) (Johnson 1985), s.
fn hertz_time(m_eff: f64, r_eff: f64, v: f64) -> f64 {
    2.868 * (m_eff * m_eff / (r_eff * e_star() * e_star() * v)).powf(0.2)
}

/// Largest overlap of an undamped Hertz impact, (15 m* v²/(16 E* √R*))^(2/5), m.
fn hertz_overlap(m_eff: f64, r_eff: f64, v: f64) -> f64 {
    (15.0 * m_eff * v * v / (16.0 * e_star() * r_eff.sqrt())).powf(0.4)
}

#[test]
fn the_effective_moduli_follow_the_mixing_rules() {
    // Like materials: E* = E / (2 (1 − ν²)) = 5.4945e6 Pa, G* = E / (4 (2 − ν)(1 + ν))
    // = 1.1312e6 Pa.
    let l = law(0.8);
    assert!((l.effective_youngs_modulus() / 5.494_505_494_5e6 - 1.0).abs() < 1e-10, "{}", l.effective_youngs_modulus());
    assert!((l.effective_shear_modulus() / 1.131_221_719_5e6 - 1.0).abs() < 1e-10, "{}", l.effective_shear_modulus());
    // Glass (1e7 Pa, 0.3) on steel (2e11 Pa, 0.29): 1/E* = (1 − 0.09)/1e7 + (1 − 0.0841)/2e11,
    // 1/G* = 2 (1.7)(1.3)/1e7 + 2 (1.71)(1.29)/2e11; restitution and friction averaged.
    let glass = Material::new("glass", 1e7, 0.3, 0.8, 0.4);
    let steel = Material::new("steel", 2e11, 0.29, 0.6, 0.2);
    let w = HertzMindlin::mixed(&glass, &steel).unwrap();
    let e_gs = 1.0 / (0.91 / 1e7 + 0.9159 / 2e11);
    let g_gs = 1.0 / (4.42 / 1e7 + 4.4118 / 2e11);
    assert!((w.effective_youngs_modulus() / e_gs - 1.0).abs() < 1e-12, "{}", w.effective_youngs_modulus());
    assert!((w.effective_shear_modulus() / g_gs - 1.0).abs() < 1e-12, "{}", w.effective_shear_modulus());
    assert!((w.restitution() - 0.7).abs() < 1e-15 && (w.friction() - 0.3).abs() < 1e-15);
}

/// What one impact gave: contact time (s), largest overlap (m), peak normal force (N),
/// restitution.
#[derive(Debug)]
struct Impact {
    time: f64,
    overlap: f64,
    force: f64,
    restitution: f64,
}

/// A head-on impact at closing speed `v` run by the engine at `steps_per_contact` steps per
/// Hertz contact time: two spheres in free space, or (`wall`) one sphere against the end
/// plate of a capped drum, without gravity.
fn impact(l: HertzMindlin, v: f64, wall: bool, steps_per_contact: f64) -> Impact {
    let m = mass();
    let (m_eff, r_eff) = if wall { (m, R) } else { (0.5 * m, 0.5 * R) };
    let tc = l.hertz_contact_time(m_eff, r_eff, v);
    let dt = tc / steps_per_contact;
    let gap = 3.0 * v * dt;
    let b = SimulationBuilder::new().law(l).gravity(Vec3::zeros()).dt(dt).impact_speed(v).threads(1);
    let mut sim: Box<dyn AnySimulation> = if wall {
        Box::new(
            b.geometry(Drum::capped(0.01, 0.02, 0.0))
                .add_particle(ParticleInit::at_rest(vec3(0.0, 0.0, R + gap), R).with_velocity(vec3(0.0, 0.0, -v)))
                .build()
                .unwrap(),
        )
    } else {
        Box::new(
            b.add_particle(ParticleInit::at_rest(vec3(-R - gap / 2.0, 0.0, 0.0), R).with_velocity(vec3(
                0.5 * v,
                0.0,
                0.0,
            )))
            .add_particle(ParticleInit::at_rest(vec3(R + gap / 2.0, 0.0, 0.0), R).with_velocity(vec3(
                -0.5 * v,
                0.0,
                0.0,
            )))
            .build()
            .unwrap(),
        )
    };
    let (mut touching_steps, mut max_overlap, mut max_force) = (0u64, 0.0f64, 0.0f64);
    for _ in 0..(10.0 * steps_per_contact) as usize {
        sim.step().unwrap();
        let p = sim.particles();
        let overlap = if wall { R - p.positions()[0].z } else { 2.0 * R - (p.positions()[1].x - p.positions()[0].x) };
        // The force stored is the one evaluated at the start of the step just taken.
        let f = if wall { p.forces()[0].z.abs() } else { p.forces()[0].x.abs() };
        max_force = max_force.max(f);
        if overlap > 0.0 {
            touching_steps += 1;
            max_overlap = max_overlap.max(overlap);
        }
    }
    let p = sim.particles();
    let v_out = if wall { p.velocities()[0].z } else { p.velocities()[1].x - p.velocities()[0].x };
    Impact { time: touching_steps as f64 * dt, overlap: max_overlap, force: max_force, restitution: v_out / v }
}

/// An oblique impact of two equal spheres at closing speed `vn` (normal) and `vt`
/// (tangential), restitution `e`, μ = 0.5, 200 steps per contact time, run by the engine
/// under `limit`: the largest |F_t| / (μ F_n) over the contact's steps (the force of the
/// evaluation at the start of each step, decomposed along the line of centres then), and
/// the tangential impulse over μ times the normal one, J_t / (μ J_n), both summed over
/// those evaluations (|F_t| dt and F_n dt).
fn oblique(limit: FrictionLimit, e: f64, vn: f64, vt: f64) -> (f64, f64) {
    let l = law(e).with_friction_limit(limit);
    let dt = l.hertz_contact_time(0.5 * mass(), 0.5 * R, vn) / 200.0;
    let gap = 3.0 * vn * dt;
    let mut sim = SimulationBuilder::new()
        .law(l)
        .gravity(Vec3::zeros())
        .dt(dt)
        .impact_speed(vn)
        .threads(1)
        .add_particle(ParticleInit::at_rest(vec3(-R - gap / 2.0, 0.0, 0.0), R).with_velocity(vec3(
            0.5 * vn,
            0.5 * vt,
            0.0,
        )))
        .add_particle(ParticleInit::at_rest(vec3(R + gap / 2.0, 0.0, 0.0), R).with_velocity(vec3(
            -0.5 * vn,
            -0.5 * vt,
            0.0,
        )))
        .build()
        .unwrap();
    let (mut worst, mut steps, mut jn, mut jt) = (0.0f64, 0, 0.0, 0.0);
    for _ in 0..2000 {
        let x = sim.particles().positions();
        let n = (x[0] - x[1]).normalize();
        sim.step().unwrap();
        let f = sim.particles().forces()[0];
        let f_n = f.dot(&n); // the push on particle 0, away from particle 1
        if f_n > 0.0 {
            steps += 1;
            let f_t = (f - n * f_n).norm();
            worst = worst.max(f_t / (0.5 * f_n));
            (jn, jt) = (jn + f_n * dt, jt + f_t * dt);
        }
    }
    assert!(steps > 50, "the contact lasted {steps} steps");
    let x = sim.particles().positions();
    assert!((x[1] - x[0]).norm() > 2.0 * R, "the impact ended");
    (worst, jt / (0.5 * jn))
}

#[test]
fn an_oblique_impact_keeps_the_total_tangential_force_within_mu_fn_at_every_step() {
    // 45°, e = 0.8: the contact sticks for most of its duration, and early on (F_n small,
    // the dashpot large) LIGGGHTS' spring-only test lets the total exceed μ F_n.
    let (total, _) = oblique(FrictionLimit::Total, 0.8, 0.5, 0.5);
    let (spring_only, _) = oblique(FrictionLimit::SpringOnly, 0.8, 0.5, 0.5);
    println!("45°, e = 0.8: largest |Ft|/(mu Fn) = {total:.6} (total limit), {spring_only:.3} (spring only)");
    assert!(total <= 1.0 + 1e-12, "|Ft| reached {total} mu Fn");
    assert!(spring_only > 1.5, "the spring-only test is the old law: {spring_only}");
    // 85°, sliding: the tangential impulse stays within μ times the normal one with the
    // total limit; the spring-only test adds the dashpot while the spring is below it.
    let (total, jt) = oblique(FrictionLimit::Total, 0.8, 0.2, 0.2 * 85f64.to_radians().tan());
    let (_, jt_spring) = oblique(FrictionLimit::SpringOnly, 0.8, 0.2, 0.2 * 85f64.to_radians().tan());
    println!(
        "85°, e = 0.8: J_t/(mu J_n) = {jt:.6} (total limit, |Ft|/(mu Fn) <= {total:.6}), {jt_spring:.5} (spring only)"
    );
    assert!(total <= 1.0 + 1e-12);
    // Sliding but for the last steps of the contact (where F_n falls to zero): J_t just
    // below μ J_n with the total limit, above it with the spring-only test.
    assert!(jt <= 1.0 + 1e-12 && jt > 0.95, "J_t / (mu J_n) = {jt}");
    assert!(jt_spring > 1.05, "{jt_spring}");
}

/// LIGGGHTS' Hertz normal law, written out here from its documentation rather than taken
/// from the crate: F_n = max(0, k_n δ + γ_n δ̇), k_n = 4/3 E* √(R* δ), γ_n = −2 √(5/6) β
/// √(S_n m*), S_n = 2 E* √(R* δ), β = ln e / √(ln² e + π²); integrated by RK4 at
/// t_c/20 000: the restitution that damping gives.
fn fine_restitution(e: f64, wall: bool, v: f64) -> f64 {
    let m = mass();
    let (m_eff, r_eff) = if wall { (m, R) } else { (0.5 * m, 0.5 * R) };
    let h = hertz_time(m_eff, r_eff, v) / 20_000.0;
    let e_star = e_star();
    let beta = e.ln() / (e.ln().powi(2) + std::f64::consts::PI.powi(2)).sqrt();
    // δ and its rate (approach positive).
    let force = |d: f64, dd: f64| {
        if d <= 0.0 {
            return 0.0;
        }
        let root = (r_eff * d).sqrt();
        let gamma = -2.0 * (5.0f64 / 6.0).sqrt() * beta * (2.0 * e_star * root * m_eff).sqrt();
        (4.0 / 3.0 * e_star * root * d + gamma * dd).max(0.0)
    };
    let (mut d, mut dd) = (0.0, v);
    let acc = |d: f64, dd: f64| -force(d, dd) / m_eff;
    loop {
        let (k1x, k1v) = (dd, acc(d, dd));
        let (k2x, k2v) = (dd + 0.5 * h * k1v, acc(d + 0.5 * h * k1x, dd + 0.5 * h * k1v));
        let (k3x, k3v) = (dd + 0.5 * h * k2v, acc(d + 0.5 * h * k2x, dd + 0.5 * h * k2v));
        let (k4x, k4v) = (dd + h * k3v, acc(d + h * k3x, dd + h * k3v));
        d += h / 6.0 * (k1x + 2.0 * k2x + 2.0 * k3x + k4x);
        dd += h / 6.0 * (k1v + 2.0 * k2v + 2.0 * k3v + k4v);
        if d < 0.0 {
            return -dd / v;
        }
    }
}

#[test]
fn undamped_impacts_follow_hertz_theory() {
    let l = law(1.0);
    let m = mass();
    for wall in [false, true] {
        let (m_eff, r_eff) = if wall { (m, R) } else { (0.5 * m, 0.5 * R) };
        for v in [0.1, 0.5, 2.0] {
            let got = impact(l, v, wall, 200.0);
            let tc = hertz_time(m_eff, r_eff, v);
            let dmax = hertz_overlap(m_eff, r_eff, v);
            let fmax = 4.0 / 3.0 * e_star() * r_eff.sqrt() * dmax.powf(1.5);
            let what = format!("{} at {v} m/s: {got:?}", if wall { "sphere–wall" } else { "sphere–sphere" });
            assert!((got.time / tc - 1.0).abs() < 0.015, "contact time {} against {tc}, {what}", got.time);
            assert!((got.overlap / dmax - 1.0).abs() < 0.005, "overlap against {dmax}, {what}");
            assert!((got.force / fmax - 1.0).abs() < 0.01, "peak force against {fmax}, {what}");
            assert!((got.restitution - 1.0).abs() < 0.01, "elastic, {what}");
        }
    }
}

#[test]
fn damped_restitution_matches_a_fine_integration_of_liggghts_law() {
    for wall in [false, true] {
        for (e, expected) in [(0.5, 0.5503), (0.7, 0.7182), (0.9, 0.9020)] {
            let (mut at_speeds, mut engine) = (Vec::new(), Vec::new());
            for v in [0.2, 1.0] {
                let l = law(e);
                let reference = fine_restitution(e, wall, v);
                let got = impact(l, v, wall, 200.0);
                let what = format!("e = {e}, v = {v} m/s, wall {wall}: engine {got:?}, fine {reference}");
                println!("{what}");
                // 0.09 % at the worst here (the engine steps at t_c/200).
                assert!((got.restitution - reference).abs() < 1.5e-3 * reference, "{what}");
                // The damping is built from e; with the no-attraction cutoff the restitution
                // it gives lies a little above e (LIGGGHTS' formula is exact only without the
                // cutoff): 0.5503, 0.7182 and 0.9020 here.
                assert!((reference - expected).abs() < 1e-4, "{what}: expected {expected}");
                at_speeds.push(reference);
                engine.push(got.restitution);
            }
            // This damping (γ_n ∝ √(S_n m*)) makes the restitution independent of the impact
            // speed: the same at 0.2 and 1 m/s, in the fine integration and in the engine.
            assert!((at_speeds[0] / at_speeds[1] - 1.0).abs() < 1e-4, "e = {e}, wall {wall}: {at_speeds:?}");
            assert!((engine[0] / engine[1] - 1.0).abs() < 1e-4, "engine, e = {e}, wall {wall}: {engine:?}");
        }
    }
}

#[test]
fn the_time_step_check_uses_the_hertz_time_at_the_stated_impact_speed() {
    let l = law(0.8);
    let m = mass();
    let build = |dt: f64, v: f64| {
        SimulationBuilder::new()
            .geometry(Drum::capped(0.01, 0.02, 0.0))
            .law(l)
            .impact_speed(v)
            .dt(dt)
            .add_particle(ParticleInit::at_rest(vec3(0.0, 0.0, 0.01), R))
            .threads(1)
            .build()
    };
    // Hertz's closed form from the material's inputs, not the law's own collision time.
    let t_wall = |v: f64| hertz_time(m, R, v);
    let t_pair = |v: f64| hertz_time(0.5 * m, 0.5 * R, v);
    for v in [0.5, 5.0] {
        let law_time = l.collision_time(&CollisionScale::new(m, R, v).against_wall());
        assert!((law_time / t_wall(v) - 1.0).abs() < 1e-12, "{law_time} against {}", t_wall(v));
    }
    for v in [0.5, 5.0] {
        let tc = t_wall(v).min(t_pair(v));
        assert!(build(0.99 * tc / 30.0, v).is_ok());
        let err = build(1.01 * tc / 30.0, v).unwrap_err();
        assert!(matches!(err, Error::TimeStepTooLarge { .. }), "{err}");
    }
    // Faster impacts are shorter: t_c ∝ v^(−1/5).
    assert!((t_pair(0.5) / t_pair(5.0) - 10f64.powf(0.2)).abs() < 1e-12);
}

#[test]
fn bad_materials_name_the_material_parameter_and_range() {
    let good = Material::new("glass", 1e7, 0.3, 0.8, 0.5);
    for (bad, field, range) in [
        (Material::new("rubber", 1e7, 0.5, 0.8, 0.5), "Poisson", "(-1, 0.5)"),
        (Material::new("rubber", 1e7, -1.0, 0.8, 0.5), "Poisson", "(-1, 0.5)"),
        (Material::new("rubber", 1e7, 0.3, 0.0, 0.5), "restitution", "(0, 1]"),
        (Material::new("rubber", 1e7, 0.3, 1.2, 0.5), "restitution", "(0, 1]"),
        (Material::new("rubber", -1.0, 0.3, 0.8, 0.5), "Young", "(0, inf]"),
        (Material::new("rubber", 1e7, 0.3, 0.8, -0.1), "friction", "[0, inf)"),
    ] {
        let err = HertzMindlin::mixed(&good, &bad).unwrap_err().to_string();
        assert!(err.contains("rubber") && err.contains(field) && err.contains(range), "{err}");
    }
    let err = SimulationBuilder::new()
        .law(HertzMindlin::new(1e7, 4e6, 1.5, 0.5))
        .add_particle(ParticleInit::at_rest(Vec3::zeros(), R))
        .build()
        .unwrap_err()
        .to_string();
    assert!(err.contains("restitution") && err.contains("(0, 1]"), "{err}");
}

mod invariants {
    use super::*;
    use drumdem::contact::evaluate_pair;
    use proptest::prelude::*;

    fn v3(scale: f64) -> impl Strategy<Value = Vec3> {
        (-scale..scale, -scale..scale, -scale..scale).prop_map(|(a, b, c)| vec3(a, b, c))
    }

    /// A sphere of radius `r` of the test material.
    fn body_r(x: Vec3, v: Vec3, w: Vec3, r: f64) -> Body {
        Body::new(x, v, w, r, mass() * (r / R).powi(3))
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(200))]

        /// One Hertz–Mindlin contact of two spheres of unequal sizes (and masses): opposite
        /// forces, zero total torque about the origin, a non-negative normal force, and a
        /// stored spring whose force is within the Coulomb limit μ F_n (the midpoint update
        /// stores the spring half a step ahead of the one the force saw: within
        /// k_t |v_t| dt/2 more).
        #[test]
        fn hertz_mindlin_contact_invariants(
            dir in v3(1.0), overlap in 1e-7..1e-4f64, vi in v3(0.5), vj in v3(0.5),
            wi in v3(300.0), wj in v3(300.0), spring in v3(1e-5), e in 0.3..1.0f64,
            ri in 1.0e-3..2.0e-3f64, rj in 1.0e-3..2.0e-3f64,
        ) {
            prop_assume!(dir.norm() > 1e-3);
            let n = dir.normalize();
            let (ai, aj) = (ri - 0.5 * overlap, rj - 0.5 * overlap);
            let (xi, xj) = (n * ai, -n * aj);
            let l = law(e);
            let mut h = spring;
            let p = evaluate_pair(&l, &body_r(xi, vi, wi, ri), &body_r(xj, vj, wj, rj), &mut h, 1e-5);
            // Newton's third law from j's side (evaluate_pair's force_j is −force_i by
            // construction): the swapped contact, history reversed.
            let mut hr = -spring;
            let q = evaluate_pair(&l, &body_r(xj, vj, wj, rj), &body_r(xi, vi, wi, ri), &mut hr, 1e-5);
            let torques = p.torque_i.norm() + p.torque_j.norm() + 1e-30;
            prop_assert!((p.force_i + q.force_i).norm() <= 1e-12 * p.force_i.norm() + 1e-30);
            prop_assert!((q.torque_i - p.torque_j).norm() <= 1e-12 * torques);
            prop_assert!((q.torque_j - p.torque_i).norm() <= 1e-12 * torques);
            prop_assert!((h + hr).norm() <= 1e-12 * h.norm() + 1e-30);
            let total = xi.cross(&p.force_i) + p.torque_i + xj.cross(&p.force_j) + p.torque_j;
            prop_assert!(total.norm() <= 1e-12 * (p.force_i.norm() * ri.max(rj) + 1e-30), "{}", total);
            let fn_mag = p.force_i.dot(&n);
            prop_assert!(fn_mag >= -1e-12 * p.force_i.norm());
            let kt = 8.0 * l.effective_shear_modulus() * (ri * rj / (ri + rj) * overlap).sqrt();
            prop_assert!(h.dot(&n).abs() <= 1e-9 * h.norm() + 1e-30, "spring off the tangent plane");
            // The default bounds the whole tangential force by μ F_n (issue 36).
            let ft = p.force_i - n * fn_mag;
            prop_assert!(ft.norm() <= 0.5 * fn_mag.max(0.0) * (1.0 + 1e-12) + 1e-18, "|Ft| {} > mu Fn {}", ft.norm(), 0.5 * fn_mag);
            // LIGGGHTS' test bounds the stored spring's force instead (the midpoint update
            // stores it half a step ahead of the one the force saw: within k_t |v_t| dt/2).
            let mut h = spring;
            let lg = l.with_friction_limit(FrictionLimit::SpringOnly);
            let p = evaluate_pair(&lg, &body_r(xi, vi, wi, ri), &body_r(xj, vj, wj, rj), &mut h, 1e-5);
            let fn_mag = p.force_i.dot(&n);
            let v = (vi - vj) - (wi * ai + wj * aj).cross(&n);
            let vt = v - n * v.dot(&n);
            let ahead = kt * vt.norm() * 0.5e-5;
            prop_assert!(kt * h.norm() <= (0.5 * fn_mag.max(0.0) + ahead) * (1.0 + 1e-9) + 1e-18);
        }

        /// A dissipative Hertz–Mindlin collision, oblique and with spin, run by the engine,
        /// never leaves more kinetic energy (translational + rotational) than it began with.
        #[test]
        fn hertz_mindlin_collisions_create_no_energy(
            vt in v3(0.5), w in v3(200.0), vn in 0.05..1.0f64, e in 0.3..0.99f64,
        ) {
            let l = law(e);
            let dt = l.hertz_contact_time(0.5 * mass(), 0.5 * R, vn) / 100.0;
            let mut sim = SimulationBuilder::new()
                .law(l)
                .gravity(Vec3::zeros())
                .dt(dt)
                .impact_speed(vn)
                .threads(1)
                .add_particle(
                    ParticleInit::at_rest(vec3(-R - 2.0 * vn * dt, 0.0, 0.0), R)
                        .with_velocity(vec3(0.5 * vn, 0.5 * vt.y, 0.5 * vt.z))
                        .with_angular_velocity(w),
                )
                .add_particle(
                    ParticleInit::at_rest(vec3(R + 2.0 * vn * dt, 0.0, 0.0), R)
                        .with_velocity(vec3(-0.5 * vn, -0.5 * vt.y, -0.5 * vt.z)),
                )
                .build()
                .unwrap();
            let before = sim.particles().kinetic_energy();
            sim.run_steps(600).unwrap();
            let p = sim.particles();
            prop_assert!((p.positions()[1] - p.positions()[0]).norm() > 2.0 * R, "still in contact");
            let after = p.kinetic_energy();
            prop_assert!(after <= before * (1.0 + 1e-9), "energy created: {before} -> {after}");
        }
    }
}
