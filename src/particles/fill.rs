//! Initial fills: a lattice, or particles poured at random (loose, not overlapping), with
//! sizes and species drawn from the species' distributions.

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::species::species_cdf;
use super::{ParticleInit, Species, sphere_mass};
use crate::error::{Error, Result, check_finite, check_positive};
use crate::geometry::Geometry;
use crate::math::Vec3;

/// How a [`Fill`] places its particles.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub enum Arrangement {
    /// The paper's regular lattice: the lowest sites of a cubic lattice of spacing
    /// [`Fill::spacing`].
    Lattice,
    /// A random loose fill (random sequential addition): centres drawn uniformly in `region`
    /// (m; `None` for the container's bounds), largest particles first, each kept only where
    /// it touches neither a wall nor a particle already placed. Such fills reach about 30 %
    /// solid fraction; the particles then fall and settle (a poured bed, see
    /// [`crate::Simulation::settle`]).
    Random {
        /// Where centres are drawn, m; must lie within the container's bounds.
        region: Option<crate::geometry::Aabb>,
    },
}

/// A fill of `count` particles: the paper's lattice in the lower part of the container
/// ([`Fill::lattice`]) or a random loose fill that falls and settles ([`Fill::poured`]);
/// sizes from the size distribution, random velocities with zero net momentum.
///
/// ```
/// use drumdem::prelude::*;
///
/// // 150 particles poured into a still drum, then left to settle.
/// let mut sim = SimulationBuilder::new()
///     .geometry(Drum::periodic(0.03, 0.012, 0.0))
///     .fill(Fill::poured(150))
///     .threads(1)
///     .build()?;
/// let settling = sim.settle(2.0, 1e-5)?;
/// assert!(settling.settled, "{settling:?}");
/// # Ok::<(), drumdem::Error>(())
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub struct Fill {
    /// Number of particles.
    pub count: usize,
    /// Lattice spacing, m; `None` uses 1.05 × the largest diameter (3.3 mm for Table 1).
    /// Unused by a random fill.
    pub spacing: Option<f64>,
    /// Each velocity component is drawn uniformly in `[−speed, speed]` (m/s) before the
    /// mean momentum is removed.
    pub speed: f64,
    /// Lattice or random.
    pub arrangement: Arrangement,
}

impl Fill {
    /// `count` particles on the lattice, default spacing, random speeds up to 0.05 m/s per
    /// component.
    pub fn lattice(count: usize) -> Self {
        Fill { count, spacing: None, speed: 0.05, arrangement: Arrangement::Lattice }
    }
    /// Table 1: 11 220 particles.
    pub fn table1() -> Self {
        Self::lattice(11_220)
    }
    /// `count` particles at random, not overlapping, anywhere in the container, at rest:
    /// they fall and settle ([`Arrangement::Random`]).
    pub fn poured(count: usize) -> Self {
        Fill { count, spacing: None, speed: 0.0, arrangement: Arrangement::Random { region: None } }
    }
    /// The same fill with each velocity component drawn in `[−speed, speed]` (m/s).
    pub fn with_speed(mut self, speed: f64) -> Self {
        self.speed = speed;
        self
    }
    /// The same fill on a lattice of `spacing` (m) instead of 1.05 × the largest diameter.
    pub fn with_spacing(mut self, spacing: f64) -> Self {
        self.spacing = Some(spacing);
        self
    }
    /// The same random fill drawn in `region` (m) only, which must lie within the
    /// container's bounds (a region above the bed to pour from).
    pub fn in_region(mut self, region: crate::geometry::Aabb) -> Self {
        self.arrangement = Arrangement::Random { region: Some(region) };
        self
    }
}

/// Lattice sites a fill may always list (about 0.5 GB of positions) ...
const MAX_LATTICE_SITES: usize = 20_000_000;
/// ... and, for larger fills, per particle placed (the simulation holds about 50 times
/// more per particle than a site takes).
const SITES_PER_PARTICLE: f64 = 8.0;
/// Lattice sites no fill may list, whatever its count (about 2.4 GB of positions): a fill of
/// more than this many particles is refused before anything is allocated.
const MAX_ENUMERATED_SITES: f64 = 1e8;

/// Tries per particle before a random fill gives up.
pub const RANDOM_FILL_TRIES: usize = 20_000;
/// Overlap tests a random fill may make in all, per particle on average (plus one
/// particle's [`RANDOM_FILL_TRIES`]; draws outside the container or on a wall do not
/// count): a fill that jams late would otherwise spend up to [`RANDOM_FILL_TRIES`] on every
/// particle left before saying so. Loose fills to 30 % solid fraction take a few per
/// particle; 1 000 on average means under 0.1 % of the free space left.
const RANDOM_FILL_MEAN_TRIES: usize = 1_000;

/// Generates a fill's initial state: lattice sites or random places in `geometry`, sizes
/// from the species, velocities uniform per component with zero net momentum.
/// Deterministic in `seed`. `before_listing` runs once the fill is known to fit, before its
/// sites or particles are allocated (the builder's memory check).
pub(crate) fn fill_particles<G: Geometry>(
    geometry: &G,
    fill: &Fill,
    species: &[Species],
    gravity: &Vec3,
    seed: u64,
    before_listing: impl FnOnce() -> Result<()>,
) -> Result<Vec<ParticleInit>> {
    match fill.arrangement {
        Arrangement::Lattice => lattice_fill(geometry, fill, species, gravity, seed, before_listing),
        Arrangement::Random { region } => random_fill(geometry, fill, species, region, seed, before_listing),
    }
}

/// The random loose fill ([`Arrangement::Random`]).
fn random_fill<G: Geometry>(
    geometry: &G,
    fill: &Fill,
    species: &[Species],
    region: Option<crate::geometry::Aabb>,
    seed: u64,
    before_listing: impl FnOnce() -> Result<()>,
) -> Result<Vec<ParticleInit>> {
    check_speed(fill)?;
    let bounds = geometry.bounds().ok_or_else(|| in_free_space(fill))?;
    let region = match region {
        None => bounds,
        Some(r) => {
            let finite = r.min.iter().chain(r.max.iter()).all(|c| c.is_finite());
            let ordered = (0..3).all(|a| r.min[a] < r.max[a]);
            let within = (0..3).all(|a| r.min[a] >= bounds.min[a] - 1e-12 && r.max[a] <= bounds.max[a] + 1e-12);
            if !(finite && ordered && within) {
                return Err(Error::OutOfLimit {
                    name: "fill region (its lowest corner's x)",
                    value: r.min.x,
                    range: format!(
                        "a box with min < max on every axis within the container's bounds, from ({}, {}, {}) to ({}, \
                         {}, {}) m; the region given runs from ({}, {}, {}) to ({}, {}, {}) m",
                        bounds.min.x,
                        bounds.min.y,
                        bounds.min.z,
                        bounds.max.x,
                        bounds.max.y,
                        bounds.max.z,
                        r.min.x,
                        r.min.y,
                        r.min.z,
                        r.max.x,
                        r.max.y,
                        r.max.z
                    ),
                });
            }
            r
        }
    };
    let d_max = max_diameter(species);
    // A fill far beyond what the region's volume can hold is refused before drawing: random
    // sequential addition jams near 38 % solid fraction.
    let extent = region.max - region.min;
    let volume = extent.x * extent.y * extent.z;
    // A container wider than f64 can span (a radius near f64::MAX) cannot be sampled.
    if !(extent.iter().all(|e| e.is_finite()) && volume.is_finite()) {
        return Err(Error::FillImpossible {
            requested: fill.count,
            available: 0,
            reason: format!(
                "at random: the fill region, {:e} × {:e} × {:e} m, is too large to draw places in",
                extent.x, extent.y, extent.z
            ),
        });
    }
    let cdf = if species.len() > 1 { species_cdf(species)? } else { Vec::new() };
    // Even spheres of the smallest diameter of any species could not fit: refused before
    // anything is drawn or allocated (a count of 1e12 would otherwise ask for terabytes).
    let d_min = species.iter().map(|s| s.sizes.min_diameter).fold(f64::INFINITY, f64::min);
    let least = fill.count as f64 * std::f64::consts::PI / 6.0 * d_min.powi(3);
    if least.is_nan() || least > 0.4 * volume {
        return Err(Error::FillImpossible {
            requested: fill.count,
            available: 0,
            reason: format!(
                "at random: even at the smallest diameter ({d_min:.3e} m) their volume {least:.3e} m³ is more than \
                 40 % of the fill region's {volume:.3e} m³ (random loose fills jam near 38 %)"
            ),
        });
    }
    // As for a lattice: no fill of more particles than any fill may list, however large
    // the container (the particles alone would take over 10 GB).
    if fill.count as f64 > MAX_ENUMERATED_SITES {
        return Err(Error::FillImpossible {
            requested: fill.count,
            available: 0,
            reason: format!("at random: more than {MAX_ENUMERATED_SITES:e} particles in one fill"),
        });
    }
    before_listing()?;
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut out: Vec<ParticleInit> = (0..fill.count)
        .map(|_| {
            let (k, d) = draw_species_and_size(&cdf, species, &mut rng);
            ParticleInit::at_rest(Vec3::zeros(), 0.5 * d).with_species(k)
        })
        .collect();
    let solid: f64 = out.iter().map(|q| 4.0 / 3.0 * std::f64::consts::PI * q.radius.powi(3)).sum();
    if solid.is_nan() || solid > 0.4 * volume {
        return Err(Error::FillImpossible {
            requested: fill.count,
            available: 0,
            reason: format!(
                "at random: their volume {solid:.3e} m³ is more than 40 % of the fill region's {volume:.3e} m³ (random \
                 loose fills jam near 38 %)"
            ),
        });
    }
    // Largest first: they are the hardest to place.
    let mut order: Vec<usize> = (0..out.len()).collect();
    order.sort_by(|&a, &b| out[b].radius.total_cmp(&out[a].radius).then(a.cmp(&b)));
    // A hash grid of cell d_max over the region, for the overlap test.
    let cell = d_max;
    let dims: [i64; 3] = std::array::from_fn(|a| ((extent[a] / cell).floor() as i64).max(1));
    let period = geometry.period();
    let key = |x: &Vec3| -> [i64; 3] {
        std::array::from_fn(|a| (((x[a] - region.min[a]) / cell).floor() as i64).clamp(0, dims[a] - 1))
    };
    let mut grid: std::collections::HashMap<[i64; 3], Vec<u32>> = std::collections::HashMap::new();
    let clock = crate::geometry::WallClock::default();
    let mut placed = 0usize;
    let mut budget = RANDOM_FILL_MEAN_TRIES.saturating_mul(fill.count).saturating_add(RANDOM_FILL_TRIES);
    for &i in &order {
        let r = out[i].radius;
        let mut found = None;
        // Tries that land outside the container or on a wall cost the per-particle limit
        // only; those that reach the overlap test also count against the fill's budget.
        let mut used = 0;
        for _ in 0..RANDOM_FILL_TRIES {
            if used == budget {
                break;
            }
            let x = Vec3::from_fn(|a, _| rng.random_range(region.min[a]..region.max[a]));
            if !geometry.contains(&x) {
                continue;
            }
            let mut touches_wall = false;
            geometry.wall_contacts(&x, r, &clock, |_| touches_wall = true);
            if touches_wall {
                continue;
            }
            used += 1;
            let k = key(&x);
            let mut free = true;
            'cells: for dx in -1..=1 {
                for dy in -1..=1 {
                    for dz in -1..=1 {
                        let mut c = [k[0] + dx, k[1] + dy, k[2] + dz];
                        // Along a periodic axis the grid closes on itself (when the region
                        // spans the period).
                        if period.is_some() && (c[2] < 0 || c[2] >= dims[2]) {
                            c[2] = c[2].rem_euclid(dims[2]);
                        }
                        let Some(list) = grid.get(&c) else { continue };
                        for &j in list {
                            let q = &out[j as usize];
                            let d = geometry.min_image(x - q.position);
                            if d.norm_squared() < (r + q.radius) * (r + q.radius) {
                                free = false;
                                break 'cells;
                            }
                        }
                    }
                }
            }
            if free {
                found = Some(x);
                break;
            }
        }
        let spent = found.is_none() && used == budget;
        budget -= used;
        let Some(x) = found else {
            return Err(Error::FillImpossible {
                requested: fill.count,
                available: placed,
                reason: format!(
                    "at random in the fill region: no free place for particle {placed} (diameter {} m) in {} tries{}; \
                     enlarge the region or fill fewer particles",
                    2.0 * r,
                    RANDOM_FILL_TRIES,
                    if spent {
                        format!(" (the fill's {RANDOM_FILL_MEAN_TRIES} tries per particle are spent: it is jamming)")
                    } else {
                        String::new()
                    }
                ),
            });
        };
        out[i].position = x;
        grid.entry(key(&x)).or_default().push(i as u32);
        placed += 1;
    }
    for q in &mut out {
        q.velocity = draw_velocity(fill.speed, &mut rng);
    }
    remove_mean_momentum(&mut out, species);
    Ok(out)
}

/// The largest diameter any species draws, m.
fn max_diameter(species: &[Species]) -> f64 {
    species.iter().map(|s| s.sizes.max_diameter * s.bounding_factor()).fold(0.0, f64::max)
}

/// A fill refused for want of a container.
fn in_free_space(fill: &Fill) -> Error {
    Error::FillImpossible { requested: fill.count, available: 0, reason: "in free space (no container to fill)".into() }
}

/// One particle's species and diameter (m): the species from `cdf` (empty for one species,
/// which draws nothing, so a one-species fill's stream is that of drumdem before species),
/// then the diameter from its size distribution.
fn draw_species_and_size(cdf: &[f64], species: &[Species], rng: &mut ChaCha8Rng) -> (u16, f64) {
    let k = if cdf.is_empty() {
        0
    } else {
        let u: f64 = rng.random();
        cdf.iter().position(|&c| u < c).unwrap_or(cdf.len() - 1)
    };
    let d = species[k].sizes.sample(rng);
    // A clump's bounding sphere is placed (spheres draw the same bits as before).
    (k as u16, if species[k].shape.is_some() { d * species[k].bounding_factor() } else { d })
}

/// A velocity with each component uniform in `[−speed, speed]` (m/s); zero, drawing nothing,
/// for `speed` 0.
fn draw_velocity(speed: f64, rng: &mut ChaCha8Rng) -> Vec3 {
    let mut v = Vec3::zeros();
    if speed > 0.0 {
        for c in v.iter_mut() {
            *c = rng.random_range(-speed..=speed);
        }
    }
    v
}

/// Refuses a fill speed bound that is not finite or too large to sample.
fn check_speed(fill: &Fill) -> Result<()> {
    check_finite("fill speed", fill.speed)?;
    // Above a quarter of f64::MAX the width of the sampling range (2 × speed) overflows.
    if !(0.0..=f64::MAX / 4.0).contains(&fill.speed) {
        return Err(Error::OutOfRange { name: "fill speed", value: fill.speed, range: "[0, f64::MAX / 4]" });
    }
    Ok(())
}

/// Removes the mean momentum exactly (mass-weighted mean velocity).
fn remove_mean_momentum(out: &mut [ParticleInit], species: &[Species]) {
    let (mut p, mut m) = (Vec3::zeros(), 0.0);
    for q in out.iter() {
        let mi = sphere_mass(species[usize::from(q.species)].density, q.radius);
        p += q.velocity * mi;
        m += mi;
    }
    let vmean = p / m;
    for q in out.iter_mut() {
        q.velocity -= vmean;
    }
}

/// Generates the paper's initial state: lattice sites in `geometry`, sizes from `sizes`,
/// velocities uniform per component with zero net momentum. Deterministic in `seed`.
fn lattice_fill<G: Geometry>(
    geometry: &G,
    fill: &Fill,
    species: &[Species],
    gravity: &Vec3,
    seed: u64,
    before_listing: impl FnOnce() -> Result<()>,
) -> Result<Vec<ParticleInit>> {
    let d_max = max_diameter(species);
    let r_max = 0.5 * d_max;
    let spacing = fill.spacing.unwrap_or(1.05 * d_max);
    check_positive("fill spacing", spacing)?;
    check_speed(fill)?;
    if spacing < d_max {
        return Err(Error::OutOfRange { name: "fill spacing", value: spacing, range: "[largest diameter, inf)" });
    }
    // The geometry lists every site before the lowest are taken. Decide from the container's
    // extent and the spacing, before anything is listed or allocated, (1) that the fill cannot
    // fit: a lattice of this spacing has at most `box_sites` sites in the bounding box; (2)
    // that listing the sites would take too much memory: a lattice far larger than the fill
    // (tiny particles in a large container), or more than MAX_ENUMERATED_SITES sites in all.
    // The count is of the bounding box's sites, about 1.3× a drum's.
    if let Some(b) = geometry.bounds() {
        let extent = b.max - b.min;
        let box_sites: f64 = (0..3).map(|a| (extent[a] / spacing).floor() + 1.0).product();
        if fill.count as f64 > box_sites {
            return Err(Error::FillImpossible {
                requested: fill.count,
                available: if box_sites < usize::MAX as f64 { box_sites as usize } else { usize::MAX },
                reason: format!("at most, in the container's bounding box at spacing {spacing} m"),
            });
        }
        let limit = (MAX_LATTICE_SITES as f64).max(SITES_PER_PARTICLE * fill.count as f64).min(MAX_ENUMERATED_SITES);
        if box_sites > limit {
            return Err(Error::OutOfRange {
                name: "lattice sites of the fill (container extent / fill spacing, per axis, multiplied)",
                value: box_sites,
                range: "[0, min(1e8, max(2e7, 8 × count))]: choose a larger fill spacing or diameter, or place the \
                        particles yourself",
            });
        }
    }
    before_listing()?;
    let sites = geometry.lattice_sites(spacing, r_max, gravity).ok_or_else(|| in_free_space(fill))?;
    if sites.len() < fill.count {
        return Err(Error::FillImpossible {
            requested: fill.count,
            available: sites.len(),
            reason: format!("in the container at spacing {spacing} m"),
        });
    }
    // One species draws nothing (the stream, and so the fill, of a one-species scene is that
    // of drumdem before species); several draw the species of each site first.
    let cdf = if species.len() > 1 { species_cdf(species)? } else { Vec::new() };
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut out: Vec<ParticleInit> = sites[..fill.count]
        .iter()
        .map(|&x| {
            let (k, d) = draw_species_and_size(&cdf, species, &mut rng);
            let v = draw_velocity(fill.speed, &mut rng);
            ParticleInit::at_rest(x, 0.5 * d).with_velocity(v).with_species(k)
        })
        .collect();
    remove_mean_momentum(&mut out, species);
    Ok(out)
}
