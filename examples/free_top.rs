//! Rigid rotation, speed against error: the splitting of `drumdem::rigid::free_rotation`
//! (Dullweber, Leimkuhler and McLachlan 1997) against classical RK4 on the quaternion and
//! the body-frame Euler equations, on a free asymmetric top.
//!
//! ```text
//! cargo run --release --example free_top -- [--steps N] [--dt 0.001,0.01,0.05]
//! ```
//! I = (1, 2, 3) kg m², two starts (body-frame ω₀ = (0.3, 1, −0.5) rad/s, a generic top,
//! and (0.01, 1, 0.01) rad/s, near the unstable intermediate axis), `--steps` steps (default
//! 100 000) at each `--dt` (s). For each: the largest and the final relative energy error,
//! the relative error of the space-frame angular momentum read back from the state, the
//! orientation's error at the end against RK4 at a tenth of the step (rad), and the cost per
//! step (ns, the fastest of 3 runs). The table is `docs/speed-vs-error.md`'s "Rigid
//! rotation: splitting against RK4".

#[allow(dead_code)]
#[path = "common/cli.rs"]
mod cli;

use std::hint::black_box;
use std::time::Instant;

use drumdem::math::{Quat, Vec3, vec3};
use drumdem::rigid::{angular_momentum, angular_velocity, free_rotation, rotational_energy};
use nalgebra::Quaternion;

/// One RK4 step of q̇ = ½ q ω_b, L̇_b = L_b × ω_b (ω_b = L_b / I), q renormalised after it.
fn rk4(q: &Quat, lb: &Vec3, moments: &Vec3, dt: f64) -> (Quat, Vec3) {
    let f = |q: &Quaternion<f64>, lb: &Vec3| {
        let w = lb.component_div(moments);
        (q * Quaternion::from_parts(0.0, w) * 0.5, lb.cross(&w))
    };
    let q0 = q.into_inner();
    let (k1q, k1l) = f(&q0, lb);
    let (k2q, k2l) = f(&(q0 + k1q * (dt / 2.0)), &(lb + k1l * (dt / 2.0)));
    let (k3q, k3l) = f(&(q0 + k2q * (dt / 2.0)), &(lb + k2l * (dt / 2.0)));
    let (k4q, k4l) = f(&(q0 + k3q * dt), &(lb + k3l * dt));
    let q1 = q0 + (k1q + k2q * 2.0 + k3q * 2.0 + k4q) * (dt / 6.0);
    (Quat::new_normalize(q1), lb + (k1l + k2l * 2.0 + k3l * 2.0 + k4l) * (dt / 6.0))
}

/// The angle between two orientations, rad (accurate near 0).
fn angle(a: &Quat, b: &Quat) -> f64 {
    let r = (a.inverse() * b).into_inner();
    2.0 * r.imag().norm().atan2(r.w.abs())
}

struct Row {
    worst: f64,
    last: f64,
    l_error: f64,
    q: Quat,
    ns: f64,
}

/// `steps` steps of `dt` of one scheme from (q0, l), 3 times, the fastest timed.
fn run(splitting: bool, q0: &Quat, l: &Vec3, moments: &Vec3, dt: f64, steps: usize) -> Row {
    let e0 = rotational_energy(q0, l, moments);
    let mut best = f64::INFINITY;
    let mut out = None;
    for _ in 0..3 {
        let (mut q, mut lb) = (*q0, q0.inverse_transform_vector(l));
        let (mut worst, mut energy) = (0.0f64, e0);
        let start = Instant::now();
        for _ in 0..steps {
            if splitting {
                q = free_rotation(black_box(&q), black_box(l), moments, dt);
                energy = rotational_energy(&q, l, moments);
            } else {
                (q, lb) = rk4(black_box(&q), black_box(&lb), moments, dt);
                energy = rotational_energy(&q, &(q * lb), moments);
            }
            worst = worst.max(((energy - e0) / e0).abs());
        }
        best = best.min(start.elapsed().as_secs_f64());
        // The space-frame L the state gives back: for the splitting, from q and ω.
        let back = if splitting { angular_momentum(&q, &angular_velocity(&q, l, moments), moments) } else { q * lb };
        out = Some((worst, (energy - e0) / e0, (back - l).norm() / l.norm(), q));
    }
    // The timed loop includes the energy read-out; a bare step costs less of both alike.
    let (worst, last, l_error, q) = out.expect("three runs");
    Row { worst, last, l_error, q, ns: best / steps as f64 * 1e9 }
}

fn main() {
    if let Err(e) = main_() {
        eprintln!("error: {e}");
        std::process::exit(1);
    }
}

fn main_() -> Result<(), String> {
    let (mut steps, mut dts) = (100_000usize, vec![0.001, 0.01, 0.05]);
    let mut it = std::env::args().skip(1);
    while let Some(a) = it.next() {
        let mut v = || it.next().ok_or(format!("{a} needs a value"));
        match a.as_str() {
            "--steps" => steps = cli::whole("--steps", &v()?)?,
            "--dt" => dts = v()?.split(',').map(|x| cli::number("--dt", x)).collect::<Result<_, _>>()?,
            "-h" | "--help" => cli::help(
                "A free asymmetric top: the splitting of drumdem::rigid against RK4 (energy drift, |L|, orientation error, ns per step).",
                "free_top [--steps N] [--dt LIST]",
                &[
                    ("--steps N", "steps at each time step (default 100000)"),
                    ("--dt LIST", "time steps, s, comma-separated (default 0.001,0.01,0.05)"),
                ],
            ),
            other => return Err(format!("unknown argument {other}")),
        }
    }
    if steps == 0 || steps > 100_000_000 {
        return Err(format!("--steps = {steps}: expected 1 to 1e8"));
    }
    if let Some(dt) = dts.iter().find(|d| !(d.is_finite() && **d > 0.0 && **d <= 1.0)) {
        return Err(format!("--dt = {dt}: expected numbers in (0, 1] s"));
    }
    let moments = vec3(1.0, 2.0, 3.0);
    let q0 = Quat::from_euler_angles(0.3, -1.1, 2.0);
    println!("I = (1, 2, 3) kg m², {steps} steps at each dt");
    println!(
        "| start ω₀ (body, rad/s) | dt (s) | scheme | max \\|ΔE\\|/E | final ΔE/E | \\|L\\| error | orientation error (rad) | ns/step |"
    );
    println!("|---|---|---|---|---|---|---|---|");
    for (name, w0) in
        [("generic (0.3, 1, −0.5)", vec3(0.3, 1.0, -0.5)), ("near axis 2 (0.01, 1, 0.01)", vec3(0.01, 1.0, 0.01))]
    {
        let l = angular_momentum(&q0, &(q0 * w0), &moments);
        for &dt in &dts {
            // The reference: RK4 at a tenth of the step (its error ~1e-4 of RK4's at dt).
            let (mut q, mut lb) = (q0, q0.inverse_transform_vector(&l));
            for _ in 0..steps * 10 {
                (q, lb) = rk4(&q, &lb, &moments, dt / 10.0);
            }
            for (scheme, splitting) in [("splitting", true), ("RK4", false)] {
                let r = run(splitting, &q0, &l, &moments, dt, steps);
                println!(
                    "| {name} | {dt} | {scheme} | {:.2e} | {:+.2e} | {:.1e} | {:.2e} | {:.1} |",
                    r.worst,
                    r.last,
                    r.l_error,
                    angle(&r.q, &q),
                    r.ns
                );
            }
        }
    }
    Ok(())
}
