//! The crate's one place for linear-algebra types.
//!
//! Every module uses these aliases, so a change of math crate stays in this file.
//! All quantities are SI: metres, seconds, kilograms, newtons.

/// A 3-vector of `f64` (positions in m, velocities in m/s, forces in N, …).
pub type Vec3 = nalgebra::Vector3<f64>;

/// Shorthand for `Vec3::new(x, y, z)`.
#[inline(always)]
pub fn vec3(x: f64, y: f64, z: f64) -> Vec3 {
    Vec3::new(x, y, z)
}

/// True when every component of `v` is finite (no NaN, no infinity).
#[inline(always)]
pub fn is_finite(v: &Vec3) -> bool {
    v.x.is_finite() && v.y.is_finite() && v.z.is_finite()
}
