//! Cohesion against closed forms: the adhesion parts of the composed law (LIGGGHTS'
//! simplified JKR, Willet's liquid bridge) give k_c A at an overlap and Willet's force at a
//! gap, break at the rupture distance (1 + θ/2) V^(1/3), lose in a quasi-static loading–
//! unloading cycle the energy of the closed-form integral (none for the conservative sjkr,
//! ∫₀^s_rup F ds for the bridge), and hold a pair (or a particle under a wall) against a pull
//! below the pull-off force but not above it. Newton's third law and the Coulomb bound on
//! the repulsive part, |F_t| ≤ μ F_n,rep (this crate's convention; LIGGGHTS bounds by μ |F_n|
//! with the attraction in F_n), still hold.

use drumdem::contact::adhesion::{BridgeState, LiquidBridge, Sjkr};
use drumdem::contact::{Body, ContactLaw, evaluate_pair, evaluate_wall};
use drumdem::geometry::{WallContact, WallId};
use drumdem::prelude::*;
use proptest::prelude::*;
use std::f64::consts::PI;

fn base() -> LinearSpringDashpot {
    LinearSpringDashpot::table1()
}

/// Two bodies at rest with centres `dist` apart along x (body a at the origin's +x side).
fn pair_at(dist: f64, ri: f64, rj: f64) -> (Body, Body) {
    let m = 3.5e-5;
    (
        Body::new(vec3(dist, 0.0, 0.0), Vec3::zeros(), Vec3::zeros(), ri, m),
        Body::new(Vec3::zeros(), Vec3::zeros(), Vec3::zeros(), rj, m),
    )
}

/// LIGGGHTS' contact area, written as it writes it (`cohesion_model_sjkr.h`, with its sign).
fn liggghts_area(d: f64, ri: f64, rj: f64) -> f64 {
    -PI / 4.0 * ((d - ri - rj) * (d + ri - rj) * (d - ri + rj) * (d + ri + rj)) / (d * d)
}

/// Willet's force, MercuryDPM's way (`LiquidBridgeWilletInteraction::computeAdhesionForce`).
fn willet(b: &LiquidBridge, r_eff: f64, gap: f64) -> f64 {
    let r = 2.0 * r_eff;
    let f0 = 2.0 * PI * r * b.surface_tension * b.contact_angle.cos();
    if gap <= 0.0 {
        return f0;
    }
    let sc = gap * (r / b.liquid_bridge_volume).sqrt();
    f0 / (1.0 + (1.05 + 2.5 * sc) * sc)
}

fn bridge(v: f64, gamma: f64, theta: f64) -> LiquidBridge {
    LiquidBridge::willet().liquid_bridge_volume(v).surface_tension(gamma).contact_angle(theta)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    /// sjkr: the force at rest is the normal part's less k_c A, A the contact circle's area,
    /// for a pair (LIGGGHTS' expression) and a wall (the cap circle π (2 r δ − δ²)).
    #[test]
    fn sjkr_attraction_is_kc_times_the_contact_area(
        ri in 0.5e-3..3e-3f64, rj in 0.5e-3..3e-3f64, frac in 1e-4..0.2f64, kc in 0.0..1e7f64,
    ) {
        let delta = frac * ri.min(rj);
        let (a, b) = pair_at(ri + rj - delta, ri, rj);
        let plain = base().composed();
        let law = plain.with_adhesion(Sjkr::new(kc));
        let f = evaluate_pair(&law, &a, &b, &mut Default::default(), 1e-5).force_i.x;
        let f0 = evaluate_pair(&plain, &a, &b, &mut Default::default(), 1e-5).force_i.x;
        let want = kc * liggghts_area(ri + rj - delta, ri, rj);
        prop_assert!((f0 - f - want).abs() <= 1e-9 * want.max(f0.abs()), "{} vs {}", f0 - f, want);
        let wall = WallContact::new(WallId(0), vec3(1.0, 0.0, 0.0), delta, Vec3::zeros(), true);
        let fw = evaluate_wall(&law, &a, &wall, &mut Default::default(), 1e-5).0.x;
        let fw0 = evaluate_wall(&plain, &a, &wall, &mut Default::default(), 1e-5).0.x;
        let want = kc * PI * (2.0 * ri * delta - delta * delta);
        prop_assert!((fw0 - fw - want).abs() <= 1e-9 * want.max(fw0.abs()));
    }

    /// The bridge across a gap: Willet's force once formed, nothing before it formed or from
    /// the rupture distance on; touching, the normal part's force less 2π (2R*) γ cos θ.
    #[test]
    fn bridge_force_at_a_gap_is_willets(
        ri in 0.5e-3..3e-3f64, rj in 0.5e-3..3e-3f64, v in 1e-14..1e-10f64, gamma in 0.0..0.1f64,
        theta in 0.0..std::f64::consts::FRAC_PI_2, at in 0.0..1.5f64, delta in 1e-7..1e-5f64,
    ) {
        let b = bridge(v, gamma, theta);
        let law = base().composed().with_adhesion(b);
        let r_eff = ri * rj / (ri + rj);
        let s_rup = (1.0 + theta / 2.0) * v.cbrt();
        prop_assert!((law.reach() - s_rup).abs() <= 1e-15 * s_rup);
        let gap = at * s_rup;
        let (a, c) = pair_at(ri + rj + gap, ri, rj);
        let mut formed = (Vec3::zeros(), (), BridgeState::new(true));
        let f = evaluate_pair(&law, &a, &c, &mut formed, 1e-5);
        let want = if gap < s_rup { willet(&b, r_eff, gap) } else { 0.0 };
        prop_assert!((f.force_i.x + want).abs() <= 1e-12 * want.max(1e-30), "{} vs {}", f.force_i.x, -want);
        prop_assert_eq!(f.force_i, -f.force_j);
        prop_assert_eq!(formed.2.is_formed(), gap < s_rup);
        let mut fresh = Default::default();
        prop_assert_eq!(evaluate_pair(&law, &a, &c, &mut fresh, 1e-5).force_i, Vec3::zeros());
        // Touching: the bridge forms and pulls with its full force.
        let (a, c) = pair_at(ri + rj - delta, ri, rj);
        let mut h = Default::default();
        let f = evaluate_pair(&law, &a, &c, &mut h, 1e-5).force_i.x;
        let f0 = evaluate_pair(&base().composed(), &a, &c, &mut Default::default(), 1e-5).force_i.x;
        let full = 2.0 * PI * 2.0 * r_eff * gamma * theta.cos();
        prop_assert!((f0 - f - full).abs() <= 1e-12 * f0.max(full));
        prop_assert!(h.2.is_formed());
    }

    /// Newton's third law and the Coulomb bound on the repulsive part, for random sliding,
    /// spinning contacts of both parts (and across gaps for the bridge).
    #[test]
    fn third_law_and_coulomb_bound_hold(
        frac in -0.05..0.1f64, vt in -1.0..1.0f64, vn in -0.3..0.3f64, w in -300.0..300.0f64,
        kc in 0.0..1e6f64, spring in -1e-4..1e-4f64,
    ) {
        let (r, m) = (1.5e-3, 3.5e-5);
        let a = Body::new(vec3(2.0 * r - frac * r, 0.0, 0.0), vec3(vn, vt, 0.0), vec3(0.0, 0.0, w), r, m);
        let c = Body::new(Vec3::zeros(), Vec3::zeros(), Vec3::zeros(), r, m);
        let sjkr = base().composed().with_adhesion(Sjkr::new(kc));
        let wet = base().composed().with_adhesion(bridge(1e-12, 0.072, 0.2));
        let spring = vec3(0.0, spring, 0.0);
        let forces = [
            evaluate_pair(&sjkr, &a, &c, &mut (spring, (), ()), 1e-5),
            evaluate_pair(&wet, &a, &c, &mut (spring, (), BridgeState::new(true)), 1e-5),
        ];
        // Table 1's law bounds by μ k_n δ (its elastic part), the attraction aside.
        let bound = base().mu * base().kn * (frac * r).max(0.0);
        for f in forces {
            prop_assert_eq!(f.force_i, -f.force_j);
            let ft = vec3(0.0, f.force_i.y, f.force_i.z).norm();
            prop_assert!(ft <= bound * (1.0 + 1e-12), "|F_t| = {} > {}", ft, bound);
        }
    }
}

/// The rupture distance: a formed bridge parting quasi-statically still pulls just inside
/// (1 + θ/2) V^(1/3) and breaks just beyond it, and does not form again without a touch.
#[test]
fn the_bridge_breaks_at_the_rupture_distance() {
    for (v, theta) in [(1e-12, 0.0), (3e-13, 0.4), (2e-11, 1.2)] {
        let b = bridge(v, 0.07, theta);
        let s_rup = (1.0 + 0.5 * theta) * f64::cbrt(v);
        let law = base().composed().with_adhesion(b);
        let r = 1.5e-3;
        let mut h = Default::default();
        for gap in [-1e-9, 0.5 * s_rup, 0.999_999 * s_rup] {
            let (a, c) = pair_at(2.0 * r + gap, r, r);
            assert!(evaluate_pair(&law, &a, &c, &mut h, 1e-5).force_i.x < 0.0, "pulls at {gap}");
        }
        let (a, c) = pair_at(2.0 * r + 1.000_001 * s_rup, r, r);
        assert_eq!(evaluate_pair(&law, &a, &c, &mut h, 1e-5).force_i, Vec3::zeros());
        assert!(!h.2.is_formed());
        let (a, c) = pair_at(2.0 * r + 0.5 * s_rup, r, r);
        assert_eq!(evaluate_pair(&law, &a, &c, &mut h, 1e-5).force_i, Vec3::zeros(), "no bridge without a touch");
    }
}

/// The work body a receives over a quasi-static path of centre distances (trapezoid rule,
/// bodies at rest), the history carried along.
fn work_along<L: ContactLaw>(law: &L, path: &[f64], r: [f64; 2]) -> f64 {
    let mut h = L::History::default();
    let mut w = 0.0;
    let mut last: Option<(f64, f64)> = None;
    for &d in path {
        let (a, c) = pair_at(d, r[0], r[1]);
        let f = evaluate_pair(law, &a, &c, &mut h, 1e-5).force_i.x;
        if let Some((d0, f0)) = last {
            w += 0.5 * (f + f0) * (d - d0);
        }
        last = Some((d, f));
    }
    w
}

/// `n` + 1 distances from `a` to `b`.
fn line(a: f64, b: f64, n: usize) -> Vec<f64> {
    (0..=n).map(|k| a + (b - a) * k as f64 / n as f64).collect()
}

/// A loading–unloading cycle (approach from beyond the reach to an overlap, and back), done
/// quasi-statically: sjkr is conservative (the cycle's work is zero; the loading half's
/// attraction does the closed-form work k_c ∫ A dd), and the bridge loses what it does on the
/// way out, ∫₀^s_rup F ds, whose closed form is an arctangent.
#[test]
fn a_loading_unloading_cycle_loses_the_closed_form_energy() {
    let (ri, rj) = (1.5e-3, 1.0e-3);
    let (s, dd) = (ri + rj, ri - rj);
    let delta = 2e-5;
    let n = 200_000;
    // sjkr: G(d) = π/4 (−d³/3 + (S² + D²) d + S² D²/d), k_c A = −dG/dd... the attraction's
    // work over the loading from S to S − δ is k_c (G(S) − G(S − δ)).
    let kc = 3e5;
    let g = |d: f64| PI / 4.0 * (-d * d * d / 3.0 + (s * s + dd * dd) * d + s * s * dd * dd / d);
    let sjkr = base().composed().with_adhesion(Sjkr::new(kc));
    let load = line(s + 1e-4, s - delta, n);
    let unload = line(s - delta, s + 1e-4, n);
    let attraction = work_along(&sjkr, &load, [ri, rj]) - work_along(&base().composed(), &load, [ri, rj]);
    let want = kc * (g(s) - g(s - delta));
    assert!((attraction - want).abs() < 1e-6 * want, "sjkr loading: {attraction} vs {want}");
    let cycle = work_along(&sjkr, &[load.clone(), unload.clone()].concat(), [ri, rj]);
    assert!(cycle.abs() < 1e-6 * want, "sjkr cycle: {cycle} of {want}");
    // The bridge: approach without one, part with one until it breaks.
    let b = bridge(5e-13, 0.072, 0.3);
    let wet = base().composed().with_adhesion(b);
    let s_rup = (1.0 + 0.15) * f64::cbrt(5e-13);
    let path = [line(s + 1.5 * s_rup, s - delta, n), line(s - delta, s + 1.5 * s_rup, n)].concat();
    let lost = -(work_along(&wet, &path, [ri, rj]) - work_along(&base().composed(), &path, [ri, rj]));
    let r = 2.0 * ri * rj / (ri + rj);
    let (aa, bb, c) = (1.05, 2.5, (r / 5e-13).sqrt());
    let q = f64::sqrt(4.0 * bb - aa * aa);
    let f0 = 2.0 * PI * r * 0.072 * 0.3f64.cos();
    // Touching, the bridge pulls with F₀ both ways (no net work); across the gap only on
    // the way out.
    let closed = f0 / c * 2.0 / q * (((2.0 * bb * s_rup * c + aa) / q).atan() - (aa / q).atan());
    // The trapezoid across the break smears one step's worth: (path step) F(s_rup) / 2.
    let step = (1.5 * s_rup + delta) / n as f64;
    assert!((lost - closed).abs() < step * f0 + 1e-6 * closed, "bridge cycle: {lost} vs {closed}");
    assert!((b.rupture_work(ri * rj / (ri + rj)) - closed).abs() < 1e-12 * closed);
}

/// Two bodies of mass m pulled apart by ±F (ramped over `ramp` s, then held), integrated by
/// hand with symplectic Euler: the final gap (negative: overlap).
fn pull_apart<L: ContactLaw>(law: &L, r: f64, d0: f64, force: f64) -> (f64, L::History) {
    let m = 3.5e-5;
    let (dt, ramp, steps) = (2e-6, 0.05, 60_000);
    let (mut x, mut v) = (d0, 0.0);
    let mut h = L::History::default();
    for k in 0..steps {
        let (mut a, mut c) = pair_at(x, r, r);
        (a.velocity, c.velocity) = (vec3(v / 2.0, 0.0, 0.0), vec3(-v / 2.0, 0.0, 0.0));
        let f = evaluate_pair(law, &a, &c, &mut h, dt).force_i.x;
        let pull = force * (k as f64 * dt / ramp).min(1.0);
        // Relative motion of two equal masses: reduced mass m/2.
        v += (f + pull) / (m / 2.0) * dt;
        x += v * dt;
    }
    (x - 2.0 * r, h)
}

/// The pull-off force: a pair at rest held by cohesion stays together under a pull below it
/// and parts above it. sjkr over table 1's spring: g(δ) = k_c π (r δ − δ²/4) − k_n δ peaks at
/// (π k_c r − k_n)² / (π k_c); the bridge pulls hardest touching, 2π (2R*) γ cos θ.
#[test]
fn a_pair_holds_below_the_pull_off_force_and_parts_above() {
    let r = 1.5e-3;
    let kn = base().kn;
    let kc = 1.02 * kn / (PI * r);
    let pull_off = (PI * kc * r - kn).powi(2) / (PI * kc);
    let rest = 4.0 * (PI * kc * r - kn) / (PI * kc);
    let sjkr = base().composed().with_adhesion(Sjkr::new(kc));
    let (held, _) = pull_apart(&sjkr, r, 2.0 * r - rest, 0.9 * pull_off);
    assert!(held < 0.0, "sjkr: parted at 0.9 of the pull-off (gap {held})");
    let (parted, _) = pull_apart(&sjkr, r, 2.0 * r - rest, 1.1 * pull_off);
    assert!(parted > 1e-4, "sjkr: held at 1.1 of the pull-off (gap {parted})");
    let b = bridge(1e-12, 0.072, 0.0);
    let wet = base().composed().with_adhesion(b);
    let f0 = 2.0 * PI * r * 0.072;
    let (held, h) = pull_apart(&wet, r, 2.0 * r - f0 / kn, 0.9 * f0);
    assert!(held < 0.0 && h.2.is_formed(), "bridge: parted at 0.9 of the pull-off (gap {held})");
    let (parted, h) = pull_apart(&wet, r, 2.0 * r - f0 / kn, 1.1 * f0);
    assert!(parted > b.rupture_distance() && !h.2.is_formed(), "bridge: held at 1.1 (gap {parted})");
}

/// The engine across a gap: two touching spheres parting at speed v keep the pair in the
/// neighbour list and the bridge's state through the gap, and come out with the kinetic
/// energy less the bridge's rupture work; a skin no wider than the reach is refused.
#[test]
fn a_simulation_loses_the_rupture_work_to_a_parting_bridge() {
    let (r, rho, v) = (1.5e-3, 2500.0, 0.05);
    let b = bridge(1e-12, 0.072, 0.0);
    let law = base().composed().with_adhesion(b);
    let build = |skin: f64| {
        SimulationBuilder::new()
            .geometry(FreeSpace)
            .law(law)
            .density(rho)
            .gravity(Vec3::zeros())
            .add_particle(ParticleInit::at_rest(vec3(-(r - 5e-10), 0.0, 0.0), r).with_velocity(vec3(
                -v / 2.0,
                0.0,
                0.0,
            )))
            .add_particle(ParticleInit::at_rest(vec3(r - 5e-10, 0.0, 0.0), r).with_velocity(vec3(v / 2.0, 0.0, 0.0)))
            .dt(2e-6)
            .skin(skin)
            .threads(1)
            .build()
    };
    let Err(err) = build(0.9 * b.rupture_distance()) else { panic!("a skin below the reach is accepted") };
    let err = err.to_string();
    assert!(err.contains("skin") && err.contains("reach"), "{err}");
    let mut sim = build(3e-4).unwrap();
    let e0 = sim.particles().kinetic_energy();
    sim.run_steps(5000).unwrap();
    let x = sim.particles().positions();
    assert!((x[1] - x[0]).norm() > 2.0 * r + b.rupture_distance(), "apart beyond the rupture distance");
    let lost = e0 - sim.particles().kinetic_energy();
    let want = b.rupture_work(0.5 * r);
    assert!((lost - want).abs() < 0.01 * want, "lost {lost} J, rupture work {want} J");
}

const HANG_R: f64 = 1.5e-3;

/// The gap (negative: overlap) after 120 ms of a particle of radius [`HANG_R`] put at rest
/// under the top of a still drum's shell (radius 2 cm) with `overlap`, gravity `weight`/m
/// pulling it off.
fn hang<L: ContactLaw>(law: L, overlap: f64, weight: f64) -> f64 {
    let (r, rho, big_r) = (HANG_R, 2500.0, 0.02);
    let m = rho * 4.0 / 3.0 * PI * r.powi(3);
    let mut sim = SimulationBuilder::new()
        .geometry(Drum::periodic(big_r, 0.01, 0.0))
        .law(law)
        .density(rho)
        .gravity(vec3(0.0, -weight / m, 0.0))
        .add_particle(ParticleInit::at_rest(vec3(0.0, big_r - r + overlap, 0.005), r))
        .dt(2e-6)
        .threads(1)
        .build()
        .unwrap();
    sim.run_steps(60_000).unwrap();
    big_r - r - sim.particles().positions()[0].y
}

/// A particle under the top of a still drum's shell, gravity pulling it off the wall: held
/// below the pull-off force, falling above it. sjkr against a wall: g(δ) = k_c π (2 r δ −
/// δ²) − k_n δ peaks at (2π r k_c − k_n)² / (4π k_c); a bridge pulls hardest touching,
/// 2π (2 r) γ cos θ.
#[test]
fn a_particle_hangs_from_the_shell_below_the_pull_off_force_only() {
    let (r, kn) = (HANG_R, base().kn);
    let kc = 1.02 * kn / (2.0 * PI * r);
    let a = 2.0 * PI * r * kc - kn;
    let pull_off = a * a / (4.0 * PI * kc);
    let sjkr = base().composed().with_adhesion(Sjkr::new(kc));
    let stable = |f: f64| (a + (a * a - 4.0 * PI * kc * f).sqrt()) / (2.0 * PI * kc);
    let gap = hang(sjkr, stable(0.9 * pull_off), 0.9 * pull_off);
    assert!(gap < 0.0, "sjkr: fell at 0.9 of the pull-off (gap {gap})");
    // From the same start (the dashpot makes the start of the fall a slow creep).
    let gap = hang(sjkr, stable(0.9 * pull_off), 1.1 * pull_off);
    assert!(gap > 1e-3, "sjkr: held at 1.1 of the pull-off (gap {gap})");
    let b = bridge(1e-12, 0.02, 0.0);
    let f0 = 2.0 * PI * 2.0 * r * 0.02;
    let wet = base().composed().with_adhesion(b);
    let gap = hang(wet, (f0 - 0.9 * f0) / kn, 0.9 * f0);
    assert!(gap < 0.0, "bridge: fell at 0.9 of the pull-off (gap {gap})");
    let gap = hang(wet, 1e-9, 1.1 * f0);
    assert!(gap > 1e-3, "bridge: held at 1.1 of the pull-off (gap {gap})");
}
