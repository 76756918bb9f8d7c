//! The builder's rules for speeds and the time step: what `build` checks, and what a restore
//! or a speed change checks again.

use crate::contact::{CollisionScale, ContactLaw};
use crate::error::{Error, Result};
use crate::geometry::Geometry;
use crate::particles::Particles;

/// Largest axial distance a particle may cover in one time step in a periodic geometry, as
/// a fraction of the period: [`SimulationBuilder::build`](crate::simulation::SimulationBuilder::build) refuses a fill speed bound or an
/// explicit particle's axial velocity above `MAX_AXIAL_STEP_FRACTION × period / dt` (1520 m/s
/// for the Table 1 drum at dt = 1e-5 s), and a restore refuses a checkpoint with such a
/// velocity. (Scene files are stricter: at most `scene::MAX_STEP_FRACTION` × the smallest
/// diameter per step, in any direction.)
pub const MAX_AXIAL_STEP_FRACTION: f64 = 0.1;

/// A periodic geometry's period and the largest axial speed a particle may have in it at time
/// step `dt` ([`MAX_AXIAL_STEP_FRACTION`] × period / dt), m and m/s; `None` without a period.
/// The builder and the restore check both use it.
pub(crate) fn axial_speed_limit<G: Geometry>(geometry: &G, dt: f64) -> Option<(f64, f64)> {
    geometry.period().map(|l| (l, MAX_AXIAL_STEP_FRACTION * l / dt))
}

/// Largest distance a rotating container's rim may move in one time step, as a fraction of
/// the smallest particle diameter (the same bound as scene files' `MAX_STEP_FRACTION`):
/// [`SimulationBuilder::build`](crate::simulation::SimulationBuilder::build) and [`Simulation::set_drum_speed`](crate::simulation::Simulation::set_drum_speed) refuse an angular
/// velocity above `MAX_RIM_STEP_FRACTION × d_min / (R dt)` (570 rad/s, 5 400 rpm, for the
/// Table 1 drum at dt = 1e-5 s), unless the time-step check is off
/// ([`SimulationBuilder::allow_large_dt`](crate::simulation::SimulationBuilder::allow_large_dt)). A faster shell pushes particles through each
/// other between two force evaluations.
pub const MAX_RIM_STEP_FRACTION: f64 = 0.1;

/// Refuses an angular velocity `omega` (rad/s) whose rim, at the largest |x| or |y| of the
/// geometry's bounds (a drum's radius), moves more than [`MAX_RIM_STEP_FRACTION`] × the
/// smallest diameter (twice the least of `radii`) in one step of `dt`. A geometry without
/// bounds is not checked.
pub(crate) fn check_rim_speed<G: Geometry>(geometry: &G, omega: f64, dt: f64, radii: &[f64]) -> Result<()> {
    let Some(b) = geometry.bounds() else { return Ok(()) };
    let r_min = radii.iter().copied().fold(f64::INFINITY, f64::min);
    let reach = [b.min.x, b.max.x, b.min.y, b.max.y].iter().fold(0.0_f64, |a, v| a.max(v.abs()));
    if reach <= 0.0 || r_min <= 0.0 {
        return Ok(());
    }
    let limit = MAX_RIM_STEP_FRACTION * 2.0 * r_min / (reach * dt);
    if omega.abs() > limit {
        return Err(Error::OutOfLimit {
            name: "drum angular velocity (rad/s)",
            value: omega,
            range: format!(
                "[-{limit:.3e}, {limit:.3e}] rad/s (±{:.3e} rpm): a rim {reach} m from the axis may move at most \
                 {MAX_RIM_STEP_FRACTION} × the smallest particle diameter ({} m) per step of dt = {dt} s; lower the \
                 speed or dt, or call allow_large_dt()",
                limit * 60.0 / (2.0 * std::f64::consts::PI),
                2.0 * r_min
            ),
        });
    }
    Ok(())
}

/// The allowed range of an axial speed from `low` up to `limit` (m/s) in a cell of period
/// `l` (m) at time step `dt` (s), as errors print it.
pub(crate) fn axial_speed_range(low: &str, l: f64, limit: f64, dt: f64) -> String {
    format!(
        "[{low}, {limit:.3e}] m/s ({MAX_AXIAL_STEP_FRACTION} × period {l} m / dt {dt} s): a faster particle could \
         cross the periodic cell in one step"
    )
}

/// The builder's rule for the time step (`None` in a simulation built with
/// `allow_large_dt`), kept so that a restore that brings other particles checks them too.
#[derive(Debug, Clone, Copy)]
pub(crate) struct TimeStepRule {
    pub(crate) steps_per_collision: u32,
    pub(crate) impact_speed: f64,
}

impl TimeStepRule {
    /// dt against the shortest collision of a particle against its twin and against a
    /// wall, at the impact speed. Not only the lightest particle: under Hertz t_col ∝
    /// (m*² / R*)^(1/5), so with densities that differ a heavier, larger sphere can have the
    /// shorter collision. Of each species, four particles are evaluated: the lightest (the
    /// linear law's shortest), the least m²/r (Hertz's), the smallest and the largest (so
    /// that a polydisperse bed of a million sizes costs four evaluations per species, not a
    /// million; a law whose collision time is not monotone in mass or radius is checked at
    /// these only). A collision time that is NaN or ≤ 0 (a user law's on a bad parameter) is
    /// refused rather than taken as no limit.
    pub(crate) fn check<L: ContactLaw, W: ContactLaw>(
        &self,
        law: &L,
        wall_law: &W,
        particles: &Particles,
        dt: f64,
    ) -> Result<()> {
        let v = self.impact_speed;
        let (m, r) = (&particles.masses, &particles.radii);
        // Per species: the index of least m, least m²/r, least r, greatest r.
        let mut picks: std::collections::BTreeMap<u16, [usize; 4]> = std::collections::BTreeMap::new();
        for i in 0..particles.len() {
            let p = picks.entry(particles.species[i]).or_insert([i; 4]);
            let hertz = |k: usize| m[k] * m[k] / r[k];
            if m[i] < m[p[0]] {
                p[0] = i;
            }
            if hertz(i) < hertz(p[1]) {
                p[1] = i;
            }
            if r[i] < r[p[2]] {
                p[2] = i;
            }
            if r[i] > r[p[3]] {
                p[3] = i;
            }
        }
        let mut kinds: Vec<usize> = picks.values().flatten().copied().collect();
        kinds.sort_unstable();
        kinds.dedup();
        let t_col = kinds
            .iter()
            .flat_map(|&i| {
                [
                    law.collision_time(&CollisionScale::new(0.5 * m[i], 0.5 * r[i], v)),
                    wall_law.collision_time(&CollisionScale::new(m[i], r[i], v).against_wall()),
                ]
            })
            .fold(f64::INFINITY, |a, t| if t.is_nan() || a.is_nan() { f64::NAN } else { a.min(t) });
        if t_col.is_nan() || t_col <= 0.0 {
            return Err(Error::NotPositive { name: "the contact law's collision time (s)", value: t_col });
        }
        let limit = t_col / self.steps_per_collision as f64;
        if dt > limit {
            return Err(Error::TimeStepTooLarge { dt, limit, t_col, steps_per_collision: self.steps_per_collision });
        }
        Ok(())
    }
}
