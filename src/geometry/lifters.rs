//! A drum with lifters (flights): straight bars along the full length, turning with the shell.
//!
//! In the cross-section, lifter `k` is the rectangle `u ∈ [R − h, R]`, `|w| ≤ t/2` of its own
//! frame, whose `u` axis points from the drum axis at azimuth `θ_k = angle + 2πk/N` (the
//! shell's rotation angle `angle`, [`WallClock::angle`]; lifter 0 points along +x at the
//! start). A sphere meets a lifter at the rectangle's point closest to its centre: on the
//! tip face (`u = R − h`), on a side face (`w = ±t/2`) or on one of the two tip edges (the
//! corners `u = R − h`, `w = ±t/2`, rounded by the sphere: sphere–line contact). Each face
//! and edge is its own frictional wall with its own tangential history; the tip faces, the
//! side faces and the tip edges each share a history slot per particle
//! ([`Wall::in_history_group`]), which is exact because [`LifterDrum::validate`] refuses
//! lifters closer than a particle diameter (no particle touches two lifters at once), and a
//! particle cannot pass from one side (or edge) of a bar to the other in one step.

use super::{Aabb, Drum, Ends, Geometry, MinImage, SurfaceMesh, Wall, WallClock, WallContact, WallId};
use crate::error::{Error, Result};
use crate::math::{Vec3, vec3};
use std::f64::consts::{PI, TAU};

/// Most lifters a drum may carry.
pub const MAX_LIFTERS: u16 = 1000;

/// `N` identical, evenly spaced lifters: their number, height `h` (m, radially inward from
/// the shell) and thickness `t` (m, across the bar).
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub struct Lifters {
    /// Number of lifters N, `1..=`[`MAX_LIFTERS`].
    pub count: u16,
    /// Height h, m: the tip face is at distance `R − h` from the axis.
    pub height: f64,
    /// Thickness t, m: the side faces are at `±t/2` from the lifter's centre plane.
    pub thickness: f64,
}

impl Lifters {
    /// `count` lifters of height `height` (m) and thickness `thickness` (m).
    pub fn new(count: u16, height: f64, thickness: f64) -> Self {
        Lifters { count, height, thickness }
    }
}

/// The part of a lifter a particle touches: which wall of the lifter it is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum LifterFeature {
    /// The tip face, `u = R − h`, normal pointing to the axis.
    Tip,
    /// The side face on the counter-clockwise side (`w = +t/2`; the side that leads when
    /// Ω > 0).
    SideCcw,
    /// The side face on the clockwise side (`w = −t/2`).
    SideCw,
    /// The tip edge on the counter-clockwise side.
    EdgeCcw,
    /// The tip edge on the clockwise side.
    EdgeCw,
}

impl LifterFeature {
    /// Every feature, in wall order.
    pub const ALL: [LifterFeature; 5] = [Self::Tip, Self::SideCcw, Self::SideCw, Self::EdgeCcw, Self::EdgeCw];

    fn index(self) -> u16 {
        match self {
            Self::Tip => 0,
            Self::SideCcw => 1,
            Self::SideCw => 2,
            Self::EdgeCcw => 3,
            Self::EdgeCw => 4,
        }
    }

    /// The history group: the tip faces; the side faces; the tip edges. Walls of one group
    /// are never touched at consecutive steps by one particle (two lifters are more than a
    /// diameter apart, and a lifter's two sides or two edges are the bar's thickness apart,
    /// with the tip between), so they share a slot exactly.
    fn group(self) -> u16 {
        match self {
            Self::Tip => 0,
            Self::SideCcw | Self::SideCw => 1,
            Self::EdgeCcw | Self::EdgeCw => 2,
        }
    }

    fn name(self) -> &'static str {
        match self {
            Self::Tip => "tip face",
            Self::SideCcw => "counter-clockwise side face",
            Self::SideCw => "clockwise side face",
            Self::EdgeCcw => "counter-clockwise tip edge",
            Self::EdgeCw => "clockwise tip edge",
        }
    }
}

/// One sphere–lifter contact, as [`LifterDrum::lifter_contact`] finds it.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub struct LifterContact {
    /// Which lifter, `0..N`.
    pub lifter: u16,
    /// Which of its faces or edges.
    pub feature: LifterFeature,
    /// Unit normal from the lifter into the particle.
    pub normal: Vec3,
    /// Overlap, m (> 0).
    pub overlap: f64,
    /// The lifter's point closest to the centre (on the tip face, a side face or an edge),
    /// m: where the wall's velocity is taken.
    pub point: Vec3,
}

/// A horizontal drum ([`Drum`]) carrying [`Lifters`] that turn with the shell.
///
/// The walls are the drum's (the shell, and the end plates when capped) followed by five per
/// lifter ([`LifterFeature::ALL`] order), all frictional: `LifterDrum::lifter_wall(k, f)`.
///
/// ```
/// use drumdem::prelude::*;
/// use drumdem::geometry::{LifterDrum, Lifters};
///
/// // The paper's drum with 6 lifters 8 mm high and 4 mm thick, at 30 rpm.
/// let drum = LifterDrum::new(Drum::<Capped>::table1().with_omega(rpm(30.0)), Lifters::new(6, 0.008, 0.004));
/// let mut sim = SimulationBuilder::new()
///     .geometry(LifterDrum::new(Drum::periodic(0.03, 0.02, rpm(30.0)), Lifters::new(4, 0.006, 0.003)))
///     .fill(Fill::lattice(300))
///     .threads(1)
///     .build()?;
/// sim.run_steps(200)?;
/// # let _ = drum;
/// # Ok::<(), drumdem::Error>(())
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LifterDrum<E: Ends> {
    drum: Drum<E>,
    lifters: Lifters,
    /// Directions (cos θ, sin θ) of the first [`TABLED`] lifters in the shell's frame.
    directions: [(f64, f64); TABLED],
}

/// Lifters whose directions are tabled: with up to this many the nearest is found by dot
/// products, beyond by the azimuth.
const TABLED: usize = 16;

impl<E: Ends> LifterDrum<E> {
    /// `drum` with `lifters`.
    pub fn new(drum: Drum<E>, lifters: Lifters) -> Self {
        let mut directions = [(0.0, 0.0); TABLED];
        let n = f64::from(lifters.count.max(1));
        for (k, d) in directions.iter_mut().enumerate().take(usize::from(lifters.count)) {
            let (s, c) = (TAU * k as f64 / n).sin_cos();
            *d = (c, s);
        }
        LifterDrum { drum, lifters, directions }
    }

    /// The drum: shell, length, speed, ends.
    pub fn drum(&self) -> &Drum<E> {
        &self.drum
    }

    /// The lifters.
    pub fn lifters(&self) -> &Lifters {
        &self.lifters
    }

    fn drum_walls() -> u16 {
        if E::PERIODIC { 1 } else { 3 }
    }

    /// The wall of lifter `lifter`'s `feature`. A validated drum has at most 1 000 lifters;
    /// for a lifter number whose wall would not fit in a [`WallId`] (13 107 or more) this is
    /// `WallId(u16::MAX)`, which names no wall.
    pub fn lifter_wall(lifter: u16, feature: LifterFeature) -> WallId {
        let id = u32::from(Self::drum_walls()) + 5 * u32::from(lifter) + u32::from(feature.index());
        WallId(u16::try_from(id).unwrap_or(u16::MAX))
    }

    /// The contact of a sphere of radius `r` (m) centred at `x` with the lifters, the shell
    /// turned by `angle` (rad), or `None`. A validated drum's sphere touches one lifter at
    /// most; the lifter checked is the one nearest in azimuth.
    #[inline]
    pub fn lifter_contact(&self, x: &Vec3, r: f64, angle: f64) -> Option<LifterContact> {
        self.contact_at(x, r, &WallClock::new(0.0, angle))
    }

    #[inline(always)]
    fn contact_at(&self, x: &Vec3, r: f64, clock: &WallClock) -> Option<LifterContact> {
        let (big_r, h, half_t) = (self.drum.radius, self.lifters.height, 0.5 * self.lifters.thickness);
        let inner = big_r - h;
        let rho2 = x.x * x.x + x.y * x.y;
        let reach = inner - r;
        if reach > 0.0 && rho2 < reach * reach {
            return None;
        }
        let count = self.lifters.count;
        // The centre in the shell's frame, then the nearest lifter, its direction (cos θ,
        // sin θ) in the drum's frame, and the centre in the lifter's frame: u along the
        // lifter (outward), w across it (counter-clockwise).
        let (ca, sa) = clock.rotation();
        let (xs, ys) = (ca * x.x + sa * x.y, ca * x.y - sa * x.x);
        let (lifter, (ct, st), u, w) = if usize::from(count) <= TABLED {
            let mut best = (0u16, f64::NEG_INFINITY);
            for (k, &(dc, ds)) in self.directions[..usize::from(count)].iter().enumerate() {
                let dot = dc * xs + ds * ys;
                if dot > best.1 {
                    best = (k as u16, dot);
                }
            }
            let (dc, ds) = self.directions[usize::from(best.0)];
            (best.0, (ca * dc - sa * ds, sa * dc + ca * ds), best.1, dc * ys - ds * xs)
        } else {
            let rho = rho2.sqrt();
            if rho == 0.0 {
                return None;
            }
            let pitch = TAU / f64::from(count);
            let rel = x.y.atan2(x.x) - clock.angle;
            let k = (rel / pitch).round();
            let psi = rel - k * pitch;
            let lifter = (k as i64).rem_euclid(i64::from(count)) as u16;
            let (sp, cp) = psi.sin_cos();
            let (cphi, sphi) = (x.x / rho, x.y / rho);
            (lifter, (cphi * cp + sphi * sp, sphi * cp - cphi * sp), rho * cp, rho * sp)
        };
        // `f64::clamp`'s arithmetic, without its panic for bounds out of order (a lifter
        // higher than the drum's radius, or of negative thickness, that was never validated).
        let clamp = |x: f64, lo: f64, hi: f64| {
            let x = if x < lo { lo } else { x };
            if x > hi { hi } else { x }
        };
        let cu = clamp(u, inner, big_r);
        let cw = clamp(w, -half_t, half_t);
        let (du, dw) = (u - cu, w - cw);
        let d2 = du * du + dw * dw;
        let (nu, nw, overlap, feature, pu, pw) = if d2 > 0.0 {
            if d2 >= r * r {
                return None;
            }
            let d = d2.sqrt();
            let feature = match (du < 0.0, dw) {
                (true, dw) if dw > 0.0 => LifterFeature::EdgeCcw,
                (true, dw) if dw < 0.0 => LifterFeature::EdgeCw,
                (true, _) => LifterFeature::Tip,
                (false, dw) if dw > 0.0 => LifterFeature::SideCcw,
                _ => LifterFeature::SideCw,
            };
            (du / d, dw / d, r - d, feature, cu, cw)
        } else {
            // The centre is inside the bar: push out through the nearest face.
            let depths = [
                (u - inner, LifterFeature::Tip),
                (half_t - w, LifterFeature::SideCcw),
                (w + half_t, LifterFeature::SideCw),
            ];
            let (depth, feature) = depths.into_iter().fold(depths[0], |a, b| if b.0 < a.0 { b } else { a });
            let (nu, nw, pu, pw) = match feature {
                LifterFeature::Tip => (-1.0, 0.0, inner, w),
                LifterFeature::SideCcw => (0.0, 1.0, u, half_t),
                _ => (0.0, -1.0, u, -half_t),
            };
            (nu, nw, r + depth, feature, pu, pw)
        };
        // Back to the drum's frame.
        let rot = |a: f64, b: f64| (ct * a - st * b, st * a + ct * b);
        let (nx, ny) = rot(nu, nw);
        let (px, py) = rot(pu, pw);
        Some(LifterContact { lifter, feature, normal: vec3(nx, ny, 0.0), overlap, point: vec3(px, py, x.z) })
    }
}

impl<E: Ends> Geometry for LifterDrum<E> {
    fn period(&self) -> Option<f64> {
        self.drum.period()
    }

    fn min_image_kind(&self) -> MinImage {
        self.drum.min_image_kind()
    }

    #[inline(always)]
    fn min_image(&self, d: Vec3) -> Vec3 {
        self.drum.min_image(d)
    }

    #[inline(always)]
    fn wrap(&self, z: f64, image: &mut i32) -> f64 {
        self.drum.wrap(z, image)
    }

    fn walls(&self) -> Vec<Wall> {
        let mut w = self.drum.walls();
        for k in 0..self.lifters.count {
            for f in LifterFeature::ALL {
                w.push(Wall::new(format!("lifter {k}, its {}", f.name()), true).in_history_group(f.group()));
            }
        }
        w
    }

    #[inline(always)]
    fn wall_contacts(&self, x: &Vec3, r: f64, clock: &WallClock, mut f: impl FnMut(WallContact)) {
        self.drum.wall_contacts(x, r, clock, &mut f);
        if let Some(c) = self.contact_at(x, r, clock) {
            let om = self.drum.omega;
            f(WallContact::new(
                Self::lifter_wall(c.lifter, c.feature),
                c.normal,
                c.overlap,
                vec3(-om * c.point.y, om * c.point.x, 0.0),
                true,
            )
            .with_angular_velocity(vec3(0.0, 0.0, om)));
        }
    }

    fn bounds(&self) -> Option<Aabb> {
        self.drum.bounds()
    }

    /// The drum's checks, then: `1 ≤ N ≤` [`MAX_LIFTERS`]; `0 < h < R − 2 r_max` (a particle
    /// fits between the tips and the axis); `0 < t < 2(R − h)`; and, for `N ≥ 2`, neighbouring
    /// lifters more than a largest diameter apart at their tips, `(R − h) sin(π/N) −
    /// (t/2) cos(π/N) > r_max`, so that no particle touches two lifters at once.
    fn validate(&self, r_max: f64, cutoff: f64) -> Result<()> {
        self.drum.validate(r_max, cutoff)?;
        let Lifters { count, height, thickness } = self.lifters;
        if !(1..=MAX_LIFTERS).contains(&count) {
            return Err(Error::OutOfRange { name: "lifter count", value: f64::from(count), range: "[1, 1000]" });
        }
        let big_r = self.drum.radius;
        let h_max = big_r - 2.0 * r_max;
        if !(height.is_finite() && height > 0.0 && height < h_max) {
            return Err(Error::OutOfLimit {
                name: "lifter height (m)",
                value: height,
                range: format!("(0, {h_max}): below the drum radius {big_r} m less the largest particle diameter"),
            });
        }
        let t_max = 2.0 * (big_r - height);
        if !(thickness.is_finite() && thickness > 0.0 && thickness < t_max) {
            return Err(Error::OutOfLimit {
                name: "lifter thickness (m)",
                value: thickness,
                range: format!("(0, {t_max}): below twice the distance from the axis to the lifters' tips"),
            });
        }
        if count >= 2 {
            let half = PI / f64::from(count);
            let gap = (big_r - height) * half.sin() - 0.5 * thickness * half.cos();
            if gap <= r_max {
                return Err(Error::OutOfLimit {
                    name: "lifter count",
                    value: f64::from(count),
                    range: if r_max > 0.0 {
                        format!(
                            "a count whose lifters' tips are more than a largest particle diameter ({} m) apart: \
                             half the gap between neighbouring tips is {gap} m here; use fewer, thinner or lower \
                             lifters",
                            2.0 * r_max
                        )
                    } else {
                        format!(
                            "a count whose neighbouring lifters do not overlap: half the gap between their tips is \
                             {gap} m here; use fewer, thinner or lower lifters"
                        )
                    },
                });
            }
        }
        Ok(())
    }

    /// Inside the shell (and between the plates): the lifters turn, and this has no clock, so
    /// it does not look at them. Fills keep clear of the lifters where they are at the start,
    /// and a particle placed inside one is stopped by the overlap guard at the first step.
    fn contains(&self, x: &Vec3) -> bool {
        self.drum.contains(x)
    }

    /// The drum's sites, less those where a sphere of radius `r_max` would touch a lifter at
    /// the start (angle 0).
    fn lattice_sites(&self, spacing: f64, r_max: f64, gravity: &Vec3) -> Option<Vec<Vec3>> {
        let mut sites = self.drum.lattice_sites(spacing, r_max, gravity)?;
        let clear = r_max + 0.05 * spacing;
        sites.retain(|x| self.lifter_contact(x, clear, 0.0).is_none());
        Some(sites)
    }

    fn angular_velocity(&self) -> f64 {
        self.drum.omega
    }

    fn set_angular_velocity(&mut self, omega: f64) -> Result<()> {
        self.drum.set_angular_velocity(omega)
    }

    /// The drum's surface and each lifter as a closed bar (tip face, two side faces, two end
    /// faces), turned by `angle`, with the wall velocity Ω × x and the point scalar
    /// `azimuth` of the drum's surface.
    fn surface(&self, angle: f64) -> Option<SurfaceMesh> {
        let mut m = self.drum.surface(angle)?;
        let (big_r, om, len) = (self.drum.radius, self.drum.omega, self.drum.length);
        let (inner, half_t) = (big_r - self.lifters.height, 0.5 * self.lifters.thickness);
        let outer = (big_r * big_r - half_t * half_t).max(0.0).sqrt();
        let mut az = Vec::new();
        for k in 0..self.lifters.count {
            let theta = angle + TAU * f64::from(k) / f64::from(self.lifters.count);
            let (st, ct) = theta.sin_cos();
            let base = m.points.len() as u32;
            // Cross-section corners: tip cw, tip ccw, shell ccw, shell cw; at z = 0, then z = L.
            for z in [0.0, len] {
                for (u, w) in [(inner, -half_t), (inner, half_t), (outer, half_t), (outer, -half_t)] {
                    let (x, y) = (ct * u - st * w, st * u + ct * w);
                    m.points.push(vec3(x, y, z));
                    m.velocities.push(vec3(-om * y, om * x, 0.0));
                    az.push((y.atan2(x) - angle).rem_euclid(TAU));
                }
            }
            let q = |a: u32, b: u32, c: u32, d: u32| vec![base + a, base + b, base + c, base + d];
            m.polygons.extend([q(0, 1, 5, 4), q(1, 2, 6, 5), q(3, 0, 4, 7), q(0, 3, 2, 1), q(4, 5, 6, 7)]);
        }
        if let Some((_, values)) = m.scalars.iter_mut().find(|(name, _)| name == "azimuth") {
            values.extend(az);
        }
        Some(m)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::{Capped, Periodic};

    fn drum() -> LifterDrum<Periodic> {
        LifterDrum::new(Drum::periodic(0.05, 0.03, 1.0), Lifters::new(6, 0.008, 0.004))
    }

    /// The closest point of lifter `k`'s rectangle by brute force, in the drum frame.
    fn brute(d: &LifterDrum<Periodic>, x: &Vec3, angle: f64) -> Vec<(u16, f64)> {
        let mut out = Vec::new();
        for k in 0..d.lifters.count {
            let th = angle + TAU * f64::from(k) / f64::from(d.lifters.count);
            let (st, ct) = th.sin_cos();
            let (u, w) = (ct * x.x + st * x.y, -st * x.x + ct * x.y);
            let cu = u.clamp(d.drum.radius - d.lifters.height, d.drum.radius);
            let cw = w.clamp(-0.5 * d.lifters.thickness, 0.5 * d.lifters.thickness);
            out.push((k, ((u - cu).powi(2) + (w - cw).powi(2)).sqrt()));
        }
        out
    }

    #[test]
    fn nearest_lifter_in_azimuth_is_the_only_one_touched() {
        // Six lifters (found by dot products) and twenty (found by the azimuth).
        nearest_lifter_is_found(drum());
        nearest_lifter_is_found(LifterDrum::new(Drum::periodic(0.05, 0.03, 1.0), Lifters::new(20, 0.005, 0.002)));
    }

    fn nearest_lifter_is_found(d: LifterDrum<Periodic>) {
        use rand::{RngExt, SeedableRng};
        let r = 0.0015;
        d.validate(r, 2.0 * r + 0.0005).unwrap();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        let mut touched = 0;
        for _ in 0..200_000 {
            let (rho, phi, angle) =
                (rng.random_range(0.0..0.0499), rng.random_range(0.0..TAU), rng.random_range(-50.0..50.0));
            let x = vec3(rho * phi.cos(), rho * phi.sin(), 0.01);
            let all = brute(&d, &x, angle);
            let within: Vec<_> = all.iter().filter(|(_, dist)| *dist < r).collect();
            assert!(within.len() <= 1, "{x:?} touches {within:?}");
            match d.lifter_contact(&x, r, angle) {
                Some(c) => {
                    touched += 1;
                    assert_eq!(within.len(), 1);
                    assert_eq!(c.lifter, within[0].0);
                    if within[0].1 > 0.0 {
                        assert!((c.overlap - (r - within[0].1)).abs() < 1e-12);
                    }
                    // The normal points from the contact point towards the centre.
                    let back = c.point + c.normal * (r - c.overlap);
                    assert!((back - x).norm() < 1e-12, "{back:?} {x:?}");
                }
                None => assert!(within.is_empty(), "{x:?}: missed {within:?}"),
            }
        }
        assert!(touched > 1000, "{touched}");
    }

    #[test]
    fn tip_face_and_edge_overlaps_are_closed_form() {
        let d = drum();
        let r = 0.0015;
        // Lifter 0 points along +x at angle 0: its tip face is at x = R − h = 0.042.
        let c = d.lifter_contact(&vec3(0.042 - 0.0012, 0.0005, 0.0), r, 0.0).unwrap();
        assert_eq!(c.feature, LifterFeature::Tip);
        assert!((c.overlap - 0.0003).abs() < 1e-15 && (c.normal - vec3(-1.0, 0.0, 0.0)).norm() < 1e-15);
        // The counter-clockwise tip edge at (0.042, 0.002): a centre 1 mm from it at 45°.
        let s = 0.001 / 2f64.sqrt();
        let c = d.lifter_contact(&vec3(0.042 - s, 0.002 + s, 0.0), r, 0.0).unwrap();
        assert_eq!(c.feature, LifterFeature::EdgeCcw);
        assert!((c.overlap - 0.0005).abs() < 1e-12, "{}", c.overlap);
        // A side face, the drum turned by a quarter turn: lifter 0 now points along +y.
        let c = d.lifter_contact(&vec3(-0.002 - 0.001, 0.046, 0.0), r, PI / 2.0).unwrap();
        assert_eq!(c.feature, LifterFeature::SideCcw);
        assert!((c.overlap - 0.0005).abs() < 1e-12 && (c.normal - vec3(-1.0, 0.0, 0.0)).norm() < 1e-12);
        // Far from every lifter: none.
        assert!(d.lifter_contact(&vec3(0.0, 0.0, 0.0), r, 0.3).is_none());
    }

    #[test]
    fn bad_lifters_name_the_parameter() {
        let r = 0.0015;
        let cut = 0.0035;
        let tall = LifterDrum::new(Drum::capped(0.05, 0.1, 1.0), Lifters::new(4, 0.049, 0.004));
        let e = tall.validate(r, cut).unwrap_err().to_string();
        assert!(e.contains("lifter height") && e.contains("0.047"), "{e}");
        let thin = LifterDrum::new(Drum::<Capped>::capped(0.05, 0.1, 1.0), Lifters::new(4, 0.01, 0.0));
        assert!(thin.validate(r, cut).unwrap_err().to_string().contains("lifter thickness"));
        let crowded = LifterDrum::new(Drum::capped(0.05, 0.1, 1.0), Lifters::new(100, 0.01, 0.002));
        assert!(crowded.validate(r, cut).unwrap_err().to_string().contains("lifter count"));
        let none = LifterDrum::new(Drum::capped(0.05, 0.1, 1.0), Lifters::new(0, 0.01, 0.002));
        assert!(none.validate(r, cut).unwrap_err().to_string().contains("lifter count"));
        let nan = LifterDrum::new(Drum::capped(0.05, 0.1, 1.0), Lifters::new(3, f64::NAN, 0.002));
        assert!(nan.validate(r, cut).unwrap_err().to_string().contains("lifter height"));
    }

    #[test]
    fn walls_and_surface() {
        let d = LifterDrum::new(Drum::capped(0.05, 0.1, 1.0), Lifters::new(3, 0.008, 0.004));
        let w = d.walls();
        assert_eq!(w.len(), 3 + 15);
        assert_eq!(LifterDrum::<Capped>::lifter_wall(2, LifterFeature::EdgeCw), WallId(17));
        assert!(w[17].name.contains("lifter 2") && w[17].frictional && w[17].history_group == Some(2));
        let m = d.surface(0.2).unwrap();
        let plain = d.drum.surface(0.2).unwrap();
        assert_eq!(m.points.len(), plain.points.len() + 24);
        assert_eq!(m.polygons.len(), plain.polygons.len() + 15);
        assert_eq!(m.scalars[0].1.len(), m.points.len());
        assert!(d.contains(&vec3(0.0, 0.0, 0.05)) && !d.contains(&vec3(0.0, 0.0, 0.2)));
    }
}
