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
/// towards the drum axis. With `fraction = 0.1` this is the speed of the flowing layer that
/// the paper quotes as "of order 0.1 m/s".
pub fn surface_speed(p: &Particles, fraction: f64) -> f64 {
    let c = p.center_of_mass();
    let e = Vec3::new(-c.x, -c.y, 0.0);
    let e = if e.norm() > 0.0 { e.normalize() } else { Vec3::new(0.0, 1.0, 0.0) };
    let mut h: Vec<(f64, f64)> = (0..p.len()).map(|i| (p.positions()[i].dot(&e), p.velocities()[i].norm())).collect();
    h.sort_by(|a, b| b.0.total_cmp(&a.0));
    let k = ((h.len() as f64 * fraction.clamp(0.0, 1.0)).round() as usize).clamp(1, h.len().max(1));
    h[..k.min(h.len())].iter().map(|x| x.1).sum::<f64>() / k as f64
}
