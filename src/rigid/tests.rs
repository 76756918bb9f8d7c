//! The free rotation against the invariants and the closed form of the Euler top: the
//! space-frame angular momentum kept, the energy error bounded and second order, the
//! tennis-racket flip with the period of Landau and Lifshitz §37, steady spins about the
//! principal axes, a sphere turning exactly, time reversal.

use super::*;
use crate::math::vec3;

fn moments() -> Vec3 {
    vec3(1.0, 2.0, 3.0)
}

/// The angle between two orientations, rad, accurate near 0 (`angle_to`'s acos is not).
fn angle(a: &Quat, b: &Quat) -> f64 {
    let r = (a.inverse() * b).into_inner();
    2.0 * r.imag().norm().atan2(r.w.abs())
}

fn start() -> Quat {
    Quat::from_euler_angles(0.3, -1.1, 2.0)
}

/// Largest relative energy error over `steps` free steps of `dt` from body-frame ω `w0`, and
/// the orientation at the end.
fn energy_error(w0: Vec3, dt: f64, steps: usize) -> (f64, Quat, Vec3) {
    let q0 = start();
    let l = angular_momentum(&q0, &(q0 * w0), &moments());
    let e0 = rotational_energy(&q0, &l, &moments());
    let mut q = q0;
    let mut worst = 0.0f64;
    for _ in 0..steps {
        q = free_rotation(&q, &l, &moments(), dt);
        worst = worst.max(((rotational_energy(&q, &l, &moments()) - e0) / e0).abs());
    }
    (worst, q, l)
}

/// Complete elliptic integral of the first kind K(k) = π / (2 AGM(1, √(1 − k²))).
fn elliptic_k(k2: f64) -> f64 {
    let (mut a, mut b) = (1.0f64, (1.0 - k2).sqrt());
    while (a - b).abs() > 1e-16 * a {
        (a, b) = ((a + b) / 2.0, (a * b).sqrt());
    }
    std::f64::consts::PI / (2.0 * a)
}

/// Period (s) of the body-frame motion of the Euler top (I₁ < I₂ < I₃), Landau and Lifshitz
/// §37: for M² > 2E I₂, τ = t ω_p with ω_p = √((I₃ − I₂)(M² − 2E I₁) / (I₁ I₂ I₃)), modulus
/// k² = (I₂ − I₁)(2E I₃ − M²) / ((I₃ − I₂)(M² − 2E I₁)), and Ω₁ ∝ cn τ, Ω₂ ∝ sn τ, Ω₃ ∝ dn τ:
/// the period of sn and cn is 4K(k), so T = 4K / ω_p, and Ω₂ (and L_b2) changes sign every
/// T/2. For M² < 2E I₂ the indices 1 and 3 swap (Ω₂ stays the sn).
fn euler_top_period(moments: &Vec3, energy: f64, m2: f64) -> f64 {
    let (i1, i2, i3) = (moments.x, moments.y, moments.z);
    let (wp2, k2) = if m2 > 2.0 * energy * i2 {
        (
            (i3 - i2) * (m2 - 2.0 * energy * i1) / (i1 * i2 * i3),
            (i2 - i1) * (2.0 * energy * i3 - m2) / ((i3 - i2) * (m2 - 2.0 * energy * i1)),
        )
    } else {
        (
            (i2 - i1) * (2.0 * energy * i3 - m2) / (i1 * i2 * i3),
            (i3 - i2) * (m2 - 2.0 * energy * i1) / ((i2 - i1) * (2.0 * energy * i3 - m2)),
        )
    };
    4.0 * elliptic_k(k2) / wp2.sqrt()
}

#[test]
fn a_free_asymmetric_top_keeps_its_angular_momentum_and_bounds_its_energy_error() {
    let w0 = vec3(0.3, 1.0, -0.5);
    let steps = 100_000;
    let (worst, q, l) = energy_error(w0, 0.01, steps);
    // `l` is never changed; what a step can spoil is the angular momentum read back from the
    // orientation and the angular velocity, and the unit length of q.
    let back = angular_momentum(&q, &angular_velocity(&q, &l, &moments()), &moments());
    let l_error = (back - l).norm() / l.norm();
    eprintln!(
        "free top, dt = 0.01 s (|ω| dt = 0.012), 1e5 steps: energy error max {worst:.2e}, |L| read back {l_error:.1e}, |q| - 1 = {:.1e}",
        q.norm() - 1.0
    );
    assert!(l_error < 1e-14);
    assert!((q.quaternion().norm() - 1.0).abs() < 1e-15);
    assert!(worst < ENERGY_BOUND, "{worst:e}");
    // Second order: half the step, a quarter of the error.
    let (half, _, _) = energy_error(w0, 0.005, 2 * steps);
    eprintln!("dt = 0.005 s: energy error max {half:.2e}, ratio {:.2}", worst / half);
    assert!((3.5..4.5).contains(&(worst / half)), "{}", worst / half);
    // And torque-free kicks leave l untouched, bit for bit.
    let (mut q2, mut l2) = (start(), l);
    for _ in 0..1000 {
        kick_rotate_kick(&mut q2, &mut l2, &Vec3::zeros(), &moments(), 0.01);
    }
    assert_eq!(l2, l);
}

/// Bound on the largest relative energy error of the free top above (dt = 0.01 s, body-frame
/// ω₀ = (0.3, 1, −0.5) rad/s, I = (1, 2, 3) kg m², 1e5 steps): measured 2.54e-7, and 6.36e-8
/// at dt = 0.005 s (ratio 4.00, second order); the bound is 4 times the measured value.
const ENERGY_BOUND: f64 = 1e-6;

#[test]
fn the_tennis_racket_flips_with_the_period_of_the_euler_top() {
    for (w0, dt) in [(vec3(0.01, 1.0, 0.01), 2e-3), (vec3(0.05, 1.0, 0.02), 5e-3), (vec3(0.2, 1.0, 0.0), 5e-3)] {
        let q0 = Quat::identity();
        let l = angular_momentum(&q0, &w0, &moments());
        let energy = rotational_energy(&q0, &l, &moments());
        let closed = euler_top_period(&moments(), energy, l.norm_squared());
        // Sign changes of the body-frame L along the intermediate axis, linearly interpolated.
        let mut q = q0;
        let mut prev = l.y;
        let mut crossings = Vec::new();
        let steps = (6.0 * closed / dt) as usize;
        for n in 1..=steps {
            q = free_rotation(&q, &l, &moments(), dt);
            let now = q.inverse_transform_vector(&l).y;
            if (now < 0.0) != (prev < 0.0) {
                crossings.push(dt * (n as f64 - 1.0 + prev / (prev - now)));
            }
            prev = now;
        }
        assert!(crossings.len() >= 8, "{} flips", crossings.len());
        let (n, first, last) = (crossings.len() - 1, crossings[0], crossings[crossings.len() - 1]);
        let measured = 2.0 * (last - first) / n as f64;
        let error = (measured - closed) / closed;
        eprintln!(
            "flip: ω0 = {w0:?}, dt = {dt}: period {measured:.5} s against {closed:.5} s ({error:+.1e}), {} flips",
            crossings.len()
        );
        // Measured: 1.8e-7, 1.1e-6 and 9.0e-7 at these steps (the brief's tolerance was 1 %).
        assert!(error.abs() < 1e-4, "{error:e}");
    }
}

#[test]
fn a_spin_about_a_principal_axis_is_steady() {
    let q0 = start();
    for k in 0..3 {
        let wb = Vec3::ith(k, 1.7);
        let l = angular_momentum(&q0, &(q0 * wb), &moments());
        let mut q = q0;
        let (dt, steps) = (1e-3, 10_000);
        for _ in 0..steps {
            q = free_rotation(&q, &l, &moments(), dt);
        }
        let exact = q0 * Quat::from_scaled_axis(wb * (dt * steps as f64));
        assert!(angle(&q, &exact) < 1e-11, "axis {k}: {:e}", angle(&q, &exact));
        assert!((angular_velocity(&q, &l, &moments()) - q0 * wb).norm() < 1e-12);
    }
}

#[test]
fn a_sphere_turns_exactly_at_constant_angular_velocity() {
    let moments = Vec3::repeat(2.5);
    let q0 = start();
    let w = vec3(0.4, -1.2, 2.0);
    let l = angular_momentum(&q0, &w, &moments);
    let mut q = q0;
    let (dt, steps) = (1e-3, 10_000);
    for _ in 0..steps {
        q = free_rotation(&q, &l, &moments, dt);
        assert!((angular_velocity(&q, &l, &moments) - w).norm() < 1e-13);
    }
    let exact = Quat::from_scaled_axis(w * (dt * steps as f64)) * q0;
    assert!(angle(&q, &exact) < 1e-11, "{:e}", angle(&q, &exact));
    // A constant torque: l grows linearly.
    let (mut q, mut l) = (q0, Vec3::zeros());
    let tau = vec3(0.0, 1.0, 0.0);
    for _ in 0..1000 {
        kick_rotate_kick(&mut q, &mut l, &tau, &moments, dt);
    }
    assert!((l - tau).norm() < 1e-13);
    // Turned by ∫ ω dt = τ t² / 2I about y.
    assert!((angle(&q, &q0) - 0.5 / 2.5).abs() < 1e-12);
}

#[test]
fn a_step_back_undoes_a_step() {
    let q0 = start();
    let l = angular_momentum(&q0, &vec3(3.0, -1.0, 2.0), &moments());
    let there = free_rotation(&q0, &l, &moments(), 0.05);
    let back = free_rotation(&there, &l, &moments(), -0.05);
    assert!(angle(&back, &q0) < 1e-15, "{:e}", angle(&back, &q0));
    assert!(angle(&there, &q0) > 0.1);
}

#[test]
fn the_short_series_is_sin_cos_to_round_off() {
    let mut worst = 0.0f64;
    // Both series: to 0.1 by 1e-4, and to 1e-3 (the short one) by 1e-6.
    let wide = (-1000..=1000).map(|k| k as f64 * 1e-4 + 1.234e-7);
    let narrow = (-1000..=1000).map(|k| k as f64 * 1e-6 + 1.234e-10);
    for x in wide.chain(narrow) {
        let ((s, c), (s0, c0)) = (super::sin_cos(x), x.sin_cos());
        worst = worst.max(((s - s0) / s0).abs()).max(((c - c0) / c0).abs());
    }
    assert!(worst <= 4.0 * f64::EPSILON, "{worst:e}");
    assert_eq!(super::sin_cos(0.5), 0.5f64.sin_cos());
}

#[test]
fn the_bodies_together_turn_bitwise_as_one_by_one() {
    use rand::{RngExt, SeedableRng};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
    // 23 bodies: five whole groups of four and a remainder; one sphere-like body in the
    // second group; fast spins (a sub-step's angle beyond the short series' 0.1) in the third.
    let n = 23;
    let mut q: Vec<Quat> = (0..n)
        .map(|_| {
            Quat::from_scaled_axis(vec3(
                rng.random_range(-3.0..3.0),
                rng.random_range(-3.0..3.0),
                rng.random_range(-3.0..3.0),
            ))
        })
        .collect();
    let mut m: Vec<Vec3> = (0..n)
        .map(|_| vec3(rng.random_range(1.0..3.0), rng.random_range(1.0..3.0), rng.random_range(1.0..3.0)))
        .collect();
    m[5] = vec3(2.0, 2.0, 2.0);
    let mut l: Vec<Vec3> = (0..n)
        .map(|_| vec3(rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0)))
        .collect();
    for l in &mut l[8..12] {
        *l *= 1e4;
    }
    m[9].z = 1e-3;
    let dt = 1e-3;
    let one_by_one: Vec<Quat> = (0..n).map(|b| free_rotation(&q[b], &l[b], &m[b], dt)).collect();
    free_rotations(&mut q, &l, &m, dt);
    for b in 0..n {
        assert_eq!(q[b].coords.map(f64::to_bits), one_by_one[b].coords.map(f64::to_bits), "body {b}");
    }
    // The fast ones did leave the short series.
    assert!(l[9].norm() * dt / m[9].z > 0.2);
    let mut none: Vec<Quat> = Vec::new();
    free_rotations(&mut none, &[], &[], dt);
}
