//! Probes for two design decisions (docs/performance.md, "Why the single-thread target is
//! out of reach"), each comparing the crate's way with the alternative on the same numbers.
//!
//!     cargo bench --bench probes
//!
//! **Layout.** Would positions, velocities and spins stored as coordinate arrays
//! (vectorised across particles) speed up the integrator update? Two standalone AB3 updates with the crate's arithmetic (`integrator::AdamsBashforth3`,
//! full order): `aos`, particle by particle over `Vec3` arrays and a per-particle history
//! ring, as the engine's fused pass runs it; `flat`, component by component over the same
//! numbers laid out as flat arrays, with the history as six separate arrays, which LLVM
//! vectorises across particles. Both produce the same bits. Run at 2 000 particles (the
//! data, 280 B per particle, stays in L2) and at the reference 11 220 (it does not).
//!
//! **Divider.** The contact kernel's square roots and divisions are correctly rounded
//! hardware operations. An estimate refined by Newton steps is faster only from a hardware
//! estimate (`vrsqrt14pd`), whose bits are not the same on every CPU; from an estimate that
//! every machine computes alike (the integer trick below) it needs four steps. `a / √b` both
//! ways over 4 096 lanes, vectorised.

use criterion::{Criterion, criterion_group, criterion_main};
use drumdem::math::{Vec3, vec3};
use std::hint::black_box;

#[inline(always)]
fn ab(f0: &Vec3, f1: &Vec3, f2: &Vec3) -> Vec3 {
    (f0 * 23.0 - f1 * 16.0 + f2 * 5.0) * (1.0 / 12.0)
}

#[inline(always)]
fn ab1(f0: f64, f1: f64, f2: f64) -> f64 {
    (f0 * 23.0 - f1 * 16.0 + f2 * 5.0) * (1.0 / 12.0)
}

/// The per-particle state of the probe, array of structures.
struct Aos {
    x: Vec<Vec3>,
    v: Vec<Vec3>,
    o: Vec<Vec3>,
    f: Vec<Vec3>,
    t: Vec<Vec3>,
    im: Vec<f64>,
    ii: Vec<f64>,
    h: Vec<[Vec3; 6]>,
}

/// The same numbers as flat coordinate arrays (x0, y0, z0, x1, ...).
struct Flat {
    x: Vec<f64>,
    v: Vec<f64>,
    o: Vec<f64>,
    f: Vec<f64>,
    t: Vec<f64>,
    im: Vec<f64>,
    ii: Vec<f64>,
    /// a, a, v, v, α, α: slot 0 of each pair holds n−1, slot 1 n−2.
    h: [Vec<f64>; 6],
}

fn state(n: usize) -> (Aos, Flat) {
    let s = |i: usize, k: f64| vec3(k * (1.0 + i as f64 * 1e-4), -0.5 * k, 0.25 * k);
    let a = Aos {
        x: (0..n).map(|i| s(i, 0.01)).collect(),
        v: (0..n).map(|i| s(i, 0.1)).collect(),
        o: (0..n).map(|i| s(i, 3.0)).collect(),
        f: (0..n).map(|i| s(i, 1e-3)).collect(),
        t: (0..n).map(|i| s(i, 1e-7)).collect(),
        im: vec![2.8e4; n],
        ii: vec![3.1e10; n],
        h: (0..n).map(|i| [s(i, 1.0), s(i, 0.9), s(i, 0.1), s(i, 0.09), s(i, 2.0), s(i, 1.9)]).collect(),
    };
    let flat = |v: &[Vec3]| v.iter().flat_map(|a| [a.x, a.y, a.z]).collect::<Vec<f64>>();
    let f = Flat {
        x: flat(&a.x),
        v: flat(&a.v),
        o: flat(&a.o),
        f: flat(&a.f),
        t: flat(&a.t),
        im: a.im.clone(),
        ii: a.ii.clone(),
        h: std::array::from_fn(|k| a.h.iter().flat_map(|h| [h[k].x, h[k].y, h[k].z]).collect()),
    };
    (a, f)
}

/// One AB3 update, particle by particle (n−1 in slot 0, n−2 in slot 1, overwritten).
fn update_aos(s: &mut Aos, dt: f64) -> bool {
    let n = s.x.len();
    let (v, o, f, t, im, ii, h) =
        (&mut s.v[..n], &mut s.o[..n], &s.f[..n], &s.t[..n], &s.im[..n], &s.ii[..n], &mut s.h[..n]);
    let mut finite = true;
    for (i, x) in s.x.iter_mut().enumerate() {
        let a = f[i] * im[i];
        let alpha = t[i] * ii[i];
        let h = &mut h[i];
        let dx = ab(&v[i], &h[2], &h[3]);
        let dv = ab(&a, &h[0], &h[1]);
        let dw = ab(&alpha, &h[4], &h[5]);
        (h[1], h[3], h[5]) = (a, v[i], alpha);
        *x += dx * dt;
        v[i] += dv * dt;
        o[i] += dw * dt;
        finite &= (((x.x + x.y + x.z) + (v[i].x + v[i].y + v[i].z) + (o[i].x + o[i].y + o[i].z)) * 0.0).is_finite();
    }
    finite
}

/// The same update, component by component in groups of 8 particles (24 components).
fn update_flat(s: &mut Flat, dt: f64) -> bool {
    let [a1, a2, v1, v2, w1, w2] = &mut s.h;
    let mut acc = [0.0f64; 24];
    let groups =
        s.x.chunks_exact_mut(24)
            .zip(s.v.chunks_exact_mut(24))
            .zip(s.o.chunks_exact_mut(24))
            .zip(s.f.chunks_exact(24).zip(s.t.chunks_exact(24)))
            .zip(s.im.chunks_exact(8).zip(s.ii.chunks_exact(8)))
            .zip(a1.chunks_exact(24).zip(a2.chunks_exact_mut(24)))
            .zip(v1.chunks_exact(24).zip(v2.chunks_exact_mut(24)))
            .zip(w1.chunks_exact(24).zip(w2.chunks_exact_mut(24)));
    for (((((((x, v), o), (f, t)), (im, ii)), (a1, a2)), (v1, v2)), (w1, w2)) in groups {
        let im3: [f64; 24] = std::array::from_fn(|k| im[k / 3]);
        let ii3: [f64; 24] = std::array::from_fn(|k| ii[k / 3]);
        for k in 0..24 {
            let a = f[k] * im3[k];
            let alpha = t[k] * ii3[k];
            let dx = ab1(v[k], v1[k], v2[k]);
            let dv = ab1(a, a1[k], a2[k]);
            let dw = ab1(alpha, w1[k], w2[k]);
            (a2[k], v2[k], w2[k]) = (a, v[k], alpha);
            x[k] += dx * dt;
            v[k] += dv * dt;
            o[k] += dw * dt;
            acc[k] += (x[k] + v[k] + o[k]) * 0.0;
        }
    }
    acc.iter().sum::<f64>().is_finite()
}

fn layout(c: &mut Criterion) {
    // Same bits from both layouts, checked once before timing.
    let (mut a, mut f) = state(64);
    assert!(update_aos(&mut a, 1e-5) && update_flat(&mut f, 1e-5));
    let same =
        |u: &[Vec3], w: &[f64]| u.iter().flat_map(|a| [a.x, a.y, a.z]).zip(w).all(|(p, q)| p.to_bits() == q.to_bits());
    assert!(same(&a.x, &f.x) && same(&a.v, &f.v) && same(&a.o, &f.o), "the two layouts agree bit for bit");
    for n in [2_000, 11_220] {
        let n = n / 8 * 8;
        let (mut a, mut f) = state(n);
        // A tiny dt keeps the numbers bounded over millions of repetitions.
        c.bench_function(&format!("layout/ab3_aos_{n}"), |b| b.iter(|| update_aos(black_box(&mut a), 1e-12)));
        c.bench_function(&format!("layout/ab3_flat_{n}"), |b| b.iter(|| update_flat(black_box(&mut f), 1e-12)));
    }
}

/// a / √b, correctly rounded operations (what the kernel does).
fn quotient_hw(a: &[f64], b: &[f64], out: &mut [f64]) {
    for ((o, &a), &b) in out.iter_mut().zip(a).zip(b) {
        *o = a / b.sqrt();
    }
}

/// a / √b as a · rsqrt(b): the integer estimate (relative error ≤ 3.4 %) and four Newton
/// steps of plain multiplies and subtractions, the same bits on every x86-64 CPU.
fn quotient_newton(a: &[f64], b: &[f64], out: &mut [f64]) {
    for ((o, &a), &b) in out.iter_mut().zip(a).zip(b) {
        let mut y = f64::from_bits(0x5fe6_eb50_c7b5_37a9 - (b.to_bits() >> 1));
        let h = 0.5 * b;
        for _ in 0..4 {
            y = y * (1.5 - h * y * y);
        }
        *o = a * y;
    }
}

fn divider(c: &mut Criterion) {
    let n = 4096;
    let a: Vec<f64> = (0..n).map(|i| 1e-3 * (1.0 + (i % 97) as f64 * 0.01)).collect();
    let b: Vec<f64> = (0..n).map(|i| 1e-10 * (1.0 + (i % 89) as f64 * 0.37)).collect();
    let (mut o1, mut o2) = (vec![0.0; n], vec![0.0; n]);
    quotient_hw(&a, &b, &mut o1);
    quotient_newton(&a, &b, &mut o2);
    let worst = o1.iter().zip(&o2).map(|(p, q)| ((p - q) / p).abs()).fold(0.0, f64::max);
    assert!(worst < 1e-15, "the Newton quotient is within a few ulps ({worst:e})");
    c.bench_function("divider/quotient_hw_4096", |bch| bch.iter(|| quotient_hw(black_box(&a), black_box(&b), &mut o1)));
    c.bench_function("divider/quotient_newton_4096", |bch| {
        bch.iter(|| quotient_newton(black_box(&a), black_box(&b), &mut o2))
    });
}

criterion_group!(benches, layout, divider);
criterion_main!(benches);
