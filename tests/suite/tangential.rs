//! Convergence of the tangential spring for an enduring, sticking contact.
//!
//! A sphere (r = 1.5 mm, ρ = 2500 kg/m³, so m = 3.534e-5 kg, I = 2/5 m r²) is pressed onto a
//! flat frictional wall with a constant overlap δ_n = 1e-5 m, its spring displaced
//! tangentially by u₀ = 1e-6 m and released from rest. k_t u₀ = 5e-4 N is far below the
//! Coulomb limit μ k_n δ_n = 7e-3 N, so the contact sticks throughout and the law is linear.
//!
//! **The mode.** The spring pulls the contact point; the sphere translates (v) and spins (ω),
//! and the contact point moves at u̇ = v − a ω × n with the lever arm a = r − δ_n/2. With
//! m v̇ = F and I ω̇ = −a n × F, u obeys m_t ü = F with the effective mass
//! m_t = 1 / (1/m + a²/I) (≈ m / 3.48): a damped oscillator, F = −(k_t u + c_t u̇), with
//! c_t = 2 η_t √(m k_t) (the law's m_ij = m for a wall), so
//!
//! ω₀ = √(k_t / m_t),  ζ = c_t / (2 √(m_t k_t)) = η_t √(m / m_t),
//! T = 2π / (ω₀ √(1 − ζ²)),  Λ = 2π ζ / √(1 − ζ²)  (logarithmic decrement per period).
//!
//! (The other mode, rolling with m a v + I ω fixed, carries no force.)
//!
//! **Why a loop of our own.** [`evaluate_wall`] is the very kernel the engine calls for a
//! shell contact; driving it from a small loop keeps δ_n and the normal exactly constant
//! (in a `Simulation` the normal force would oscillate too and gravity would have to hold
//! the sphere), so the closed form above is exact and only the tangential update is
//! measured. The loop integrates v and ω by Adams–Bashforth, one force evaluation per step
//! advancing the history by dt, as the engine does: with the crate's AB3 (Euler, AB2, then
//! AB3, as [`AdamsBashforth3`]) and with AB4. AB3's own decrement error is third order but
//! large (+6.9e-4 at 1e-5 s, against the midpoint law's −2.2e-4), so the sum shows no clean
//! order; with AB4 the integrator's error is negligible and the law's order shows: first
//! (explicit) and second (midpoint). The convergence orders are asserted with AB4, the
//! explicit update's 19 % and the midpoint's advantage at the paper's dt with both.
//!
//! **The measurement.** The discrete system is linear, so once the parasitic roots have
//! died out the tangential force obeys a two-term recurrence F_{n+1} = p F_n − q F_{n−1}
//! exactly (to rounding); a least-squares fit of p, q gives the step's complex root z, hence
//! T = 2π dt / arg z and Λ = −ln|z| · 2π / arg z, with no interpolation error. The fit's
//! residual is checked, so a signal that is not a damped oscillation fails.
//!
//! `cargo test --release --test suite tangential:: -- --nocapture` prints the convergence table.

use drumdem::contact::{Body, TangentialUpdate, evaluate_pair, evaluate_wall};
use drumdem::geometry::{WallContact, WallId};
use drumdem::prelude::*;
use proptest::prelude::*;

const R: f64 = 1.5e-3;
const OVERLAP: f64 = 1e-5;
const ETA_T: f64 = 0.05;

fn mass() -> f64 {
    2500.0 * 4.0 / 3.0 * std::f64::consts::PI * R.powi(3)
}

fn law(update: TangentialUpdate) -> LinearSpringDashpot {
    LinearSpringDashpot { eta_t: ETA_T, ..LinearSpringDashpot::table1() }.with_tangential(update)
}

/// Closed-form period (s) and logarithmic decrement of the mode.
fn closed_form() -> (f64, f64) {
    let l = law(TangentialUpdate::Midpoint);
    let m = mass();
    let inertia = 0.4 * m * R * R;
    let a = R - 0.5 * OVERLAP;
    let m_t = 1.0 / (1.0 / m + a * a / inertia);
    let w0 = (l.kt / m_t).sqrt();
    let zeta = l.eta_t * (m / m_t).sqrt();
    let root = (1.0 - zeta * zeta).sqrt();
    (2.0 * std::f64::consts::PI / (w0 * root), 2.0 * std::f64::consts::PI * zeta / root)
}

/// Adams–Bashforth increment of order `level + 1` (at most `order`): Euler, AB2, AB3 as the
/// crate's [`AdamsBashforth3`], AB4.
fn ab(level: usize, f: &[Vec3; 4]) -> Vec3 {
    match level {
        0 => f[0],
        1 => (f[0] * 3.0 - f[1]) * 0.5,
        2 => (f[0] * 23.0 - f[1] * 16.0 + f[2] * 5.0) * (1.0 / 12.0),
        _ => (f[0] * 55.0 - f[1] * 59.0 + f[2] * 37.0 - f[3] * 9.0) * (1.0 / 24.0),
    }
}

/// The tangential force (N, along x) at each step, for `periods` closed-form periods, with
/// v and ω integrated by Adams–Bashforth of order `order` (3: the engine's, or 4).
fn release(update: TangentialUpdate, dt: f64, periods: f64, order: usize) -> Vec<f64> {
    let l = law(update);
    let m = mass();
    let inertia = 0.4 * m * R * R;
    let wall = WallContact::new(WallId(0), vec3(0.0, 1.0, 0.0), OVERLAP, Vec3::zeros(), true);
    let mut body = Body::new(vec3(0.0, R - OVERLAP, 0.0), Vec3::zeros(), Vec3::zeros(), R, m);
    let mut spring = vec3(1e-6, 0.0, 0.0);
    let (mut acc, mut alpha) = ([Vec3::zeros(); 4], [Vec3::zeros(); 4]);
    let steps = (periods * closed_form().0 / dt).ceil() as usize;
    let mut out = Vec::with_capacity(steps);
    for n in 0..steps {
        let (f, t) = evaluate_wall(&l, &body, &wall, &mut spring, dt);
        assert_eq!(f.y, l.kn * OVERLAP, "constant normal force, no normal velocity");
        assert!(f.x.abs() < 0.5 * l.mu * l.kn * OVERLAP, "well below the Coulomb limit");
        out.push(f.x);
        // The load that holds δ_n constant balances the normal force: only F_t moves the
        // sphere.
        acc = [vec3(f.x, 0.0, f.z) / m, acc[0], acc[1], acc[2]];
        alpha = [t / inertia, alpha[0], alpha[1], alpha[2]];
        let level = n.min(order - 1);
        body.velocity += ab(level, &acc) * dt;
        body.angular_velocity += ab(level, &alpha) * dt;
    }
    out
}

/// Period (s) and logarithmic decrement from the force samples, by the two-term recurrence
/// fitted after the first `skip` samples; also the fit's relative RMS residual.
fn fit(f: &[f64], dt: f64, skip: usize) -> (f64, f64, f64) {
    let (mut s11, mut s12, mut s22, mut b1, mut b2) = (0.0, 0.0, 0.0, 0.0, 0.0);
    for w in f[skip..].windows(3) {
        let (y, x1, x2) = (w[2], w[1], -w[0]);
        s11 += x1 * x1;
        s12 += x1 * x2;
        s22 += x2 * x2;
        b1 += x1 * y;
        b2 += x2 * y;
    }
    let det = s11 * s22 - s12 * s12;
    let p = (b1 * s22 - b2 * s12) / det;
    let q = (s11 * b2 - s12 * b1) / det;
    let (mut res, mut norm) = (0.0, 0.0);
    for w in f[skip..].windows(3) {
        res += (w[2] - p * w[1] + q * w[0]).powi(2);
        norm += w[2] * w[2];
    }
    let modulus = q.sqrt();
    let arg = (p / (2.0 * modulus)).acos();
    let tau = std::f64::consts::TAU;
    (tau * dt / arg, -modulus.ln() * tau / arg, (res / norm).sqrt())
}

/// (dt, relative period error, relative decrement error) of each dt, for one scheme.
fn errors(update: TangentialUpdate, dts: &[f64], order: usize) -> Vec<(f64, f64, f64)> {
    let (period, decrement) = closed_form();
    dts.iter()
        .map(|&dt| {
            let f = release(update, dt, 6.0, order);
            let (t, d, residual) = fit(&f, dt, 60);
            assert!(residual < 1e-9, "{update:?} at dt = {dt:e}: not a damped oscillation (residual {residual:e})");
            (dt, t / period - 1.0, d / decrement - 1.0)
        })
        .collect()
}

const DTS: [f64; 4] = [1e-5, 5e-6, 2.5e-6, 1.25e-6];

/// Prints the convergence table (Markdown) of the two schemes.
fn print_table(explicit: &[(f64, f64, f64)], midpoint: &[(f64, f64, f64)]) {
    println!(
        "| dt (s) | explicit: decrement error | ratio | period error | midpoint: decrement error | ratio | period error |"
    );
    println!("|---|---|---|---|---|---|---|");
    for i in 0..explicit.len() {
        let ratio = |e: &[(f64, f64, f64)]| if i == 0 { "".to_string() } else { format!("{:.2}", e[i - 1].2 / e[i].2) };
        println!(
            "| {:.3e} | {:+.3e} | {} | {:+.2e} | {:+.3e} | {} | {:+.2e} |",
            explicit[i].0,
            explicit[i].2,
            ratio(explicit),
            explicit[i].1,
            midpoint[i].2,
            ratio(midpoint),
            midpoint[i].1
        );
    }
}

#[test]
fn sticking_contact_converges_at_second_order_with_the_midpoint_update() {
    let (period, decrement) = closed_form();
    println!("closed form: T = {period:.6e} s, decrement {decrement:.6}");
    let table = |order: usize| {
        let explicit = errors(TangentialUpdate::Explicit, &DTS, order);
        let midpoint = errors(TangentialUpdate::Midpoint, &DTS, order);
        println!("\nv and ω by Adams–Bashforth {order}:");
        print_table(&explicit, &midpoint);
        (explicit, midpoint)
    };
    // The engine's AB3: its own O(dt³) decrement error (about +7e-4 at 1e-5 s) is of the
    // size of the midpoint law's O(dt²) one (−2e-4), so the sum does not show a clean order;
    // it is still far below the explicit update's.
    let (explicit3, midpoint3) = table(3);
    assert!((0.17..0.21).contains(&explicit3[0].2), "AB3: explicit decrement error at 1e-5 s: {}", explicit3[0].2);
    assert!(
        midpoint3[0].2.abs() < explicit3[0].2 / 50.0,
        "AB3: midpoint {} vs explicit {}",
        midpoint3[0].2,
        explicit3[0].2
    );
    let (explicit, midpoint) = table(4);
    // With AB4 the law's error dominates: the midpoint's is −(ω₀ dt)²/24 (the spring seen
    // is s + dt² s''/12: k_t and c_t both shrink by (ω₀ dt)²/12).
    let w0dt = DTS[0] * (2.0 * std::f64::consts::PI / period);
    assert!((midpoint[0].2 / (-w0dt * w0dt / 24.0) - 1.0).abs() < 0.25, "midpoint {} vs −(ω₀ dt)²/24", midpoint[0].2);
    // The explicit update's extra dashpot k_t dt/2 over c_t: 19 % at the paper's dt.
    let l = law(TangentialUpdate::Explicit);
    let extra = l.kt * DTS[0] / 2.0 / (2.0 * l.eta_t * (mass() * l.kt).sqrt());
    assert!((explicit[0].2 / extra - 1.0).abs() < 0.05, "explicit {:.4} vs k_t dt/(2 c_t) = {extra:.4}", explicit[0].2);
    assert!((0.17..0.21).contains(&explicit[0].2), "explicit decrement error at 1e-5 s: {}", explicit[0].2);
    for i in 1..DTS.len() {
        let re = explicit[i - 1].2 / explicit[i].2;
        let rm = midpoint[i - 1].2 / midpoint[i].2;
        assert!((1.8..2.2).contains(&re), "explicit: first order, ratio {re} at dt = {:e}", DTS[i]);
        assert!((3.5..4.5).contains(&rm), "midpoint: second order, ratio {rm} at dt = {:e}", DTS[i]);
    }
    // At the paper's dt the midpoint update is far more accurate.
    assert!(midpoint[0].2.abs() < explicit[0].2 / 50.0, "midpoint {} vs explicit {}", midpoint[0].2, explicit[0].2);
    // Both oscillate with the closed-form period.
    for (e, m) in explicit.iter().zip(&midpoint) {
        assert!(e.1.abs() < 5e-3 && m.1.abs() < 5e-3, "period errors {} and {} at dt = {:e}", e.1, m.1, e.0);
    }
}

/// A pair contact's state for the property test: two spheres touching along x (both with
/// Table 1's size), random overlap, relative velocity, spins and stored spring.
fn pair_state() -> impl Strategy<Value = (Body, Body, Vec3, f64)> {
    let v = || (-0.5f64..0.5, -0.5f64..0.5, -0.5f64..0.5).prop_map(|(x, y, z)| vec3(x, y, z));
    let w = || (-300.0f64..300.0, -300.0f64..300.0, -300.0f64..300.0).prop_map(|(x, y, z)| vec3(x, y, z));
    let s = (-2e-5f64..2e-5, -2e-5f64..2e-5).prop_map(|(y, z)| vec3(0.0, y, z));
    (1e-7f64..3e-5, v(), v(), w(), w(), s, prop_oneof![Just(1e-5), Just(2.5e-6), 1e-7f64..2e-5]).prop_map(
        |(overlap, va, vb, wa, wb, spring, dt)| {
            let m = mass();
            let a = Body::new(vec3(2.0 * R - overlap, 0.0, 0.0), va, wa, R, m);
            let b = Body::new(Vec3::zeros(), vb, wb, R, m);
            (a, b, spring, dt)
        },
    )
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 2000, ..ProptestConfig::default() })]

    /// The midpoint update creates no energy in a dissipative contact: over a step the spring's
    /// energy k_t |δ_t|²/2 (stored before, rotated into the plane, vs. stored after) grows by
    /// no more than the work done against the tangential force, −F_t · v_t dt; sticking,
    /// exactly by that work less the dashpot's c_t |v_t|² dt; sliding where the spring alone
    /// is over the cap, by less. (Where only the dashpot pushes the trial force over the cap,
    /// the Cundall–Strack truncation lengthens the spring to the cap, with either update:
    /// there the stored spring is checked to sit at the cap.) The tangential force respects
    /// the elastic Coulomb cap; the stored spring sits at the cap while sliding and within
    /// it plus the dashpot's share and the half step it is stored ahead while sticking.
    #[test]
    fn midpoint_update_is_passive_and_capped((a, b, spring, dt) in pair_state()) {
        let l = LinearSpringDashpot::table1();
        prop_assert_eq!(l.tangential, TangentialUpdate::Midpoint);
        let mut h = spring;
        let p = evaluate_pair(&l, &a, &b, &mut h, dt);
        let n = vec3(1.0, 0.0, 0.0);
        let ft = p.force_i - n * p.force_i.dot(&n);
        let limit = l.mu * l.kn * p.overlap;
        prop_assert!(ft.norm() <= limit * (1.0 + 1e-12) + 1e-18, "|F_t| = {} > {}", ft.norm(), limit);
        prop_assert!(h.dot(&n).abs() <= 1e-12 * h.norm() + 1e-30, "stored spring in the tangent plane");
        // Contact-point velocity, as the kernel forms it (lever arms r − δ/2).
        let arm = R - 0.5 * p.overlap;
        let vt_full = (a.velocity - b.velocity) - (a.angular_velocity * arm + b.angular_velocity * arm).cross(&n);
        let vt = vt_full - n * vt_full.dot(&n);
        // The stored spring: at the cap while sliding (truncated so that it alone gives the
        // capped force); sticking, |k_t s + c_t v_t| ≤ cap for the spring s the force saw,
        // and the store is s + v_t dt/2.
        let ct = 2.0 * l.eta_t * (l.kt * mass() / 2.0).sqrt();
        let stored = l.kt * h.norm();
        if ft.norm() >= limit * (1.0 - 1e-9) {
            prop_assert!((stored - limit).abs() <= 1e-9 * limit + 1e-18, "sliding: stored spring {stored} not at the cap {limit}");
        } else {
            let bound = limit + ct * vt.norm() + l.kt * vt.norm() * 0.5 * dt;
            prop_assert!(stored <= bound * (1.0 + 1e-12) + 1e-18, "sticking: stored spring {stored} beyond {bound}");
        }
        // Energy balance of the tangential spring over the step: its energy after the step
        // may not exceed its energy before plus the work the bodies do against the
        // tangential force, −F_t · v_t dt. Sticking, the midpoint update gives exactly
        // ΔE = work − c_t |v_t|² dt. Sliding, it is checked where the spring alone is over
        // the cap (k_t |δ_t + v_t dt/2| ≥ μ k_n δ_n), so that truncation shortens it; where
        // only the dashpot pushes the trial force over the cap, the Cundall–Strack
        // truncation (−F_t / k_t) lengthens the spring to the cap, with either update.
        let e0 = 0.5 * l.kt * spring.norm_squared();
        let e1 = 0.5 * l.kt * h.norm_squared();
        let work_in = -ft.dot(&vt) * dt;
        let scale = e0 + e1 + work_in.abs() + 1e-30;
        let seen = drumdem::contact::project_spring(spring, &n) + vt * (0.5 * dt);
        let sticking = ft.norm() < limit * (1.0 - 1e-9);
        if sticking || l.kt * seen.norm() >= limit {
            prop_assert!(e1 - e0 <= work_in + 1e-9 * scale, "energy created: ΔE = {} > work {} (sticking {sticking})", e1 - e0, work_in);
        }
        if sticking {
            let dissipated = ct * vt.norm_squared() * dt;
            prop_assert!((e1 - e0 - (work_in - dissipated)).abs() <= 1e-9 * scale, "sticking: ΔE = {} ≠ work {} − c_t |v_t|² dt {}", e1 - e0, work_in, dissipated);
        }
    }
}

/// Symplectic Euler (order 1 here: v_{n+1} = v_n + a_n dt, and the next evaluation advances
/// the spring by v_{n+1} dt, exactly the displacement x_n → x_{n+1}, as in the engine) and
/// velocity Verlet evaluate at positions a whole increment ahead of the springs. There the
/// explicit update is level with the positions and the midpoint one lags half a step: a
/// dashpot of −k_t dt/2 that takes about 19 % off the decrement at the paper's dt. The
/// builder therefore refuses the midpoint update with those integrators.
#[test]
fn with_symplectic_euler_the_explicit_update_is_the_consistent_one() {
    let explicit = errors(TangentialUpdate::Explicit, &[1e-5, 5e-6], 1);
    let midpoint = errors(TangentialUpdate::Midpoint, &[1e-5, 5e-6], 1);
    println!("symplectic Euler, decrement errors: explicit {explicit:?}, midpoint {midpoint:?}");
    assert!(explicit[0].2.abs() < 0.01, "explicit: {explicit:?}");
    assert!(midpoint[0].2 < -0.15, "midpoint lags: {midpoint:?}");
    // First order in dt for the midpoint update (the lag halves with dt).
    assert!((midpoint[1].2 / midpoint[0].2 - 0.5).abs() < 0.05, "{midpoint:?}");
    let build = |law: LinearSpringDashpot| {
        SimulationBuilder::new()
            .geometry(Drum::periodic(0.02, 0.02, 0.0))
            .law(law)
            .fill(Fill::lattice(20))
            .integrator(SymplecticEuler::new())
            .build()
            .map(|_| ())
    };
    let err = build(LinearSpringDashpot::table1()).unwrap_err();
    assert!(matches!(err, Error::TangentialUpdateMismatch { .. }), "{err}");
    build(LinearSpringDashpot::table1_explicit()).unwrap();
    let verlet = SimulationBuilder::new()
        .geometry(Drum::periodic(0.02, 0.02, 0.0))
        .fill(Fill::lattice(20))
        .integrator(VelocityVerlet::new())
        .build()
        .map(|_| ())
        .unwrap_err();
    assert!(verlet.to_string().contains("with_tangential(TangentialUpdate::Explicit)"), "{verlet}");
    // A Hertz law and a pair table are asked too; AB3 takes either update.
    let glass = drumdem::contact::Material::new("glass", 5e6, 0.45, 0.9, 0.5);
    let hertz = drumdem::contact::HertzMindlin::mixed(&glass, &glass).unwrap();
    let table = drumdem::contact::PairTable::new(2, LinearSpringDashpot::table1_explicit()).pair(
        0,
        1,
        LinearSpringDashpot::table1(),
    );
    for refused in [
        SimulationBuilder::new()
            .geometry(Drum::periodic(0.02, 0.02, 0.0))
            .law(hertz)
            .fill(Fill::lattice(20))
            .integrator(VelocityVerlet::new())
            .build()
            .map(|_| ()),
        SimulationBuilder::new()
            .geometry(Drum::periodic(0.02, 0.02, 0.0))
            .law(table.clone())
            .fill(Fill::lattice(20))
            .integrator(VelocityVerlet::new())
            .build()
            .map(|_| ()),
    ] {
        assert!(matches!(refused, Err(Error::TangentialUpdateMismatch { .. })), "{refused:?}");
    }
    SimulationBuilder::new().geometry(Drum::periodic(0.02, 0.02, 0.0)).fill(Fill::lattice(20)).build().unwrap();
}
