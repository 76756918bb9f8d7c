//! Mixing and segregation measures: the Lacey mixing index, a radial segregation index and
//! the axial concentration profile of each species, as functions of the particles and as an
//! observer ([`MixingLog`]) that writes them to CSV as a run goes.
//!
//! All three count particles (not volume): the concentration of species `a` in a sampling
//! cell is the number fraction of its particles there.
//!
//! ```
//! use drumdem::mixing::{Lacey, radial_segregation};
//! use drumdem::prelude::*;
//!
//! let small = SizeDistribution::monodisperse(2e-3);
//! let large = SizeDistribution::monodisperse(4e-3);
//! let sim = SimulationBuilder::new()
//!     .geometry(Drum::periodic(0.03, 0.02, 0.0))
//!     .species(Species::new("small", 2500.0, small).volume_fraction(0.5))
//!     .species(Species::new("large", 2500.0, large).volume_fraction(0.5))
//!     .fill(Fill::poured(600))
//!     .dt(5e-6) // the 2 mm spheres' collision time is 0.23 ms
//!     .threads(1)
//!     .build()?;
//! // Cells of 10 mm, counting only those that hold at least 10 particles.
//! let m = Lacey::new(0, 0.01)?.min_per_cell(10).index(sim.particles())?;
//! assert!(m.index > 0.5, "a random fill is well mixed: M = {}", m.index);
//! let s = radial_segregation(sim.particles(), 0).unwrap();
//! assert!(s.abs() < 0.2, "and not radially segregated: {s}");
//! # Ok::<(), drumdem::Error>(())
//! ```

use std::collections::BTreeMap;
use std::path::PathBuf;

use crate::error::{Error, Result};
use crate::math::time_text;
use crate::particles::Particles;
use crate::simulation::{Frame, Observer};

/// The Lacey mixing index `M = (σ₀² − σ²) / (σ₀² − σ_r²)` of one species over a grid of
/// cubic sampling cells (Lacey 1954).
///
/// With `p` the number fraction of species `a` among all particles in counted cells, `c_k`
/// its fraction in cell `k` holding `n_k` particles, and `n̄` the mean `n_k`:
/// `σ² = Σ n_k (c_k − p)² / Σ n_k` (weighted by count, so that a random mixture's expected
/// `σ²` is exactly `σ_r² = p(1 − p)/n̄`), `σ₀² = p(1 − p)` (fully segregated). M is 0 for
/// fully segregated cells and about 1 for a random mixture (it scatters about 1 by roughly
/// `√(2/cells)`).
///
/// Cells are the cubes `[i·s, (i+1)·s)` of edge `s` along x, y and z (positions as stored:
/// periodic z wrapped into the cell). Only cells holding at least
/// [`Lacey::min_per_cell`] particles count (default 10): the cells cut by the bed's free
/// surface or the shell hold few particles and would only add noise. A cell size for which
/// the counted cells hold less than half of the particles is refused: choose a larger one
/// ([`Lacey::cell_for`] suggests one).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Lacey {
    species: u16,
    cell: f64,
    min_per_cell: usize,
}

/// One evaluation of the Lacey index ([`Lacey::index`]).
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub struct LaceyIndex {
    /// The index M.
    pub index: f64,
    /// Cells counted.
    pub cells: usize,
    /// Mean particles per counted cell, n̄.
    pub mean_per_cell: f64,
    /// Number fraction of the species in the counted cells, p.
    pub fraction: f64,
    /// Particles in counted cells.
    pub counted: usize,
}

impl Lacey {
    /// The index of species `species` over cubic cells of edge `cell` (m, finite, > 0).
    pub fn new(species: u16, cell: f64) -> Result<Self> {
        crate::error::check_positive("Lacey cell size (m)", cell)?;
        Ok(Lacey { species, cell, min_per_cell: 10 })
    }

    /// The same with cells counted only when they hold at least `n` particles (`n ≥ 2`;
    /// smaller values are raised to 2).
    pub fn min_per_cell(mut self, n: usize) -> Self {
        self.min_per_cell = n.max(2);
        self
    }

    /// A cell edge (m) that holds about `per_cell` particles of the bed: the cube of
    /// `per_cell` mean particle volumes at 60 % solid fraction.
    pub fn cell_for(p: &Particles, per_cell: usize) -> f64 {
        let n = p.len().max(1) as f64;
        let mean_volume: f64 = p.radii().iter().map(|r| 4.0 / 3.0 * std::f64::consts::PI * r * r * r).sum::<f64>() / n;
        (per_cell as f64 * mean_volume / 0.6).cbrt()
    }

    /// The cell edge, m.
    pub fn cell(&self) -> f64 {
        self.cell
    }

    /// Evaluates the index for the particles `p`.
    ///
    /// Refused ([`Error::OutOfLimit`]): naming the cell size, for fewer than 2 counted cells
    /// or counted cells that hold less than half of the particles; naming the tracked
    /// species' fraction, range (0, 1), for no particle of the species, or only particles of
    /// it, in the counted cells (the index is undefined).
    pub fn index(&self, p: &Particles) -> Result<LaceyIndex> {
        let mut cells: BTreeMap<[i64; 3], (usize, usize)> = BTreeMap::new();
        for (x, &s) in p.positions().iter().zip(p.species()) {
            let key: [i64; 3] = std::array::from_fn(|a| (x[a] / self.cell).floor() as i64);
            let e = cells.entry(key).or_default();
            e.0 += 1;
            e.1 += usize::from(s == self.species);
        }
        let counted: Vec<(usize, usize)> = cells.values().copied().filter(|&(n, _)| n >= self.min_per_cell).collect();
        let total: usize = counted.iter().map(|c| c.0).sum();
        let too_few = |why: String| Error::OutOfLimit { name: "Lacey cell size (m)", value: self.cell, range: why };
        if counted.len() < 2 || 2 * total < p.len() {
            return Err(too_few(format!(
                "a size whose cells holding at least {} particles hold half of the {} particles or more, and are at \
                 least 2: here {} such cells hold {}; choose a larger cell (Lacey::cell_for suggests {:.3e} m for 30 \
                 per cell)",
                self.min_per_cell,
                p.len(),
                counted.len(),
                total,
                Self::cell_for(p, 30)
            )));
        }
        let of_species: usize = counted.iter().map(|c| c.1).sum();
        let frac = of_species as f64 / total as f64;
        if of_species == 0 || of_species == total {
            return Err(Error::OutOfLimit {
                name: "Lacey: fraction of the counted particles of the tracked species",
                value: frac,
                range: format!(
                    "(0, 1): the counted cells hold {of_species} of {total} particles of species {}, so the index \
                     is undefined (no cell size changes that)",
                    self.species
                ),
            });
        }
        let var: f64 = counted
            .iter()
            .map(|&(n, a)| {
                let c = a as f64 / n as f64;
                n as f64 * (c - frac) * (c - frac)
            })
            .sum::<f64>()
            / total as f64;
        let mean = total as f64 / counted.len() as f64;
        let s0 = frac * (1.0 - frac);
        let sr = s0 / mean;
        Ok(LaceyIndex {
            index: (s0 - var) / (s0 - sr),
            cells: counted.len(),
            mean_per_cell: mean,
            fraction: frac,
            counted: total,
        })
    }
}

/// Radial segregation of species `species` in the drum's cross-section:
/// `S = 1 − ⟨d⟩_s / ⟨d⟩`, where `d` is a particle's distance in the x–y plane from the
/// centroid of all particles' centres (the bed's centre), `⟨d⟩_s` its mean over the species
/// and `⟨d⟩` over all particles. S is about 0 for a mixed bed, positive when the species
/// gathers in the bed's core (the small particles of a rotating drum, Khakhar, McCarthy &
/// Ottino 1997), negative when it gathers at the periphery; at most 1. `None` when the
/// species has no particle or all particles sit at the centroid.
pub fn radial_segregation(p: &Particles, species: u16) -> Option<f64> {
    let n = p.len();
    if n == 0 {
        return None;
    }
    let (cx, cy) = p.positions().iter().fold((0.0, 0.0), |(a, b), x| (a + x.x, b + x.y));
    let (cx, cy) = (cx / n as f64, cy / n as f64);
    let (mut all, mut own, mut count) = (0.0, 0.0, 0usize);
    for (x, &s) in p.positions().iter().zip(p.species()) {
        let d = ((x.x - cx).powi(2) + (x.y - cy).powi(2)).sqrt();
        all += d;
        if s == species {
            own += d;
            count += 1;
        }
    }
    if count == 0 || all == 0.0 {
        return None;
    }
    Some(1.0 - (own / count as f64) / (all / n as f64))
}

/// The axial concentration profile: `bins` equal slices of `[z_min, z_max)` (m; positions as
/// stored, so periodic z is wrapped), and in each the number fraction of each species
/// `0..species` (a row per slice; a slice without particles gives NaN fractions).
/// Particles outside the range are left out.
pub fn axial_profile(p: &Particles, species: u16, bins: usize, z_min: f64, z_max: f64) -> Result<Vec<Vec<f64>>> {
    check_profile(species.max(1), bins, z_min, z_max)?;
    Ok(profile_body(p, usize::from(species.max(1)), bins, z_min, z_max))
}

/// Most cells (species × bins) an axial profile may count in: about 80 MB of counters.
const MAX_PROFILE_CELLS: usize = 10_000_000;

fn check_profile(species: u16, bins: usize, z_min: f64, z_max: f64) -> Result<()> {
    if !(z_min.is_finite() && z_max.is_finite() && z_min < z_max) {
        return Err(Error::OutOfLimit {
            name: "axial profile start (m)",
            value: z_min,
            range: format!("a finite range below its end, {z_max} m"),
        });
    }
    if bins == 0 || bins > 1_000_000 {
        return Err(Error::OutOfRange { name: "axial profile bins", value: bins as f64, range: "[1, 1e6]" });
    }
    if usize::from(species) * bins > MAX_PROFILE_CELLS {
        return Err(Error::OutOfLimit {
            name: "axial profile bins",
            value: bins as f64,
            range: format!(
                "[1, {}] for {species} species (at most {MAX_PROFILE_CELLS:e} species × bins)",
                MAX_PROFILE_CELLS / usize::from(species)
            ),
        });
    }
    Ok(())
}

fn profile_body(p: &Particles, k: usize, bins: usize, z_min: f64, z_max: f64) -> Vec<Vec<f64>> {
    let mut counts = vec![vec![0usize; k]; bins];
    let width = (z_max - z_min) / bins as f64;
    for (x, &s) in p.positions().iter().zip(p.species()) {
        let b = ((x.z - z_min) / width).floor();
        if b >= 0.0 && b < bins as f64 && usize::from(s) < k {
            counts[b as usize][usize::from(s)] += 1;
        }
    }
    counts
        .into_iter()
        .map(|c| {
            let n: usize = c.iter().sum();
            c.iter().map(|&a| if n == 0 { f64::NAN } else { a as f64 / n as f64 }).collect()
        })
        .collect()
}

/// An observer that records, at each call, the Lacey index of one species, the radial
/// segregation index of each species and the axial profile, and writes them as CSV:
///
/// - `mixing.csv`: `time_s,lacey,lacey_cells,lacey_mean_per_cell,radial_0,radial_1,...`
///   (`lacey` is empty when the index is undefined at that moment: see [`Lacey::index`]);
/// - `axial_profile.csv`: `time_s,bin,z_m,fraction_0,fraction_1,...`, one row per slice.
///
/// Both are rewritten whole at each call, through a temporary file and a rename
/// ([`crate::fs`]), so a reader never sees half a file. A write that fails stops the run by
/// default (the step returns the error, [`crate::simulation::OutputFailure::Stop`]);
/// [`MixingLog::on_failure`]`(`[`crate::simulation::OutputFailure::Warn`]`)` prints the first failure and
/// goes on. The first is kept in [`MixingLog::error`]. Rows are kept across a restart
/// ([`Observer::save`]).
///
/// ```
/// use drumdem::mixing::{Lacey, MixingLog};
/// use drumdem::prelude::*;
///
/// let dir = std::env::temp_dir().join(format!("drumdem-doc-mixing-{}", std::process::id()));
/// let mut sim = SimulationBuilder::new()
///     .geometry(Drum::periodic(0.03, 0.02, rpm(10.0)))
///     .species(Species::new("a", 2500.0, SizeDistribution::monodisperse(3e-3)))
///     .species(Species::new("b", 2500.0, SizeDistribution::monodisperse(3e-3)))
///     .fill(Fill::lattice(300))
///     .threads(1)
///     .build()?;
/// let log = MixingLog::new(Lacey::new(0, 0.012)?.min_per_cell(5), 2, 4, (0.0, 0.02))?.with_csv(&dir)?;
/// let id = sim.attach(100, log)?;
/// sim.run_steps(200)?;
/// let log = sim.observer::<MixingLog>(id).unwrap();
/// assert_eq!(log.rows().len(), 3);
/// assert!(dir.join("mixing.csv").exists() && dir.join("axial_profile.csv").exists());
/// # std::fs::remove_dir_all(&dir)?;
/// # Ok::<(), drumdem::Error>(())
/// ```
#[derive(Debug)]
pub struct MixingLog {
    lacey: Lacey,
    species: u16,
    bins: usize,
    z_range: (f64, f64),
    dir: Option<PathBuf>,
    rows: Vec<MixingRow>,
    profiles: Vec<(f64, Vec<Vec<f64>>)>,
    error: Option<String>,
    policy: crate::simulation::OutputFailure,
    /// A failure not yet taken by the simulation.
    pending: Option<Error>,
}

/// One row of a [`MixingLog`].
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct MixingRow {
    /// Simulated time, s.
    pub time: f64,
    /// The Lacey index, or `None` where undefined.
    pub lacey: Option<LaceyIndex>,
    /// The radial segregation index of each species (NaN where undefined).
    pub radial: Vec<f64>,
}

impl MixingLog {
    /// A log of `lacey`, the radial index of species `0..species`, and an axial profile of
    /// `bins` slices over `z_range` (m).
    pub fn new(lacey: Lacey, species: u16, bins: usize, z_range: (f64, f64)) -> Result<Self> {
        if species == 0 {
            return Err(Error::OutOfRange { name: "species in a mixing log", value: 0.0, range: "[1, 65535]" });
        }
        check_profile(species, bins, z_range.0, z_range.1)?;
        Ok(MixingLog {
            lacey,
            species,
            bins,
            z_range,
            dir: None,
            rows: Vec::new(),
            profiles: Vec::new(),
            error: None,
            policy: crate::simulation::OutputFailure::Stop,
            pending: None,
        })
    }

    /// The same, writing `mixing.csv` and `axial_profile.csv` into `dir` (created).
    pub fn with_csv(mut self, dir: impl Into<PathBuf>) -> Result<Self> {
        let dir = dir.into();
        std::fs::create_dir_all(&dir).map_err(|e| Error::io(&dir, e))?;
        self.dir = Some(dir);
        Ok(self)
    }

    /// The rows so far.
    pub fn rows(&self) -> &[MixingRow] {
        &self.rows
    }

    /// The axial profiles so far: (time in s, a row of fractions per slice).
    pub fn profiles(&self) -> &[(f64, Vec<Vec<f64>>)] {
        &self.profiles
    }

    /// The same, with `policy` for a CSV file that cannot be written (default
    /// [`crate::simulation::OutputFailure::Stop`]).
    pub fn on_failure(mut self, policy: crate::simulation::OutputFailure) -> Self {
        self.policy = policy;
        self
    }

    /// The first I/O error met, if any.
    pub fn error(&self) -> Option<&str> {
        self.error.as_deref()
    }

    fn mixing_csv(&self) -> String {
        let mut s = String::from("time_s,lacey,lacey_cells,lacey_mean_per_cell");
        for k in 0..self.species {
            s.push_str(&format!(",radial_{k}"));
        }
        s.push('\n');
        for r in &self.rows {
            match &r.lacey {
                Some(l) => s.push_str(&format!("{},{},{},{}", time_text(r.time), l.index, l.cells, l.mean_per_cell)),
                None => s.push_str(&format!("{},,,", time_text(r.time))),
            }
            for v in &r.radial {
                s.push_str(&format!(",{v}"));
            }
            s.push('\n');
        }
        s
    }

    fn profile_csv(&self) -> String {
        let mut s = String::from("time_s,bin,z_m");
        for k in 0..self.species {
            s.push_str(&format!(",fraction_{k}"));
        }
        s.push('\n');
        let width = (self.z_range.1 - self.z_range.0) / self.bins as f64;
        for (t, rows) in &self.profiles {
            for (b, row) in rows.iter().enumerate() {
                s.push_str(&format!("{},{b},{}", time_text(*t), self.z_range.0 + (b as f64 + 0.5) * width));
                for v in row {
                    s.push_str(&format!(",{v}"));
                }
                s.push('\n');
            }
        }
        s
    }
}

impl Observer for MixingLog {
    fn observe(&mut self, frame: &Frame<'_>) {
        let p = frame.grains;
        let lacey = self.lacey.index(p).ok();
        let radial = (0..self.species).map(|k| radial_segregation(p, k).unwrap_or(f64::NAN)).collect();
        self.rows.push(MixingRow { time: frame.time, lacey, radial });
        if let Ok(profile) = axial_profile(p, self.species, self.bins, self.z_range.0, self.z_range.1) {
            self.profiles.push((frame.time, profile));
        }
        if let Some(dir) = &self.dir {
            let r = crate::fs::write_atomic(dir.join("mixing.csv"), self.mixing_csv().as_bytes())
                .and_then(|()| crate::fs::write_atomic(dir.join("axial_profile.csv"), self.profile_csv().as_bytes()));
            if let Err(e) = r {
                crate::simulation::output_failed(e, self.policy, &mut self.error, &mut self.pending, "mixing CSV");
            }
        }
    }

    fn take_failure(&mut self) -> Option<Error> {
        self.pending.take()
    }

    fn save(&self) -> Option<Vec<u8>> {
        // The rows are re-derived from what is saved: time and the Lacey figures per row,
        // the radial indices, and each profile.
        let mut b = Vec::new();
        let mut put = |v: f64| b.extend_from_slice(&v.to_le_bytes());
        put(self.rows.len() as f64);
        for r in &self.rows {
            put(r.time);
            match &r.lacey {
                Some(l) => [1.0, l.index, l.cells as f64, l.mean_per_cell, l.fraction, l.counted as f64]
                    .into_iter()
                    .for_each(&mut put),
                None => [0.0; 6].into_iter().for_each(&mut put),
            }
            r.radial.iter().copied().for_each(&mut put);
        }
        put(self.profiles.len() as f64);
        for (t, rows) in &self.profiles {
            put(*t);
            rows.iter().flatten().copied().for_each(&mut put);
        }
        Some(b)
    }

    fn load(&mut self, bytes: &[u8]) -> Result<()> {
        let bad = || Error::checkpoint("mixing log: truncated or malformed state");
        if !bytes.len().is_multiple_of(8) {
            return Err(bad());
        }
        let mut it = bytes.chunks_exact(8).map(|c| f64::from_le_bytes(c.try_into().expect("8 bytes")));
        let mut next = || it.next().ok_or_else(bad);
        let count = |v: f64| if (0.0..=1e9).contains(&v) && v.fract() == 0.0 { Ok(v as usize) } else { Err(bad()) };
        let (k, bins) = (usize::from(self.species), self.bins);
        let mut rows = Vec::new();
        for _ in 0..count(next()?)? {
            let time = next()?;
            let f: Vec<f64> = (0..6).map(|_| next()).collect::<Result<_>>()?;
            let lacey = (f[0] == 1.0).then(|| LaceyIndex {
                index: f[1],
                cells: f[2] as usize,
                mean_per_cell: f[3],
                fraction: f[4],
                counted: f[5] as usize,
            });
            let radial = (0..k).map(|_| next()).collect::<Result<_>>()?;
            rows.push(MixingRow { time, lacey, radial });
        }
        let mut profiles = Vec::new();
        for _ in 0..count(next()?)? {
            let t = next()?;
            let mut slices = Vec::with_capacity(bins);
            for _ in 0..bins {
                slices.push((0..k).map(|_| next()).collect::<Result<Vec<f64>>>()?);
            }
            profiles.push((t, slices));
        }
        if next().is_ok() {
            return Err(bad());
        }
        self.rows = rows;
        self.profiles = profiles;
        Ok(())
    }
}
