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

/// sin x and cos x: for |x| ≤ 0.1 (every step of a simulation that resolves the rotation)
/// by their Taylor series to x⁹ and x¹⁰, whose remainders (below 3e-19 and 3e-21) are under
/// the last bit, so that the result is that of `sin_cos` to round-off, about 4 times as fast
/// and the same on every platform; beyond, `sin_cos`.
#[inline(always)]
fn sin_cos(x: f64) -> (f64, f64) {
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

/// One exact rotation about body axis `k` by `l_b[k] / I_k · h` (`half_turn` = h / 2I_k): the orientation `w` (the
/// quaternion's x, y, z, w) turns by it (`w ← w · r`, r = (cos θ/2, sin θ/2 e_k)) and the
/// body-frame angular momentum by its inverse, so that the space frame's stays.
#[inline(always)]
fn about_axis(w: &mut [f64; 4], lb: &mut Vec3, k: usize, half_turn: f64) {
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
    let (f1, f2, f3) = (0.25 * dt / moments.x, 0.25 * dt / moments.y, 0.5 * dt / moments.z);
    about_axis(&mut w, &mut lb, 0, f1);
    about_axis(&mut w, &mut lb, 1, f2);
    about_axis(&mut w, &mut lb, 2, f3);
    about_axis(&mut w, &mut lb, 1, f2);
    about_axis(&mut w, &mut lb, 0, f1);
    Quat::new_normalize(Quaternion::new(w[3], w[0], w[1], w[2]))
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
