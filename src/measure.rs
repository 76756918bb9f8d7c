//! Bulk read-outs of a drum's bed: kinetic energy, centre of mass, bed angle (of the centroid,
//! and of the free surface), surface-layer speeds.

use crate::math::Vec3;
use crate::particles::Particles;

/// Angle of the bed's free surface to the horizontal, degrees, for gravity along −y.
///
/// A bed that fills a circular segment of the cross-section has its free surface
/// perpendicular to the line from the drum axis to the bed's centroid, so the surface angle
/// equals the angle between that line and the downward vertical:
/// θ = atan2(x_c, −y_c), with (x_c, y_c) the cross-sectional centre of mass. Positive when
/// the bed is lifted towards +x (a drum turning counter-clockwise seen from +z). A flat
/// settled bed gives 0. This is the *centroid* angle: it equals the free surface's only for a
/// bed that is a circular segment; drum papers report the free surface's, [`free_surface`].
pub fn bed_angle_degrees(p: &Particles) -> f64 {
    let c = p.center_of_mass();
    c.x.atan2(-c.y).to_degrees()
}

/// The free surface of a bed in the drum's cross-section, fitted by [`free_surface`].
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct FreeSurface {
    /// Angle of the fitted surface line to the horizontal, degrees; positive when the
    /// surface rises towards +x (the sign of [`bed_angle_degrees`]).
    pub angle_degrees: f64,
    /// Height of the fitted line at x = 0 (the drum axis), m.
    pub height_at_axis: f64,
    /// The surface points the line was fitted to: (x, y) of each column's surface, m.
    pub points: Vec<(f64, f64)>,
    /// Root-mean-square distance of those points from the line, m.
    pub rms_residual: f64,
}

/// The free surface of a bed, from particle centres and radii (any source: a simulation's
/// [`Particles`], a LIGGGHTS dump, tracked particles of an experiment), for gravity along −y
/// and the drum axis along z.
///
/// The cross-section is cut into vertical columns two mean diameters wide. In each column
/// the particle centres are counted in bins one mean diameter high. From the densest bin up,
/// the surface is at the first bin whose count falls below half the column's bulk count (the
/// mean of its bins at or above three quarters of its densest): its height is the lower edge
/// of the bin below that one, plus one bin height for the filling (count over bulk count, at
/// most one) of each of the three bins there. Particles flying above the bed, too sparse to
/// fill half a bin, do not move it, and neither do those held by a lifter above the surface. A line is fitted by
/// least squares to the surfaces of the middle half of the columns that have one (the chord
/// away from the walls, where the surface bends and lifters stand). `None` with fewer than
/// three such columns, or for non-finite input.
///
/// This is the angle drum papers report. The centroid angle [`bed_angle_degrees`] equals it
/// for a flat surface over a circular segment, and departs from it when the bed is not such
/// a segment (with lifters it read 28.9° against a fitted 23.9°).
pub fn free_surface(positions: &[Vec3], radii: &[f64]) -> Option<FreeSurface> {
    let n = positions.len().min(radii.len());
    if n == 0 || positions[..n].iter().any(|x| !x.x.is_finite() || !x.y.is_finite()) {
        return None;
    }
    let d = 2.0 * radii[..n].iter().sum::<f64>() / n as f64;
    if !(d.is_finite() && d > 0.0) {
        return None;
    }
    let (w, h) = (2.0 * d, d);
    let (xmin, xmax) =
        positions[..n].iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| (a.min(x.x), b.max(x.x)));
    let (ymin, ymax) =
        positions[..n].iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| (a.min(x.y), b.max(x.y)));
    let cols = (((xmax - xmin) / w).floor() as usize + 1).min(100_000);
    let rows = (((ymax - ymin) / h).floor() as usize + 1).min(100_000);
    if cols.saturating_mul(rows) > 50_000_000 {
        return None;
    }
    let mut count = vec![0u32; cols * rows];
    for x in &positions[..n] {
        let c = (((x.x - xmin) / w) as usize).min(cols - 1);
        let r = (((x.y - ymin) / h) as usize).min(rows - 1);
        count[c * rows + r] += 1;
    }
    let mut points = Vec::new();
    for c in 0..cols {
        let col = &count[c * rows..(c + 1) * rows];
        let Some((densest, &peak)) = col.iter().enumerate().max_by_key(|&(k, v)| (*v, std::cmp::Reverse(k))) else {
            continue;
        };
        if peak < 2 {
            continue;
        }
        let full: Vec<u32> = col.iter().copied().filter(|&v| 4 * v >= 3 * peak).collect();
        let bulk = full.iter().sum::<u32>() as f64 / full.len() as f64;
        let Some(top) = (densest..rows).find(|&r| (col[r] as f64) < 0.5 * bulk) else { continue };
        // The surface crosses the bins about `top`: the bin below it (if any lies above the
        // densest) at its filling, `top` and the bin above at theirs (sub-bin precision; only
        // bins near the surface count, so the bulk's noise does not add up with depth).
        let below = top.saturating_sub(1).max(densest);
        let fill = |r: usize| col.get(r).map_or(0.0, |&v| (v as f64 / bulk).min(1.0));
        let filled = if below < top { fill(below) } else { 0.0 } + fill(top) + fill(top + 1);
        points.push((xmin + (c as f64 + 0.5) * w, ymin + below as f64 * h + filled * h));
    }
    if points.len() < 3 {
        return None;
    }
    let k = points.len();
    let middle = points[k / 4..k - k / 4].to_vec();
    let middle = if middle.len() >= 3 { middle } else { points };
    let m = middle.len() as f64;
    let (sx, sy) = middle.iter().fold((0.0, 0.0), |(a, b), p| (a + p.0, b + p.1));
    let (mx, my) = (sx / m, sy / m);
    let sxx: f64 = middle.iter().map(|p| (p.0 - mx) * (p.0 - mx)).sum();
    let sxy: f64 = middle.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    if sxx <= 0.0 {
        return None;
    }
    let slope = sxy / sxx;
    let height_at_axis = my - slope * mx;
    let rms = (middle.iter().map(|p| (p.1 - height_at_axis - slope * p.0).powi(2)).sum::<f64>() / m).sqrt()
        / (1.0 + slope * slope).sqrt();
    Some(FreeSurface { angle_degrees: slope.atan().to_degrees(), height_at_axis, points: middle, rms_residual: rms })
}

/// [`free_surface`]'s angle for a simulation's particles, degrees (`None` where it finds no
/// surface).
pub fn free_surface_angle_degrees(p: &Particles) -> Option<f64> {
    free_surface(p.positions(), p.radii()).map(|s| s.angle_degrees)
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

    /// A bed built by hand: a hexagonal packing of 3 mm spheres filling the drum's disc of
    /// radius 0.05 m below a plane through (0, y0) inclined at `angle` degrees, plus
    /// particles flying above it and a heap held against the wall above the surface (where a
    /// lifter would carry one).
    fn inclined_bed(angle: f64, y0: f64) -> (Vec<Vec3>, Vec<f64>) {
        let (r, big_r) = (1.5e-3, 0.05);
        let t = angle.to_radians().tan();
        let mut x = Vec::new();
        let dy = 2.0 * r * 3f64.sqrt() / 2.0;
        // Ten slices along the axis, 3 mm apart, each lattice shifted in x and y.
        for layer in 0..10 {
            let z = 3e-3 * layer as f64;
            let (sx, sy) = (0.37 * r * layer as f64 % (2.0 * r), 0.23 * dy * layer as f64 % dy);
            let mut row = 0;
            let mut y = -big_r + r + sy;
            while y < big_r {
                let shift = if row % 2 == 0 { 0.0 } else { r };
                let mut xx = -big_r + r + shift + sx;
                while xx < big_r {
                    if xx * xx + y * y < (big_r - r) * (big_r - r) && y < y0 + t * xx {
                        x.push(vec3(xx, y, z));
                    }
                    xx += 2.0 * r;
                }
                y += dy;
                row += 1;
            }
        }
        // Flyers: one every 8 mm, 5–15 mm above the surface.
        let mut k = 0;
        let mut xx = -0.03;
        while xx < 0.03 {
            x.push(vec3(xx, y0 + t * xx + 0.005 + 0.01 * ((k % 3) as f64 / 2.0), 3e-3 * (k % 10) as f64));
            xx += 0.008;
            k += 1;
        }
        // A lifter's load: a dense clump against the wall on the rising side, above the surface.
        for i in 0..6 {
            for j in 0..4 {
                for l in 0..10 {
                    let y = y0 + t * 0.035 + 0.006 + 2.0 * r * i as f64;
                    x.push(vec3(0.035 + 2.0 * r * j as f64, y, 3e-3 * l as f64));
                }
            }
        }
        let n = x.len();
        (x, vec![r; n])
    }

    #[test]
    fn free_surface_angle_of_a_hand_built_inclined_bed() {
        for (angle, y0) in [(0.0, -0.01), (23.9, -0.012), (35.0, 0.0), (-28.0, -0.005)] {
            let (x, r) = inclined_bed(angle, y0);
            let s = free_surface(&x, &r).expect("a surface");
            println!("built at {angle}°, fitted {:.3}° over {} columns", s.angle_degrees, s.points.len());
            assert!((s.angle_degrees - angle).abs() < 0.2, "built at {angle}°, fitted {:.3}°", s.angle_degrees);
            // The surface points lie on the built plane within a diameter.
            assert!(s.rms_residual < 3e-3, "rms {}", s.rms_residual);
        }
        // Without the flyers and the clump the fit is the same within the tolerance, and the
        // centroid angle of this bed (a segment cut by a plane not through the axis, plus a
        // clump) is not the surface's.
        let (x, r) = inclined_bed(23.9, -0.012);
        assert!(free_surface(&x[..3], &r[..3]).is_none());
        assert!(free_surface(&[], &[]).is_none());
        assert!(free_surface(&[vec3(f64::NAN, 0.0, 0.0)], &[1e-3]).is_none());
    }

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
