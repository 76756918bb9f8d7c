//! Rotation of a rigid body (a clump, [`crate::particles::clump`]) from its principal moments
//! of inertia: free rotation at constant angular momentum, and the torque-driven step the
//! simulation will use.
//!
//! The state is the orientation `q`, a unit quaternion taking body-frame vectors to the space
//! frame ([`Quat`]: `q * v_body = v_space`), and the angular momentum `l` in the **space**
//! frame (kg m²/s), which a free rotation keeps constant. `moments` are the principal
//! moments (I₁, I₂, I₃) in kg m² about the body axes x, y, z, each a finite number > 0 (a
//! [`crate::particles::clump::ClumpTemplate`]'s are; other values give NaN or infinite
//! results, never a panic).
//!
//! The free rotation is the symmetric splitting of Dullweber, Leimkuhler and McLachlan
//! (J. Chem. Phys. 107, 5840, 1997; the scheme LAMMPS calls NO_SQUISH): the kinetic energy
//! is split as T = Σ L_bk² / 2I_k, and each part is an exact rotation about one body axis,
//! composed as R₁(h/2) R₂(h/2) R₃(h) R₂(h/2) R₁(h/2). It is symplectic and time-reversible,
//! keeps `l` exactly (it never changes it) and `q` unit, and its energy error stays bounded,
//! O(h²), over any number of steps. Measured against RK4 in `docs/speed-vs-error.md`
//! ("Rigid rotation: splitting against RK4", `examples/free_top.rs`).
//!
//! ```
//! use drumdem::math::{Quat, vec3};
//! use drumdem::rigid::{angular_momentum, free_rotation, rotational_energy};
//! let moments = vec3(1e-9, 2e-9, 3e-9); // kg m²
//! let q0 = Quat::identity();
//! let l = angular_momentum(&q0, &vec3(10.0, 0.1, 5.0), &moments); // from ω in rad/s
//! let mut q = q0;
//! for _ in 0..1000 {
//!     q = free_rotation(&q, &l, &moments, 1e-3);
//! }
//! let (e0, e1) = (rotational_energy(&q0, &l, &moments), rotational_energy(&q, &l, &moments));
//! assert!(((e1 - e0) / e0).abs() < 1e-3);
//! ```

use crate::math::{Quat, Quaternion, Vec3};

/// The half angle below which [`sin_cos`] takes its short series.
const SHORT: f64 = 1e-3;

/// sin x and cos x: for |x| ≤ 0.1 (every step of a simulation that resolves the rotation)
/// by their Taylor series, to x⁹ and x¹⁰ (remainders below 3e-19 and 3e-21) or, for
/// |x| ≤ [`SHORT`] (a step's sub-rotation below about 400 rad/s at dt = 1e-5 s), by
/// [`short_sin_cos`]: under the last bit either way, so that the result is that of `sin_cos`
/// to round-off, several times as fast and the same on every platform; beyond 0.1,
/// `sin_cos`.
#[inline(always)]
fn sin_cos(x: f64) -> (f64, f64) {
    if x.abs() <= SHORT {
        return short_sin_cos(x);
    }
    if x.abs() > 0.1 {
        return x.sin_cos();
    }
    let x2 = x * x;
    // Horner's form in x², by multiplications (a division is several times slower, and the
    // step's rotations are a chain of dependent operations).
    let s = x
        * (1.0 - x2 * (1.0 / 6.0) * (1.0 - x2 * (1.0 / 20.0) * (1.0 - x2 * (1.0 / 42.0) * (1.0 - x2 * (1.0 / 72.0)))));
    let c = 1.0
        - x2 * 0.5
            * (1.0
                - x2 * (1.0 / 12.0)
                    * (1.0 - x2 * (1.0 / 30.0) * (1.0 - x2 * (1.0 / 56.0) * (1.0 - x2 * (1.0 / 90.0)))));
    (s, c)
}

/// sin x and cos x for |x| ≤ [`SHORT`]: the series to x⁵ and x⁴, whose relative remainders
/// (below 2e-22 and 2e-21) are under the last bit.
#[inline(always)]
fn short_sin_cos(x: f64) -> (f64, f64) {
    let x2 = x * x;
    (x * (1.0 - x2 * (1.0 / 6.0) * (1.0 - x2 * (1.0 / 20.0))), 1.0 - x2 * 0.5 * (1.0 - x2 * (1.0 / 12.0)))
}

/// Whether every sub-rotation of a step at body-frame angular momentum of the norm of `l`
/// with the half turns `f` takes [`short_sin_cos`] in [`sin_cos`]: each sub-step's half
/// angle is L_bk f_k ≤ |L| max f (a rotation keeps |L_b|), with a margin for round-off.
#[inline(always)]
fn all_short(l: &Vec3, f: [f64; 3]) -> bool {
    let fmax = f[0].max(f[1]).max(f[2]);
    l.norm_squared() * (fmax * fmax) * (1.0 + 1e-9) <= SHORT * SHORT
}

/// One exact rotation about body axis `k` by `l_b[k] / I_k · h` (`half_turn` = h / 2I_k): the orientation `w` (the
/// quaternion's x, y, z, w) turns by it (`w ← w · r`, r = (cos θ/2, sin θ/2 e_k)) and the
/// body-frame angular momentum by its inverse, so that the space frame's stays.
#[inline(always)]
fn about_axis(w: &mut [f64; 4], lb: &mut Vec3, k: usize, half_turn: f64, sin_cos: impl Fn(f64) -> (f64, f64)) {
    let (sh, ch) = sin_cos(lb[k] * half_turn);
    // The full angle's sine and cosine from the half angle's.
    let (s, c) = (2.0 * sh * ch, 1.0 - 2.0 * sh * sh);
    let (i, j) = ((k + 1) % 3, (k + 2) % 3);
    let (x, y) = (lb[i], lb[j]);
    lb[i] = c * x + s * y;
    lb[j] = c * y - s * x;
    // (a₀, a) (ch, sh e_k) = (a₀ ch − sh a_k, a₀ sh e_k + ch a + sh a × e_k).
    let (a0, ak, ai, aj) = (w[3], w[k], w[i], w[j]);
    w[3] = a0 * ch - sh * ak;
    w[k] = a0 * sh + ch * ak;
    w[i] = ch * ai + sh * aj;
    w[j] = ch * aj - sh * ai;
}

/// The orientation after a free rotation of `dt` (s) from `q` at the constant space-frame
/// angular momentum `l` (kg m²/s), for the principal `moments` (kg m²): the symmetric
/// splitting R₁(dt/2) R₂(dt/2) R₃(dt) R₂(dt/2) R₁(dt/2), each R_k an exact rotation about body
/// axis k by L_bk / I_k · h (Dullweber, Leimkuhler and McLachlan 1997). A sphere (three
/// equal moments) turns exactly, by ω dt about ω = l / I. Reversible: a step of `-dt` undoes
/// a step of `dt` to round-off.
///
/// ```
/// use drumdem::math::{Quat, vec3};
/// let q = drumdem::rigid::free_rotation(&Quat::identity(), &vec3(0.0, 0.0, 2.0), &vec3(1.0, 1.0, 1.0), 0.5);
/// assert!((q.angle() - 1.0).abs() < 1e-15); // ω = 2 rad/s for 0.5 s
/// ```
pub fn free_rotation(q: &Quat, l: &Vec3, moments: &Vec3, dt: f64) -> Quat {
    if moments.x == moments.y && moments.y == moments.z {
        return Quat::new_normalize((Quat::from_scaled_axis(l * (dt / moments.x)) * q).into_inner());
    }
    let mut lb = q.inverse_transform_vector(l);
    let q = q.quaternion();
    let mut w = [q.i, q.j, q.k, q.w];
    // Half the angle per unit L_bk of each sub-step, off the chain of dependent operations.
    let f = [0.25 * dt / moments.x, 0.25 * dt / moments.y, 0.5 * dt / moments.z];
    // The same sub-rotations, with the series each sub-step's angle takes: all the short
    // one (straight-line code) when the bound allows it, else chosen one by one.
    if all_short(l, f) {
        for k in [0, 1, 2, 1, 0] {
            about_axis(&mut w, &mut lb, k, f[k], short_sin_cos);
        }
    } else {
        for k in [0, 1, 2, 1, 0] {
            about_axis(&mut w, &mut lb, k, f[k], sin_cos);
        }
    }
    Quat::new_normalize(Quaternion::new(w[3], w[0], w[1], w[2]))
}

/// Bodies turned together by [`free_rotations`]: four independent chains of dependent
/// operations in flight at once (one body's rotation is a chain of about 150), each lane the
/// same operations in the same order as [`free_rotation`]'s, so the same bits.
const LANES: usize = 4;

/// [`about_axis`] with [`short_sin_cos`] for [`LANES`] bodies at once: lane `n` is
/// `about_axis(w[..][n], lb[..][n], k, half_turn[n], short_sin_cos)` to the bit.
#[inline(always)]
fn about_axis_lanes(w: &mut [[f64; LANES]; 4], lb: &mut [[f64; LANES]; 3], k: usize, half_turn: &[f64; LANES]) {
    let (i, j) = ((k + 1) % 3, (k + 2) % 3);
    let mut sh = [0.0; LANES];
    let mut ch = [0.0; LANES];
    for n in 0..LANES {
        (sh[n], ch[n]) = short_sin_cos(lb[k][n] * half_turn[n]);
    }
    for n in 0..LANES {
        let (sh, ch) = (sh[n], ch[n]);
        let (s, c) = (2.0 * sh * ch, 1.0 - 2.0 * sh * sh);
        let (x, y) = (lb[i][n], lb[j][n]);
        lb[i][n] = c * x + s * y;
        lb[j][n] = c * y - s * x;
        let (a0, ak, ai, aj) = (w[3][n], w[k][n], w[i][n], w[j][n]);
        w[3][n] = a0 * ch - sh * ak;
        w[k][n] = a0 * sh + ch * ak;
        w[i][n] = ch * ai + sh * aj;
        w[j][n] = ch * aj - sh * ai;
    }
}

/// [`free_rotation`] of every body over `dt` (s): `orientations[b]` turned at the constant
/// angular momentum `momenta[b]` (kg m²/s, space frame) with the principal moments
/// `moments[b]` (kg m²), bitwise what `free_rotation` gives body by body, about three times
/// as fast for many bodies (the bodies' rotations overlap in the processor).
///
/// ```
/// use drumdem::math::{Quat, vec3};
/// let l = vec![vec3(1e-9, 2e-9, 0.0); 5];
/// let moments = vec![vec3(1e-12, 2e-12, 3e-12); 5];
/// let mut q = vec![Quat::identity(); 5];
/// drumdem::rigid::free_rotations(&mut q, &l, &moments, 1e-5);
/// assert_eq!(q[4], drumdem::rigid::free_rotation(&Quat::identity(), &l[4], &moments[4], 1e-5));
/// ```
///
/// # Panics
/// If the three slices differ in length.
pub fn free_rotations(orientations: &mut [Quat], momenta: &[Vec3], moments: &[Vec3], dt: f64) {
    assert!(orientations.len() == momenta.len() && momenta.len() == moments.len(), "one momentum and moments per body");
    let mut q = orientations.chunks_exact_mut(LANES);
    let mut l = momenta.chunks_exact(LANES);
    let mut m = moments.chunks_exact(LANES);
    for ((q, l), m) in (&mut q).zip(&mut l).zip(&mut m) {
        let f: [[f64; 3]; LANES] = std::array::from_fn(|n| [0.25 * dt / m[n].x, 0.25 * dt / m[n].y, 0.5 * dt / m[n].z]);
        // Lanes together only on `free_rotation`'s straight path: no sphere, every
        // sub-rotation short.
        if m.iter().any(|m| m.x == m.y && m.y == m.z) || !(0..LANES).all(|n| all_short(&l[n], f[n])) {
            for ((q, l), m) in q.iter_mut().zip(l).zip(m) {
                *q = free_rotation(q, l, m, dt);
            }
            continue;
        }
        let mut lb = [[0.0; LANES]; 3];
        let mut w = [[0.0; LANES]; 4];
        for n in 0..LANES {
            let b = q[n].inverse_transform_vector(&l[n]);
            (lb[0][n], lb[1][n], lb[2][n]) = (b.x, b.y, b.z);
            let c = q[n].quaternion();
            (w[0][n], w[1][n], w[2][n], w[3][n]) = (c.i, c.j, c.k, c.w);
        }
        for k in [0, 1, 2, 1, 0] {
            about_axis_lanes(&mut w, &mut lb, k, &std::array::from_fn(|n| f[n][k]));
        }
        for (n, q) in q.iter_mut().enumerate() {
            *q = Quat::new_normalize(Quaternion::new(w[3][n], w[0][n], w[1][n], w[2][n]));
        }
    }
    for ((q, l), m) in q.into_remainder().iter_mut().zip(l.remainder()).zip(m.remainder()) {
        *q = free_rotation(q, l, m, dt);
    }
}

/// The angular velocity in the space frame, rad/s: R I⁻¹ Rᵀ `l`, with R the rotation of `q`,
/// `l` the space-frame angular momentum (kg m²/s) and `moments` the principal moments (kg m²).
///
/// ```
/// use drumdem::math::{Quat, vec3};
/// let w = drumdem::rigid::angular_velocity(&Quat::identity(), &vec3(2.0, 2.0, 3.0), &vec3(1.0, 2.0, 3.0));
/// assert_eq!(w, vec3(2.0, 1.0, 1.0));
/// ```
pub fn angular_velocity(q: &Quat, l: &Vec3, moments: &Vec3) -> Vec3 {
    q.transform_vector(&q.inverse_transform_vector(l).component_div(moments))
}

/// The rotational kinetic energy, J: Σ L_bk² / 2I_k with L_b = Rᵀ `l` the body-frame angular
/// momentum (kg m²/s) and `moments` the principal moments (kg m²).
///
/// ```
/// use drumdem::math::{Quat, vec3};
/// let e = drumdem::rigid::rotational_energy(&Quat::identity(), &vec3(2.0, 0.0, 3.0), &vec3(1.0, 2.0, 3.0));
/// assert_eq!(e, 2.0 + 1.5);
/// ```
pub fn rotational_energy(q: &Quat, l: &Vec3, moments: &Vec3) -> f64 {
    let lb = q.inverse_transform_vector(l);
    0.5 * (lb.x * lb.x / moments.x + lb.y * lb.y / moments.y + lb.z * lb.z / moments.z)
}

/// The space-frame angular momentum, kg m²/s, of a body at orientation `q` turning at the
/// space-frame angular velocity `omega` (rad/s): R I Rᵀ ω, `moments` in kg m².
///
/// ```
/// use drumdem::math::{Quat, vec3};
/// let l = drumdem::rigid::angular_momentum(&Quat::identity(), &vec3(2.0, 1.0, 1.0), &vec3(1.0, 2.0, 3.0));
/// assert_eq!(l, vec3(2.0, 2.0, 3.0));
/// ```
pub fn angular_momentum(q: &Quat, omega: &Vec3, moments: &Vec3) -> Vec3 {
    q.transform_vector(&q.inverse_transform_vector(omega).component_mul(moments))
}

/// One torque-driven step of `dt` (s), second order, as the simulation will use it: `l` +=
/// `torque` (N m, space frame) · dt/2; `q` = [`free_rotation`] over dt at that `l`; `l` +=
/// `torque` · dt/2 (the torque evaluated at the step's start for the first kick and, in a
/// simulation, at its end for the second).
///
/// ```
/// use drumdem::math::{Quat, vec3};
/// let (mut q, mut l) = (Quat::identity(), vec3(0.0, 0.0, 0.0));
/// drumdem::rigid::kick_rotate_kick(&mut q, &mut l, &vec3(0.0, 0.0, 1.0), &vec3(1.0, 2.0, 3.0), 0.1);
/// assert_eq!(l, vec3(0.0, 0.0, 0.1));
/// assert!((q.angle() - 0.05 * 0.1 / 3.0).abs() < 1e-12); // turned at l/I₃ after the first kick
/// ```
pub fn kick_rotate_kick(q: &mut Quat, l: &mut Vec3, torque: &Vec3, moments: &Vec3, dt: f64) {
    *l += torque * (0.5 * dt);
    *q = free_rotation(q, l, moments, dt);
    *l += torque * (0.5 * dt);
}

#[cfg(test)]
mod tests;
