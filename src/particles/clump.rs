//! Rigid clumps of spheres (multisphere grains): a template's member spheres, validated, and
//! the mass properties of their union, in the template's principal frame.
//!
//! A [`ClumpTemplate`] is pure data: it knows nothing of the simulation. Its volume and
//! moments are those of the **union** of the spheres (a region two spheres share counts
//! once), per unit density, from a deterministic quadrature (see [`ClumpTemplate::new`]):
//! the members' exact closed forms, plus a correction for their overlaps integrated over a
//! grid of columns (midpoint rule across, exact along each column). Spheres that do not
//! overlap (a lone sphere, a tetrahedron of touching spheres) come out exact; otherwise the
//! error is below [`ClumpTemplate::relative_error`].
//!
//! ```
//! use drumdem::particles::clump::ClumpTemplate;
//! let dimer = ClumpTemplate::dimer(1e-3, 1.2e-3)?; // r = 1 mm, centres 1.2 mm apart
//! let m = dimer.mass(2500.0); // kg
//! let i = dimer.principal_moments(2500.0); // kg m², ascending: the axis is x
//! assert!(m > 0.0 && i.x < i.y && (i.z - i.y).abs() <= 2e-4 * i.z);
//! assert!((dimer.bounding_radius() - 1.6e-3).abs() < 1e-12);
//! # Ok::<(), drumdem::Error>(())
//! ```

use std::f64::consts::PI;
use std::path::Path;

use crate::error::{Error, Result};
use crate::limits::MAX_CLUMP_SPHERES;
use crate::math::{Quat, Vec3, is_finite, quat_from_axes, vec3};

mod quadrature;

use quadrature::{grid_integrals, grid_size, principal_frame};

/// Smallest error bound a template states (round-off of the sums).
const ERROR_FLOOR: f64 = 1e-12;
/// Bound on the grid's relative error at `CELLS_PER_RADIUS` cells per smallest radius: 3
/// times the largest error of the bare grid (no closed forms) on whole spheres at any place
/// against the grid, measured in `tests.rs` (`the_bare_grid_error_bounds_the_correction`:
/// 3.1e-5). The correction integrates the overlaps only, whose rims are parts of the
/// members' surfaces, so its error relative to the whole clump is at most the bare grid's on
/// a whole member (the tests check it on dimers, trimers and tetrahedra against closed
/// forms: at most 1.6e-5).
const GRID_ERROR: f64 = 1e-4;
/// Two spheres hold together when their centres are at most this much beyond touching,
/// relative to the sum of the radii (rounding of given coordinates).
const TOUCH_TOLERANCE: f64 = 1e-12;

/// One member sphere of a clump template.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub struct ClumpSphere {
    /// Centre in the template's frame, m.
    pub offset: Vec3,
    /// Radius, m.
    pub radius: f64,
}

impl ClumpSphere {
    /// A sphere of radius `radius` (m) centred at `offset` (m, in the template's frame).
    /// Checked when a template is made of it ([`ClumpTemplate::new`]).
    ///
    /// ```
    /// use drumdem::math::vec3;
    /// use drumdem::particles::clump::ClumpSphere;
    /// let s = ClumpSphere::new(vec3(1e-3, 0.0, 0.0), 5e-4);
    /// assert_eq!(s.radius, 5e-4);
    /// ```
    pub fn new(offset: Vec3, radius: f64) -> Self {
        ClumpSphere { offset, radius }
    }
}

/// A rigid clump of 1 to [`MAX_CLUMP_SPHERES`] overlapping or touching spheres, stored in its
/// principal frame (centre of mass at the origin, principal axes along x, y, z with the
/// moments ascending), with the mass properties of the spheres' union per unit density.
///
/// ```
/// use drumdem::particles::clump::ClumpTemplate;
/// let rock = ClumpTemplate::rock(1e-3)?.with_volume(4.0 / 3.0 * std::f64::consts::PI * 1e-9)?;
/// assert!((rock.equivalent_radius() - 1e-3).abs() < 1e-12); // same volume as a 1 mm sphere
/// let i = rock.principal_moments(2500.0); // kg m²
/// assert!(i.x <= i.y && i.y <= i.z);
/// assert!(rock.min_radius() < rock.max_radius() && rock.bounding_radius() > rock.max_radius());
/// assert!(rock.relative_error() <= 1e-4);
/// # Ok::<(), drumdem::Error>(())
/// ```
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct ClumpTemplate {
    name: String,
    /// Member spheres in the principal frame.
    spheres: Vec<ClumpSphere>,
    /// Union volume, m³.
    volume: f64,
    /// Principal moments per unit density, m⁵, ascending.
    moments: Vec3,
    /// The centre of mass in the frame the spheres were given in, m.
    centre: Vec3,
    /// Principal frame → the frame the spheres were given in.
    rotation: Quat,
    /// Stated relative error of the volume and of each moment.
    error: f64,
}

/// Spheres `0..n` that hold together (touch or overlap) as one body, or the first that does
/// not belong to sphere 0's body.
fn first_detached(spheres: &[ClumpSphere]) -> Option<usize> {
    let n = spheres.len();
    let mut reached = vec![false; n];
    let mut stack = vec![0usize];
    reached[0] = true;
    while let Some(i) = stack.pop() {
        for j in 0..n {
            let reach = (spheres[i].radius + spheres[j].radius) * (1.0 + TOUCH_TOLERANCE);
            if !reached[j] && (spheres[i].offset - spheres[j].offset).norm_squared() <= reach * reach {
                reached[j] = true;
                stack.push(j);
            }
        }
    }
    reached.iter().position(|&r| !r)
}

impl ClumpTemplate {
    /// A template named `name` of `spheres` (offsets and radii in m, in any frame).
    ///
    /// Refused ([`Error::InvalidClump`]): no spheres or more than [`MAX_CLUMP_SPHERES`], an
    /// offset that is not finite, a radius that is not a finite number > 0, spheres that do
    /// not hold together as one body (the graph of spheres that touch or overlap must be
    /// connected), and a clump so large or small that its moments are not finite numbers > 0.
    ///
    /// The volume and the inertia tensor are those of the spheres' union per unit density:
    /// each sphere's closed form, plus the correction for their overlaps (the union's
    /// integrals minus the members' in each of a grid of columns along z, cells of a 128th
    /// of the smallest radius across x and y, at most 2^20 columns; midpoint rule across,
    /// exact along a column), whose error bound is [`Self::relative_error`]. The template is
    /// then moved to its principal frame: the centre of mass at the origin and the principal
    /// axes along x, y, z, with the moments ascending; moments equal within twice the error
    /// bound are taken as equal, and the frame is then fixed by the frame the spheres were
    /// given in (a lone sphere keeps its frame, a dimer given along x keeps its axis along
    /// x). Bitwise deterministic: the same input gives the same bits. About 10 ms for the
    /// rock, 20 ms for 64 spheres in a line (release build, one core).
    ///
    /// ```
    /// use drumdem::math::vec3;
    /// use drumdem::particles::clump::{ClumpSphere, ClumpTemplate};
    /// let t = ClumpTemplate::new(
    ///     "pear",
    ///     &[ClumpSphere::new(vec3(0.0, 0.0, 0.0), 1e-3), ClumpSphere::new(vec3(0.0, 0.0, 1.2e-3), 6e-4)],
    /// )?;
    /// assert_eq!(t.name(), "pear");
    /// assert!(t.spheres()[1].offset.x > 0.0); // the long axis is now x
    /// let apart = [ClumpSphere::new(vec3(0.0, 0.0, 0.0), 1e-3), ClumpSphere::new(vec3(0.0, 0.0, 3e-3), 1e-3)];
    /// assert!(ClumpTemplate::new("apart", &apart).is_err());
    /// # Ok::<(), drumdem::Error>(())
    /// ```
    pub fn new(name: &str, spheres: &[ClumpSphere]) -> Result<Self> {
        Self::build(name, spheres, &|k| format!("sphere {k}"))
    }

    /// [`Self::new`], naming a sphere in a message by `label` (its index, or its line).
    fn build(name: &str, spheres: &[ClumpSphere], label: &dyn Fn(usize) -> String) -> Result<Self> {
        let refuse = |reason: String| Error::InvalidClump { template: name.to_string(), reason };
        if spheres.is_empty() {
            return Err(refuse(format!("no spheres: a template has 1 to {MAX_CLUMP_SPHERES}")));
        }
        if spheres.len() > MAX_CLUMP_SPHERES {
            return Err(refuse(format!("{} spheres: a template has at most {MAX_CLUMP_SPHERES}", spheres.len())));
        }
        for (k, s) in spheres.iter().enumerate() {
            if !is_finite(&s.offset) {
                let o = s.offset;
                return Err(refuse(format!("{}: offset ({}, {}, {}) m is not finite", label(k), o.x, o.y, o.z)));
            }
            if !(s.radius.is_finite() && s.radius > 0.0) {
                return Err(refuse(format!("{}: radius = {} m is not a finite number > 0", label(k), s.radius)));
            }
        }
        if let Some(k) = first_detached(spheres) {
            return Err(refuse(format!(
                "{} neither touches nor overlaps the body of {}: the spheres must hold together as one rigid body",
                label(k),
                label(0)
            )));
        }
        // Integrate about the bounding box's centre, so that a clump far from its frame's
        // origin loses no digits.
        let (lo, hi) =
            spheres.iter().fold((Vec3::repeat(f64::INFINITY), Vec3::repeat(f64::NEG_INFINITY)), |(lo, hi), s| {
                (lo.inf(&s.offset.add_scalar(-s.radius)), hi.sup(&s.offset.add_scalar(s.radius)))
            });
        let mid = (lo + hi) / 2.0;
        let local: Vec<ClumpSphere> = spheres.iter().map(|s| ClumpSphere::new(s.offset - mid, s.radius)).collect();
        let (nx, ny, coarser) = grid_size(&local);
        let (volume, com, inertia) = grid_integrals(&local, nx, ny, true).central();
        let (fine, _) = principal_frame(&inertia, 0.0);
        // Spheres that do not overlap (beyond rounding) are exact: the grid adds nothing.
        let overlap = local.iter().enumerate().any(|(i, a)| {
            local[i + 1..]
                .iter()
                .any(|b| (a.offset - b.offset).norm_squared() < (a.radius + b.radius).powi(2) * (1.0 - 1e-9))
        });
        // The midpoint rule's error at a curved rim goes as the cell's 3/2 power.
        let error = if overlap { GRID_ERROR * coarser.powf(1.5) } else { ERROR_FLOOR };
        if !(volume.is_finite() && volume > 0.0 && fine.iter().all(|m| m.is_finite() && *m > 0.0) && error < 1.0) {
            return Err(refuse(format!(
                "the mass properties are not finite numbers > 0 (volume {volume} m³, moments {} m⁵ per unit density): scale the clump",
                fine.transpose()
            )));
        }
        let (moments, axes) = principal_frame(&inertia, 2.0 * error);
        let members = local.iter().map(|s| ClumpSphere::new(axes.transpose() * (s.offset - com), s.radius)).collect();
        Ok(ClumpTemplate {
            name: name.to_string(),
            spheres: members,
            volume,
            moments,
            centre: com + mid,
            rotation: quat_from_axes(&axes),
            error,
        })
    }

    /// A lone sphere of radius `radius` (m): exact mass properties.
    pub fn sphere(radius: f64) -> Result<Self> {
        Self::new("sphere", &[ClumpSphere::new(Vec3::zeros(), radius)])
    }

    /// Two spheres of radius `radius` (m) with centres `separation` (m, at most 2 × radius)
    /// apart, along x.
    pub fn dimer(radius: f64, separation: f64) -> Result<Self> {
        let h = separation / 2.0;
        Self::new("dimer", &[ClumpSphere::new(vec3(-h, 0.0, 0.0), radius), ClumpSphere::new(vec3(h, 0.0, 0.0), radius)])
    }

    /// Three spheres of radius `radius` (m) in a line along x, neighbours `separation` (m, at
    /// most 2 × radius) apart.
    pub fn trimer(radius: f64, separation: f64) -> Result<Self> {
        let s: Vec<ClumpSphere> =
            [-1.0, 0.0, 1.0].iter().map(|&k| ClumpSphere::new(vec3(k * separation, 0.0, 0.0), radius)).collect();
        Self::new("trimer", &s)
    }

    /// Four spheres of radius `radius` (m) at the corners of a regular tetrahedron of edge
    /// `edge` (m, at most 2 × radius): an isotropic body (three equal moments).
    pub fn tetrahedron(radius: f64, edge: f64) -> Result<Self> {
        let a = edge / (2.0 * std::f64::consts::SQRT_2);
        let corners = [vec3(a, a, a), vec3(a, -a, -a), vec3(-a, a, -a), vec3(-a, -a, a)];
        let s: Vec<ClumpSphere> = corners.iter().map(|&c| ClumpSphere::new(c, radius)).collect();
        Self::new("tetrahedron", &s)
    }

    /// A fixed irregular grain of five overlapping spheres of unequal radii (0.5 to 1 times
    /// `radius`, m), about 1.5 × `radius` across its bounding sphere: three distinct moments.
    pub fn rock(radius: f64) -> Result<Self> {
        const ROCK: [[f64; 4]; 5] = [
            [0.0, 0.0, 0.0, 1.0],
            [0.9, 0.2, 0.1, 0.7],
            [-0.5, 0.7, -0.2, 0.6],
            [0.1, -0.6, 0.6, 0.55],
            [-0.4, -0.3, -0.7, 0.5],
        ];
        let s: Vec<ClumpSphere> =
            ROCK.iter().map(|p| ClumpSphere::new(vec3(p[0], p[1], p[2]) * radius, p[3] * radius)).collect();
        Self::new("rock", &s)
    }

    /// A template named `name` from text: one sphere per line, `x y z r` (m, separated by
    /// spaces or tabs), `#` to the end of a line a comment, blank lines skipped. A refusal
    /// names the line (1-based).
    ///
    /// ```
    /// use drumdem::particles::clump::ClumpTemplate;
    /// let t = ClumpTemplate::parse("peanut", "# x y z r (m)\n-0.5e-3 0 0 1e-3\n0.5e-3 0 0 1e-3  # second\n")?;
    /// assert_eq!(t.spheres().len(), 2);
    /// let e = ClumpTemplate::parse("bad", "0 0 0 1e-3\n0 0 1e-3\n").unwrap_err();
    /// assert!(e.to_string().contains("line 2"));
    /// # Ok::<(), drumdem::Error>(())
    /// ```
    pub fn parse(name: &str, text: &str) -> Result<Self> {
        Self::parse_as(name, name, text)
    }

    /// [`Self::parse`], with `label` naming the template in errors (a file).
    fn parse_as(name: &str, label: &str, text: &str) -> Result<Self> {
        let refuse = |line: usize, reason: String| Error::InvalidClump {
            template: label.to_string(),
            reason: format!("line {line}: {reason}"),
        };
        let mut spheres = Vec::new();
        let mut lines = Vec::new();
        for (k, raw) in text.lines().enumerate() {
            let body = raw.split('#').next().unwrap_or("").trim();
            if body.is_empty() {
                continue;
            }
            let words: Vec<&str> = body.split_whitespace().collect();
            if words.len() != 4 {
                return Err(refuse(k + 1, format!("expected 4 numbers `x y z r` (m), got {}: `{body}`", words.len())));
            }
            let mut v = [0.0; 4];
            for (slot, w) in v.iter_mut().zip(&words) {
                *slot = w.parse().map_err(|_| refuse(k + 1, format!("`{w}` is not a number")))?;
            }
            if spheres.len() == MAX_CLUMP_SPHERES {
                return Err(refuse(k + 1, format!("more than {MAX_CLUMP_SPHERES} spheres")));
            }
            spheres.push(ClumpSphere::new(vec3(v[0], v[1], v[2]), v[3]));
            lines.push(k + 1);
        }
        let mut t = Self::build(label, &spheres, &|k| format!("line {}: sphere {k}", lines[k]))?;
        t.name = name.to_string();
        Ok(t)
    }

    /// A template from a file in the format of [`Self::parse`], named after the file's stem.
    /// A refusal names the file and the line; a file that cannot be read is [`Error::Io`].
    ///
    /// ```no_run
    /// let t = drumdem::particles::clump::ClumpTemplate::read(std::path::Path::new("grains/rock.txt"))?;
    /// assert_eq!(t.name(), "rock");
    /// # Ok::<(), drumdem::Error>(())
    /// ```
    pub fn read(path: &Path) -> Result<Self> {
        let text = std::fs::read_to_string(path).map_err(|source| Error::Io { path: path.to_path_buf(), source })?;
        let name = path.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
        Self::parse_as(&name, &path.display().to_string(), &text)
    }

    /// The template scaled by `factor` (> 0, finite) about its centre of mass: lengths ×
    /// factor, volume × factor³, moments × factor⁵; the frame and the error bound stay.
    ///
    /// ```
    /// let t = drumdem::particles::clump::ClumpTemplate::dimer(1e-3, 1e-3)?;
    /// let big = t.scaled(2.0)?;
    /// assert!((big.volume() / t.volume() - 8.0).abs() < 1e-12);
    /// # Ok::<(), drumdem::Error>(())
    /// ```
    pub fn scaled(&self, factor: f64) -> Result<Self> {
        let refuse = |reason: String| Error::InvalidClump { template: self.name.clone(), reason };
        if !(factor.is_finite() && factor > 0.0) {
            return Err(refuse(format!("scale factor = {factor} is not a finite number > 0")));
        }
        let mut t = self.clone();
        for s in &mut t.spheres {
            s.offset *= factor;
            s.radius *= factor;
        }
        t.volume *= factor.powi(3);
        t.moments *= factor.powi(5);
        t.centre *= factor;
        let radii_ok = t.spheres.iter().all(|s| s.radius.is_finite() && s.radius > 0.0 && is_finite(&s.offset));
        if !(radii_ok && t.volume.is_finite() && t.volume > 0.0 && t.moments.iter().all(|m| m.is_finite() && *m > 0.0))
        {
            return Err(refuse(format!("scaled by {factor}, the mass properties are not finite numbers > 0")));
        }
        Ok(t)
    }

    /// The template scaled to the union volume `volume` (m³, > 0): equal-volume shapes for a
    /// comparison of shapes at one size.
    pub fn with_volume(&self, volume: f64) -> Result<Self> {
        if !(volume.is_finite() && volume > 0.0) {
            return Err(Error::InvalidClump {
                template: self.name.clone(),
                reason: format!("volume = {volume} m³ is not a finite number > 0"),
            });
        }
        self.scaled((volume / self.volume).cbrt())
    }

    /// The template's name.
    pub fn name(&self) -> &str {
        &self.name
    }
    /// The member spheres in the principal frame (offsets and radii, m).
    pub fn spheres(&self) -> &[ClumpSphere] {
        &self.spheres
    }
    /// Volume of the spheres' union, m³.
    pub fn volume(&self) -> f64 {
        self.volume
    }
    /// Mass at `density` (kg/m³), kg.
    pub fn mass(&self, density: f64) -> f64 {
        density * self.volume
    }
    /// Principal moments of inertia at `density` (kg/m³) about the centre of mass, kg m²,
    /// ascending (about x, y, z of the principal frame).
    pub fn principal_moments(&self, density: f64) -> Vec3 {
        self.moments * density
    }
    /// Radius of the smallest sphere about the centre of mass that holds the clump, m.
    pub fn bounding_radius(&self) -> f64 {
        self.spheres.iter().map(|s| s.offset.norm() + s.radius).fold(0.0, f64::max)
    }
    /// Radius of the sphere of the same volume, m.
    pub fn equivalent_radius(&self) -> f64 {
        (3.0 * self.volume / (4.0 * PI)).cbrt()
    }
    /// Smallest member radius, m.
    pub fn min_radius(&self) -> f64 {
        self.spheres.iter().map(|s| s.radius).fold(f64::INFINITY, f64::min)
    }
    /// Largest member radius, m.
    pub fn max_radius(&self) -> f64 {
        self.spheres.iter().map(|s| s.radius).fold(0.0, f64::max)
    }
    /// Bound on the relative error of the volume and of each principal moment: 1e-12
    /// (round-off) when no two spheres overlap, else 1e-4, 3 times the bare grid's largest
    /// error on a whole sphere at 128 cells per radius (measured 3.1e-5; the errors of the
    /// dimers, trimers and tetrahedra of this module against closed forms are at most
    /// 1.6e-5), larger by the cells' growth to the power 3/2 for a clump so large against its
    /// smallest sphere that the grid is capped at 2^20 columns.
    pub fn relative_error(&self) -> f64 {
        self.error
    }
    /// The centre of mass in the frame the spheres were given in, m (scaled with the
    /// template).
    pub fn input_centre(&self) -> Vec3 {
        self.centre
    }
    /// The rotation from the principal frame to the frame the spheres were given in: a
    /// member's given centre is `input_centre() + input_rotation() * offset`.
    pub fn input_rotation(&self) -> Quat {
        self.rotation
    }
}

#[cfg(test)]
mod tests;
