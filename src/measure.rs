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
