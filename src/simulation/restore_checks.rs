//! The checks a restore makes of a checkpoint's values before anything is installed: the
//! clock, every particle's columns against the builder's limits, and every particle against
//! this simulation's walls.

use super::Simulation;
use crate::contact::ContactLaw;
use crate::error::{Error, Result};
use crate::geometry::Geometry;
use crate::integrator::Integrator;

impl<L: ContactLaw, G: Geometry, I: Integrator> Simulation<L, G, I> {
    /// The clock: a step count that can still advance, a finite time equal to `step · dt`
    /// (to rounding, `dt` the checkpoint's), a finite shell angle.
    pub(super) fn check_clock(&self, step: u64, time: f64, phase: f64, dt: f64) -> Result<()> {
        let clock = |field, value: f64, range: String| Error::CheckpointValue { id: None, field, value, range };
        if step >= super::MAX_STEPS {
            return Err(clock("step", step as f64, "[0, 2^53)".into()));
        }
        if !time.is_finite() {
            return Err(clock("time (s)", time, "finite numbers".into()));
        }
        let expect = step as f64 * dt;
        if (time - expect).abs() > 4.0 * f64::EPSILON * expect.abs() {
            return Err(clock("time (s)", time, format!("step · dt = {step} × {dt} s = {expect} s (to rounding)")));
        }
        if !phase.is_finite() {
            return Err(clock("shell angle (rad)", phase, "finite numbers".into()));
        }
        Ok(())
    }

    /// The container's saved angular velocity (rad/s, format 4): finite, one this geometry
    /// can turn at, and within the rim-speed rule of [`Self::set_drum_speed`] for the restored
    /// radii (unless built with `allow_large_dt`).
    pub(super) fn check_speed(&self, omega: f64, radii: &[f64]) -> Result<()> {
        let refuse = |range: String| Error::CheckpointValue {
            id: None,
            field: "drum angular velocity (rad/s)",
            value: omega,
            range,
        };
        if !omega.is_finite() {
            return Err(refuse("finite numbers".into()));
        }
        if omega == self.model.geometry.angular_velocity() {
            return Ok(());
        }
        if let Err(e) = self.model.geometry.clone().set_angular_velocity(omega) {
            return Err(refuse(format!("speeds this geometry turns at ({e})")));
        }
        if self.dt_rule.is_some()
            && let Err(e) = super::builder::check_rim_speed(&self.model.geometry, omega, self.dt, radii)
        {
            return Err(refuse(format!("speeds set_drum_speed accepts ({e})")));
        }
        Ok(())
    }

    /// Every particle's values, as strictly as the builder checks them.
    /// Every particle against this simulation's walls where the checkpoint's clock places
    /// them (lifters turned by the shell angle): an overlap beyond the overlap guard
    /// (`max_overlap_fraction` × the radius, what the first step would stop at) is refused
    /// naming the particle and the wall. A checkpoint of other walls (more lifters, taller
    /// ones, a narrower drum) is refused here, not blamed on the time step a step later.
    pub(super) fn check_wall_overlaps(&self, p: &crate::particles::Particles, time: f64, phase: f64) -> Result<()> {
        let clock = crate::geometry::WallClock::new(time, phase);
        let fraction = self.model.max_overlap_fraction;
        for i in 0..p.len() {
            let r = p.radii[i];
            let mut worst: Option<crate::geometry::WallContact> = None;
            self.model.geometry.wall_contacts(&p.positions[i], r, &clock, |c| {
                if c.overlap > fraction * r && worst.as_ref().is_none_or(|w| c.overlap > w.overlap) {
                    worst = Some(c);
                }
            });
            if let Some(c) = worst {
                let range = format!(
                    "[0, {}] m (the overlap guard: {} × its radius {} m) against {}: the checkpoint's particles do not \
                     fit this simulation's walls (another lifter count or height, a narrower drum?)",
                    crate::error::readable(fraction * r),
                    crate::error::readable(fraction),
                    crate::error::readable(r),
                    self.model.wall_name(c.wall)
                );
                return Err(Error::CheckpointValue {
                    id: Some(p.ids[i]),
                    field: "overlap with a wall (m)",
                    value: c.overlap,
                    range,
                });
            }
        }
        Ok(())
    }

    pub(super) fn check_particles(&self, p: &crate::particles::Particles) -> Result<()> {
        let n = p.len();
        let geometry = &self.model.geometry;
        let dt = self.dt;
        let axial_limit = super::builder::axial_speed_limit(geometry, dt);
        let mut seen = vec![false; n];
        for i in 0..n {
            let id = p.ids[i];
            let bad = |field, value: f64, range: String| Error::CheckpointValue { id: Some(id), field, value, range };
            if id as usize >= n || seen[id as usize] {
                let range = format!("ids 0 to {}, each once", n - 1);
                return Err(bad(if (id as usize) < n { "id (a duplicate)" } else { "id" }, id as f64, range));
            }
            seen[id as usize] = true;
            let (r, m) = (p.radii[i], p.masses[i]);
            if !(r.is_finite() && r > 0.0) {
                return Err(bad("radius (m)", r, "(0, inf) m".into()));
            }
            if !(m.is_finite() && m > 0.0) {
                return Err(bad("mass (kg)", m, "(0, inf) kg".into()));
            }
            let density = m / crate::particles::sphere_mass(1.0, r);
            if !(density > 0.0 && density <= crate::limits::MAX_DENSITY) {
                return Err(bad("density (kg/m³) = mass / volume", density, "(0, 1e6] kg/m³".into()));
            }
            let consistent = |inv: f64, of: f64| inv.is_finite() && inv > 0.0 && (inv * of - 1.0).abs() <= 1e-12;
            if !consistent(p.inv_masses[i], m) {
                return Err(bad("inverse mass (1/kg)", p.inv_masses[i], format!("1 / mass = {} 1/kg", 1.0 / m)));
            }
            let inertia = 0.4 * m * r * r;
            if !consistent(p.inv_inertias[i], inertia) {
                let range = format!("1 / (0.4 m r²) = {} 1/(kg m²)", 1.0 / inertia);
                return Err(bad("inverse moment of inertia (1/(kg m²))", p.inv_inertias[i], range));
            }
            for (field, v) in [
                ("position (m)", &p.positions[i]),
                ("velocity (m/s)", &p.velocities[i]),
                ("angular velocity (rad/s)", &p.angular_velocities[i]),
                ("force (N)", &p.forces[i]),
                ("torque (N m)", &p.torques[i]),
            ] {
                if let Some(c) = v.iter().copied().find(|c| !c.is_finite()) {
                    return Err(bad(field, c, "finite numbers".into()));
                }
            }
            let spin_dt = self.dt_rule.map(|_| dt);
            if let Some((field, value, range)) =
                super::limits::check_restored(p, i, dt, spin_dt, geometry.period().is_some())
            {
                return Err(bad(field, value, range));
            }
            let x = p.positions[i];
            if !geometry.contains(&x) {
                return Err(bad(
                    "position (m), x component",
                    x.x,
                    format!("inside the geometry (y = {}, z = {})", x.y, x.z),
                ));
            }
            if let Some((l, limit)) = axial_limit {
                if !(0.0..=l).contains(&x.z) {
                    return Err(bad("position z (m)", x.z, format!("[0, {l}] m (the periodic cell)")));
                }
                let vz = p.velocities[i].z;
                if vz.abs() > limit {
                    let range = super::builder::axial_speed_range(&format!("-{limit:.3e}"), l, limit, dt);
                    return Err(bad("axial velocity (m/s)", vz, range));
                }
            }
            if p.species[i] == crate::contact::Kinematics::WALL_SPECIES {
                return Err(bad("species", f64::from(p.species[i]), "[0, 65534]".into()));
            }
        }
        // The laws must cover every species in the file.
        let count = p.species.iter().map(|&s| usize::from(s) + 1).max().unwrap_or(1);
        self.model.law.check_species(count)?;
        self.model.wall_law.check_species(count)?;
        // The sizes and masses as the builder checks them: larger spheres than this
        // geometry was built for (a periodic cell under two cutoffs loses contacts across
        // the seam) or lighter ones than its time step allows.
        let r_max = p.radii.iter().copied().fold(0.0, f64::max);
        let unfit = |e: Error| Error::checkpoint(format!("its particles do not fit this simulation: {e}"));
        geometry.validate(r_max, 2.0 * r_max + self.contacts.neighbours.skin()).map_err(unfit)?;
        if let Some(rule) = &self.dt_rule {
            rule.check(&self.model.law, &self.model.wall_law, p, dt).map_err(unfit)?;
            // Smaller spheres than the build's lower the shell speed the time step allows.
            super::builder::check_rim_speed(geometry, geometry.angular_velocity(), dt, &p.radii).map_err(unfit)?;
        }
        Ok(())
    }
}
