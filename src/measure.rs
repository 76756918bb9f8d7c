//! Bulk read-outs of a drum's bed: kinetic energy, centre of mass, bed angle.

use crate::math::Vec3;
use crate::particles::Particles;

/// Angle of the bed's free surface to the horizontal, degrees, for gravity along −y.
///
/// A bed that fills a circular segment of the cross-section has its free surface
/// perpendicular to the line from the drum axis to the bed's centroid, so the surface angle
/// equals the angle between that line and the downward vertical:
/// θ = atan2(x_c, −y_c), with (x_c, y_c) the cross-sectional centre of mass. Positive when
/// the bed is lifted towards +x (a drum turning counter-clockwise seen from +z). A flat
/// settled bed gives 0.
pub fn bed_angle_degrees(p: &Particles) -> f64 {
    let c = p.center_of_mass();
    c.x.atan2(-c.y).to_degrees()
}

/// Mean axial displacement of all particles relative to `z0` (unwrapped, indexed like `p`), m.
pub fn mean_axial_displacement(p: &Particles, z0: &[f64]) -> f64 {
    let n = p.len().min(z0.len());
    if n == 0 {
        return 0.0;
    }
    (0..n).map(|i| p.unwrapped_z(i) - z0[i]).sum::<f64>() / n as f64
}

/// Largest speed of any particle, m/s.
pub fn max_speed(p: &Particles) -> f64 {
    p.velocities().iter().map(Vec3::norm).fold(0.0, f64::max)
}

/// Mean speed (m/s) of the free-surface layer: the `fraction` (0–1] of particles highest
/// along the surface normal, taken as the direction from the bed's cross-sectional centroid
/// towards the drum axis. With `fraction = 0.1` this is the mean speed of the flowing layer
/// (the paper quotes surface particles at "about 0.1 m/s"; see [`surface_layer_speeds`] for
/// the distribution).
pub fn surface_speed(p: &Particles, fraction: f64) -> f64 {
    let v = surface_layer_speeds(p, fraction);
    if v.is_empty() { 0.0 } else { v.iter().sum::<f64>() / v.len() as f64 }
}

/// Speeds (m/s) of the particles of the free-surface layer (as in [`surface_speed`]), in
/// ascending order: percentiles of the flowing layer's speed. Empty for no particles; at
/// least one particle otherwise.
pub fn surface_layer_speeds(p: &Particles, fraction: f64) -> Vec<f64> {
    if p.is_empty() {
        return Vec::new();
    }
    let c = p.center_of_mass();
    let e = Vec3::new(-c.x, -c.y, 0.0);
    let e = if e.norm() > 0.0 { e.normalize() } else { Vec3::new(0.0, 1.0, 0.0) };
    let mut h: Vec<(f64, f64)> = (0..p.len()).map(|i| (p.positions()[i].dot(&e), p.velocities()[i].norm())).collect();
    h.sort_by(|a, b| b.0.total_cmp(&a.0));
    let k = ((h.len() as f64 * fraction.clamp(0.0, 1.0)).round() as usize).clamp(1, h.len());
    let mut v: Vec<f64> = h[..k].iter().map(|x| x.1).collect();
    v.sort_by(f64::total_cmp);
    v
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::prelude::*;

    #[test]
    fn surface_layer_is_the_top_fraction_towards_the_axis() {
        // Ten spheres in a column below the axis, speed k * 0.01 m/s for the k-th from the
        // bottom: the top 20 % are the two highest, the two fastest.
        let ps = (0..10).map(|k| {
            ParticleInit::at_rest(vec3(0.0, -0.05 + 0.005 * k as f64, 0.0), 0.001).with_velocity(vec3(
                0.01 * (k + 1) as f64,
                0.0,
                0.0,
            ))
        });
        let sim =
            SimulationBuilder::new().add_particles(ps).gravity(Vec3::zeros()).dt(1e-6).threads(1).build().unwrap();
        let v = surface_layer_speeds(sim.particles(), 0.2);
        assert_eq!(v.len(), 2);
        assert!((v[0] - 0.09).abs() < 1e-12 && (v[1] - 0.10).abs() < 1e-12, "{v:?}");
        assert!((surface_speed(sim.particles(), 0.2) - 0.095).abs() < 1e-12);
        // A tiny fraction still takes one particle.
        assert_eq!(surface_layer_speeds(sim.particles(), 1e-6).len(), 1);
    }
}
