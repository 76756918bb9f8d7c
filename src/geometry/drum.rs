//! The horizontal drum: a rotating cylindrical shell with periodic or capped ends.

use super::{Aabb, Geometry, MinImage, SurfaceMesh, Wall, WallClock, WallContact, WallId};
use crate::error::{Error, Result, check_finite, check_positive};
use crate::math::{Vec3, vec3};

/// How the drum's ends are modelled: [`Periodic`] or [`Capped`].
pub trait Ends: Clone + Copy + Send + Sync + std::fmt::Debug + Default + 'static {
    /// True for periodic ends.
    const PERIODIC: bool;
    /// Name, for output.
    const NAME: &'static str;
}

/// Periodic ends: the axial coordinate wraps with period L and contacts across the seam use
/// the minimum image.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Periodic;
impl Ends for Periodic {
    const PERIODIC: bool = true;
    const NAME: &'static str = "periodic";
}

/// Capped ends: flat, frictionless plates at z = 0 and z = L (normal spring–dashpot only).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Capped;
impl Ends for Capped {
    const PERIODIC: bool = false;
    const NAME: &'static str = "capped";
}

/// A horizontal drum: shell of radius R (m) about the z axis, length L (m), turning at
/// Ω (rad/s, positive = counter-clockwise seen from +z), with ends `E`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Drum<E: Ends> {
    /// Shell radius R, m.
    pub radius: f64,
    /// Length L (or periodic cell length), m.
    pub length: f64,
    /// Angular velocity Ω about +z, rad/s.
    pub omega: f64,
    /// The ends.
    pub ends: E,
}

impl Drum<Periodic> {
    /// A periodic drum of radius `radius` (m), cell length `length` (m), turning at `omega`
    /// (rad/s).
    pub fn periodic(radius: f64, length: f64, omega: f64) -> Self {
        Drum { radius, length, omega, ends: Periodic }
    }
}

impl Drum<Capped> {
    /// A drum of radius `radius` (m) and length `length` (m) closed by frictionless plates,
    /// turning at `omega` (rad/s).
    pub fn capped(radius: f64, length: f64, omega: f64) -> Self {
        Drum { radius, length, omega, ends: Capped }
    }
}

/// Converts revolutions per minute to rad/s.
pub fn rpm(revolutions_per_minute: f64) -> f64 {
    revolutions_per_minute * std::f64::consts::TAU / 60.0
}

impl<E: Ends> Drum<E> {
    /// The shell, the drum's first wall (frictional, turning).
    pub const SHELL: WallId = WallId(0);
    /// The end plate at z = 0 (capped drums; frictionless).
    pub const PLATE_LOW: WallId = WallId(1);
    /// The end plate at z = L (capped drums; frictionless).
    pub const PLATE_HIGH: WallId = WallId(2);
    /// The paper's drum (Table 1): D = 100 mm, L = 152 mm, 10 rpm.
    pub fn table1() -> Self {
        Drum { radius: 0.05, length: 0.152, omega: rpm(10.0), ends: E::default() }
    }

    /// The same drum turning at `omega` (rad/s).
    pub fn with_omega(mut self, omega: f64) -> Self {
        self.omega = omega;
        self
    }

    /// Froude number Ω²R/g for gravity `g` (m/s²; infinite or NaN for `g` = 0).
    pub fn froude(&self, g: f64) -> f64 {
        self.omega * self.omega * self.radius / g
    }

    /// The end plates' contacts (capped drums; nothing for periodic ones), as walls `ids`
    /// (low, high): frictionless, fixed.
    #[inline(always)]
    pub(super) fn plate_contacts(&self, x: &Vec3, r: f64, ids: [WallId; 2], mut f: impl FnMut(WallContact)) {
        if !E::PERIODIC {
            let low = r - x.z;
            if low > 0.0 {
                f(WallContact {
                    wall: ids[0],
                    normal: vec3(0.0, 0.0, 1.0),
                    overlap: low,
                    wall_velocity: Vec3::zeros(),
                    frictional: false,
                    wall_angular_velocity: Vec3::zeros(),
                });
            }
            let high = x.z + r - self.length;
            if high > 0.0 {
                f(WallContact {
                    wall: ids[1],
                    normal: vec3(0.0, 0.0, -1.0),
                    overlap: high,
                    wall_velocity: Vec3::zeros(),
                    frictional: false,
                    wall_angular_velocity: Vec3::zeros(),
                });
            }
        }
    }
}

impl<E: Ends> Geometry for Drum<E> {
    fn period(&self) -> Option<f64> {
        if E::PERIODIC { Some(self.length) } else { None }
    }

    fn min_image_kind(&self) -> MinImage {
        if E::PERIODIC { MinImage::AxialPeriod(self.length) } else { MinImage::Identity }
    }

    #[inline(always)]
    fn min_image(&self, mut d: Vec3) -> Vec3 {
        if E::PERIODIC {
            let l = self.length;
            if d.z > 0.5 * l {
                d.z -= l;
            } else if d.z < -0.5 * l {
                d.z += l;
            }
        }
        d
    }

    #[inline(always)]
    fn wrap(&self, z: f64, image: &mut i32) -> f64 {
        if E::PERIODIC {
            match wrap_checked(self.length, z, *image) {
                Some((w, im)) => {
                    *image = im;
                    w
                }
                None => f64::NAN,
            }
        } else {
            z
        }
    }

    #[inline(always)]
    fn wall_contacts(&self, x: &Vec3, r: f64, _: &WallClock, mut f: impl FnMut(WallContact)) {
        let rho2 = x.x * x.x + x.y * x.y;
        let reach = self.radius - r;
        if rho2 > reach * reach || reach <= 0.0 {
            let rho = rho2.sqrt();
            let overlap = rho + r - self.radius;
            if overlap > 0.0 {
                // Unit radial vector; a particle on the axis cannot touch the shell of a
                // validated drum, but keep the result finite anyway.
                let (ex, ey) = if rho > 0.0 { (x.x / rho, x.y / rho) } else { (1.0, 0.0) };
                let (px, py) = (self.radius * ex, self.radius * ey);
                f(WallContact {
                    wall: Self::SHELL,
                    normal: vec3(-ex, -ey, 0.0),
                    overlap,
                    wall_velocity: vec3(-self.omega * py, self.omega * px, 0.0),
                    frictional: true,
                    wall_angular_velocity: vec3(0.0, 0.0, self.omega),
                });
            }
        }
        self.plate_contacts(x, r, [Self::PLATE_LOW, Self::PLATE_HIGH], f);
    }

    fn bounds(&self) -> Option<Aabb> {
        let r = self.radius;
        Some(Aabb { min: vec3(-r, -r, 0.0), max: vec3(r, r, self.length) })
    }

    fn validate(&self, r_max: f64, cutoff: f64) -> Result<()> {
        check_positive("drum radius", self.radius)?;
        check_positive("drum length", self.length)?;
        check_finite("drum angular velocity", self.omega)?;
        if self.radius <= 2.0 * r_max {
            return Err(Error::DrumTooSmall { what: "radius", drum: self.radius, diameter: 2.0 * r_max });
        }
        if self.length <= 2.0 * r_max {
            return Err(Error::DrumTooSmall { what: "length", drum: self.length, diameter: 2.0 * r_max });
        }
        if E::PERIODIC && self.length < 2.0 * cutoff {
            return Err(Error::PeriodTooShort { length: self.length, cutoff });
        }
        Ok(())
    }

    fn contains(&self, x: &Vec3) -> bool {
        let inside_axially = E::PERIODIC || (0.0..=self.length).contains(&x.z);
        x.x * x.x + x.y * x.y < self.radius * self.radius && inside_axially
    }

    fn lattice_sites(&self, spacing: f64, r_max: f64, gravity: &Vec3) -> Option<Vec<Vec3>> {
        // Axial layers: a whole number of layers per period, or end-to-end between the caps.
        let (nz, dz, z0) = if E::PERIODIC {
            let nz = (self.length / spacing).floor().max(1.0) as usize;
            (nz, self.length / nz as f64, 0.5 * self.length / nz as f64)
        } else {
            let usable = self.length - 2.0 * r_max;
            let nz = (usable / spacing).floor() as usize + 1;
            let dz = if nz > 1 { usable / (nz - 1) as f64 } else { 0.0 };
            (nz, dz, r_max)
        };
        // Cross-section: square grid centred on the axis, sites that keep a gap to the shell.
        let reach = self.radius - r_max - 0.05 * spacing;
        let half = (reach / spacing).floor() as i64;
        let mut section = Vec::new();
        for ix in -half..=half {
            for iy in -half..=half {
                let (x, y) = (ix as f64 * spacing, iy as f64 * spacing);
                if x * x + y * y <= reach * reach {
                    section.push((x, y));
                }
            }
        }
        let mut sites = Vec::with_capacity(section.len() * nz);
        for &(x, y) in &section {
            for k in 0..nz {
                sites.push(vec3(x, y, z0 + k as f64 * dz));
            }
        }
        // Lowest potential first: sort by height against gravity, then x, then z.
        let up = if gravity.norm() > 0.0 { -gravity.normalize() } else { vec3(0.0, 1.0, 0.0) };
        sites.sort_by(|a, b| {
            let (ha, hb) = (a.dot(&up), b.dot(&up));
            ha.total_cmp(&hb).then(a.x.total_cmp(&b.x)).then(a.z.total_cmp(&b.z))
        });
        Some(sites)
    }

    fn angular_velocity(&self) -> f64 {
        self.omega
    }

    fn walls(&self) -> Vec<Wall> {
        let mut w = vec![Wall::new("the shell", true)];
        if !E::PERIODIC {
            w.push(Wall::new("the end plate at z = 0", false));
            w.push(Wall::new(format!("the end plate at z = {} m", self.length), false));
        }
        w
    }

    fn set_angular_velocity(&mut self, omega: f64) -> Result<()> {
        check_finite("drum angular velocity", omega)?;
        self.omega = omega;
        Ok(())
    }

    /// The shell (96 × 16 quadrilaterals) and, capped, the two end plates, with the surface
    /// velocity Ω × x and a point scalar `azimuth` (rad, measured in the turning frame).
    fn surface(&self, angle: f64) -> Option<SurfaceMesh> {
        let (nt, nz) = (96usize, 16usize);
        let mut m = SurfaceMesh::default();
        let mut az = Vec::new();
        for k in 0..=nz {
            let z = self.length * k as f64 / nz as f64;
            for a in 0..nt {
                let th = std::f64::consts::TAU * a as f64 / nt as f64;
                let (x, y) = (self.radius * th.cos(), self.radius * th.sin());
                m.points.push(vec3(x, y, z));
                m.velocities.push(vec3(-self.omega * y, self.omega * x, 0.0));
                az.push((th - angle).rem_euclid(std::f64::consts::TAU));
            }
        }
        for k in 0..nz {
            for a in 0..nt {
                let b = (a + 1) % nt;
                m.polygons
                    .push([k * nt + a, k * nt + b, (k + 1) * nt + b, (k + 1) * nt + a].map(|x| x as u32).to_vec());
            }
        }
        if !E::PERIODIC {
            for k in [0, nz] {
                m.polygons.push((0..nt).map(|a| (k * nt + a) as u32).collect());
            }
        }
        m.scalars.push(("azimuth".into(), az));
        Some(m)
    }
}

/// Wraps `z` into `[0, l)` for a period `l` (m, finite and > 0), returning the wrapped
/// coordinate and `image` plus the number of periods crossed, or `None` when `z` is not
/// finite or the new count does not fit an `i32`. The arithmetic is checked throughout: no
/// saturating cast, no wrapping addition.
#[inline(always)]
pub(crate) fn wrap_checked(l: f64, z: f64, image: i32) -> Option<(f64, i32)> {
    if (0.0..l).contains(&z) {
        return Some((z, image));
    }
    let k = (z / l).floor();
    // Also refuses NaN and ±inf (the comparisons are false).
    if !(k >= i32::MIN as f64 && k <= i32::MAX as f64) {
        return None;
    }
    let mut w = z - k * l;
    let mut k = k as i32; // exact: k is an integer within the range of i32
    // Guard the rounding edge where z - k L lands exactly on L.
    if w >= l {
        w -= l;
        k = k.checked_add(1)?;
    }
    Some((w, image.checked_add(k)?))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wrap_then_unwrap_is_identity() {
        let d = Drum::periodic(0.05, 0.152, 0.0);
        for &z in &[-0.5, -0.152, -1e-12, 0.0, 0.07, 0.152, 0.3, 1.7] {
            let mut image = 0;
            let w = d.wrap(z, &mut image);
            assert!((0.0..0.152).contains(&w), "{z} -> {w}");
            let back = w + image as f64 * 0.152;
            assert!((back - z).abs() < 1e-12, "{z} -> {w} + {image} L = {back}");
        }
    }

    #[test]
    fn wrap_arithmetic_is_checked() {
        let l = 0.02;
        // Ordinary crossings are exact and counted.
        assert_eq!(wrap_checked(l, 0.01, 7), Some((0.01, 7)));
        let (w, im) = wrap_checked(l, -0.005, 0).unwrap();
        assert!((w - 0.015).abs() < 1e-15 && im == -1);
        let (w, im) = wrap_checked(l, 0.05, i32::MAX - 2).unwrap();
        assert!((w - 0.01).abs() < 1e-15 && im == i32::MAX);
        // One crossing too many, either way: refused, not wrapped around.
        assert_eq!(wrap_checked(l, 0.05, i32::MAX - 1), None);
        assert_eq!(wrap_checked(l, -0.05, i32::MIN + 2), None);
        // A jump of more than i32::MAX periods (1e12 m/s for 1e-5 s is 5e8 periods; 1e15 m/s
        // is 5e11): refused instead of saturating.
        assert_eq!(wrap_checked(l, 1e10, 0), None);
        assert_eq!(wrap_checked(l, -1e10, 0), None);
        let (w, im) = wrap_checked(l, 1e7, 0).unwrap();
        assert!((0.0..l).contains(&w) && im == 500_000_000, "{w} {im}");
        assert_eq!(wrap_checked(l, 1e7, 2_000_000_000), None);
        for z in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            assert_eq!(wrap_checked(l, z, 0), None);
        }
        // Through the trait: NaN, counter unchanged.
        let d = Drum::periodic(0.05, l, 0.0);
        let mut image = i32::MAX - 1;
        assert!(d.wrap(0.05, &mut image).is_nan());
        assert_eq!(image, i32::MAX - 1);
        let mut image = 3;
        assert!(d.wrap(f64::INFINITY, &mut image).is_nan());
        assert_eq!(image, 3);
    }

    #[test]
    fn min_image_picks_the_nearest_copy() {
        let d = Drum::periodic(0.05, 0.152, 0.0);
        let m = d.min_image(vec3(0.0, 0.0, 0.150));
        assert!((m.z + 0.002).abs() < 1e-12);
        let c = Drum::capped(0.05, 0.152, 0.0);
        assert_eq!(c.min_image(vec3(0.0, 0.0, 0.150)).z, 0.150);
    }

    #[test]
    fn shell_velocity_is_omega_cross_x() {
        let d = Drum::capped(0.05, 0.152, 2.0);
        let mut seen = Vec::new();
        d.wall_contacts(&vec3(0.0, -0.049, 0.07), 0.0015, &WallClock::default(), |c| seen.push(c));
        assert_eq!(seen.len(), 1);
        let c = seen[0];
        assert!((c.overlap - 0.0005).abs() < 1e-12);
        // Ω ẑ × (0, -R, 0) = (Ω R, 0, 0)
        assert!((c.wall_velocity - vec3(0.1, 0.0, 0.0)).norm() < 1e-12);
        assert!((c.normal - vec3(0.0, 1.0, 0.0)).norm() < 1e-12);
    }
}
