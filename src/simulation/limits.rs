//! Bounds on the state that the data-file reader ([`crate::io::read_lammps_data`]), the
//! builder and a restore accept, beyond finiteness: spins, forces, torques, periodic image
//! counts and counters. Each bound is far above anything a granular flow reaches and far
//! below where the arithmetic of a step overflows, so a value past it is a corrupt or
//! mistyped input, refused with the field and the range instead of a NaN some steps later.

use super::builder::MAX_RIM_STEP_FRACTION;

/// Largest surface speed of a particle's spin, |ω| r (m/s), that the data-file reader, the
/// builder and a restore accept: 1e4 m/s, about twice the speed of sound in steel
/// (5 900 m/s). A sphere's centripetal stress is about ρ (|ω| r)²: 2.5e11 Pa at this speed
/// for 2500 kg/m³ glass, a hundred times the strength of any solid, so no real particle
/// spins this fast (the Table 1 drum's fastest spin at 10 rpm is about 0.3 m/s at the
/// surface). For a 1.5 mm sphere the bound is |ω| ≤ 6.67e6 rad/s; ω = 1e308 rad/s in a data
/// file used to overflow a step's arithmetic.
pub const MAX_SPIN_SURFACE_SPEED: f64 = 1e4;

/// Largest angle (rad) a particle may turn in one time step, |ω| dt, that the builder and a
/// restore accept while the time-step check is on (it is off with
/// [`crate::SimulationBuilder::allow_large_dt`]): 0.2 rad, so that its surface moves at
/// most [`MAX_RIM_STEP_FRACTION`] × its diameter per step, the rule the drum's shell obeys
/// (2e4 rad/s, 1.9e5 rpm, at dt = 1e-5 s).
pub const MAX_SPIN_STEP_ANGLE: f64 = 2.0 * MAX_RIM_STEP_FRACTION;

/// Largest change of speed (m/s) that a stored force may give its particle in one step,
/// |F| dt / m, and of surface speed that a stored torque may give, |τ| dt r / I, that a
/// restore accepts: [`MAX_SPIN_SURFACE_SPEED`]. A contact at the overlap guard of the
/// Table 1 law gives about 20 m/s per step (k_n δ dt / m with δ = r/2), 500 times less.
pub const MAX_STEP_SPEED_CHANGE: f64 = MAX_SPIN_SURFACE_SPEED;

/// Largest periodic image count |image| that a restore accepts: 2^30 (1.07e9). The builder
/// starts every particle within 1e9 periods of the cell, and the count is an `i32`: a
/// restored state keeps at least 2^31 − 2^30 crossings of headroom (at the axial speed
/// limit of 0.1 period per step, 1e10 steps) before the wrap must refuse to count further.
pub const MAX_IMAGE_COUNT: i32 = 1 << 30;

pub use crate::limits::MAX_BUILDS;

/// The allowed range of a spin of a particle of radius `r` (m) at time step `dt` (s; `None`
/// when the time-step check is off), and the bound itself (rad/s).
pub(crate) fn spin_limit(r: f64, dt: Option<f64>) -> (f64, String) {
    let surface = MAX_SPIN_SURFACE_SPEED / r;
    match dt.map(|dt| MAX_SPIN_STEP_ANGLE / dt) {
        Some(step) if step < surface => (
            step,
            format!(
                "[-{step:.4e}, {step:.4e}] rad/s: a particle may turn at most {MAX_SPIN_STEP_ANGLE} rad per step of \
                 dt = {dt:.4e} s (its surface {MAX_RIM_STEP_FRACTION} × its diameter, the shell's rule); lower dt or \
                 call allow_large_dt()",
                dt = dt.unwrap_or(0.0)
            ),
        ),
        _ => (
            surface,
            format!(
                "[-{surface:.4e}, {surface:.4e}] rad/s: a surface speed |ω| r of at most {MAX_SPIN_SURFACE_SPEED:e} m/s \
                 for radius {r:.4e} m (twice the speed of sound in steel)"
            ),
        ),
    }
}

/// The first component of `w` (rad/s) beyond [`spin_limit`] for radius `r`, with the range.
pub(crate) fn check_spin(w: &crate::math::Vec3, r: f64, dt: Option<f64>) -> Option<(f64, String)> {
    let (limit, range) = spin_limit(r, dt);
    w.iter().copied().find(|c| c.abs() > limit).map(|c| (c, range))
}

/// A restored particle's spin, stored force and torque and image count against the bounds
/// above: the first one out of range as (field, value, allowed range). `dt` is the time
/// step (s), `spin_dt` the same when the time-step check is on, `periodic` whether the
/// geometry wraps (a geometry that does not never counts an image).
pub(crate) fn check_restored(
    p: &crate::particles::Particles,
    i: usize,
    dt: f64,
    spin_dt: Option<f64>,
    periodic: bool,
) -> Option<(&'static str, f64, String)> {
    let r = p.radii[i];
    if let Some((value, range)) = check_spin(&p.angular_velocities[i], r, spin_dt) {
        return Some(("angular velocity (rad/s)", value, range));
    }
    let f = p.forces[i].norm();
    let f_max = MAX_STEP_SPEED_CHANGE / (dt * p.inv_masses[i]);
    if f > f_max {
        let range = format!(
            "[0, {f_max:.4e}] N: at most {MAX_STEP_SPEED_CHANGE:e} m/s of speed change in one step of dt = {dt:.4e} s \
             for mass {:.4e} kg",
            p.masses[i]
        );
        return Some(("force magnitude (N)", f, range));
    }
    let t = p.torques[i].norm();
    let t_max = MAX_STEP_SPEED_CHANGE / (dt * r * p.inv_inertias[i]);
    if t > t_max {
        let range = format!(
            "[0, {t_max:.4e}] N m: at most {MAX_STEP_SPEED_CHANGE:e} m/s of surface speed change in one step of \
             dt = {dt:.4e} s for radius {r:.4e} m"
        );
        return Some(("torque magnitude (N m)", t, range));
    }
    let image = p.images[i];
    if !periodic && image != 0 {
        return Some(("periodic image count", f64::from(image), "0 (the geometry is not periodic)".into()));
    }
    if image.unsigned_abs() > MAX_IMAGE_COUNT as u32 {
        let range = format!(
            "[-{MAX_IMAGE_COUNT}, {MAX_IMAGE_COUNT}] (2^30: headroom of 2^30 crossings before the i32 count overflows)"
        );
        return Some(("periodic image count", f64::from(image), range));
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_spin_bound_is_the_tighter_of_the_two() {
        // 1.5 mm: the surface bound is 6.67e6 rad/s; at dt = 1e-5 s the step bound 2e4 rad/s.
        let (step, text) = spin_limit(1.5e-3, Some(1e-5));
        assert!((step - 2e4).abs() < 1e-9 && text.contains("per step"), "{step} {text}");
        let (surface, text) = spin_limit(1.5e-3, None);
        assert!((surface - 1e4 / 1.5e-3).abs() < 1e-6 && text.contains("surface speed"), "{surface} {text}");
        assert!(check_spin(&crate::math::vec3(0.0, 1.9e4, 0.0), 1.5e-3, Some(1e-5)).is_none());
        assert_eq!(check_spin(&crate::math::vec3(0.0, -2.1e4, 0.0), 1.5e-3, Some(1e-5)).unwrap().0, -2.1e4);
    }
}
