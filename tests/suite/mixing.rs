//! Mixing and segregation measures on beds built by hand: the Lacey index is 0 for a fully
//! segregated bed and about 1 for a random mixture; the radial index sees a core; the axial
//! profile sees bands; bad settings are refused by name.

use drumdem::mixing::{Lacey, MixingLog, axial_profile, radial_segregation};
use drumdem::prelude::*;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

const D: f64 = 3e-3;
const SPACING: f64 = 3.2e-3;

/// A still, unconnected lattice of `nx × ny × nz` spheres, the species of each site given by
/// `species(ix, iy, iz)`.
fn lattice(nx: usize, ny: usize, nz: usize, mut species: impl FnMut(usize, usize, usize) -> u16) -> Particles {
    let mut inits = Vec::new();
    for ix in 0..nx {
        for iy in 0..ny {
            for iz in 0..nz {
                let x = vec3((ix as f64 + 0.5) * SPACING, (iy as f64 + 0.5) * SPACING, (iz as f64 + 0.5) * SPACING);
                inits.push(ParticleInit::at_rest(x, 0.5 * D).with_species(species(ix, iy, iz)).with_density(2500.0));
            }
        }
    }
    let sim = SimulationBuilder::new()
        .geometry(FreeSpace)
        .gravity(Vec3::zeros())
        .add_particles(inits)
        .threads(1)
        .build()
        .unwrap();
    sim.particles().clone()
}

/// Cells of four lattice spacings: 64 sites each.
const CELL: f64 = 4.0 * SPACING;

#[test]
fn lacey_is_zero_for_a_fully_segregated_bed() {
    // Species 0 fills the first 8 columns along x (two whole cells), species 1 the rest.
    let p = lattice(20, 16, 8, |ix, _, _| u16::from(ix >= 8));
    let m = Lacey::new(0, CELL).unwrap().index(&p).unwrap();
    assert_eq!(m.cells, 5 * 4 * 2);
    assert!((m.mean_per_cell - 64.0).abs() < 1e-12);
    assert!(m.index.abs() < 1e-12, "M = {}", m.index);
    // Split mid-cell, it is no longer fully segregated at this scale, but still far from 1.
    let p = lattice(20, 16, 8, |ix, _, _| u16::from(ix >= 10));
    let m = Lacey::new(0, CELL).unwrap().index(&p).unwrap();
    assert!(m.index > 0.0 && m.index < 0.3, "M = {}", m.index);
}

#[test]
fn lacey_is_about_one_for_a_random_mixture() {
    let mut sum = 0.0;
    let seeds = 8;
    for seed in 0..seeds {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        // A third of the sites species 0, at random.
        let p = lattice(40, 40, 8, |_, _, _| u16::from(rng.random::<f64>() >= 1.0 / 3.0));
        let m = Lacey::new(0, CELL).unwrap().index(&p).unwrap();
        assert_eq!(m.cells, 200);
        // Scatter about 1 of about √(2/200) = 0.1.
        assert!((m.index - 1.0).abs() < 0.35, "seed {seed}: M = {}", m.index);
        sum += m.index;
    }
    let mean = sum / seeds as f64;
    assert!((mean - 1.0).abs() < 0.1, "mean M over {seeds} random beds = {mean}");
}

#[test]
fn lacey_refuses_cells_that_hold_too_few() {
    let p = lattice(10, 10, 4, |ix, _, _| u16::from(ix % 2 == 0));
    // One site per cell: no cell reaches 10.
    let e = Lacey::new(0, SPACING).unwrap().index(&p).unwrap_err().to_string();
    assert!(e.contains("Lacey cell size") && e.contains("at least 10 particles"), "{e}");
    assert!(Lacey::new(0, 0.0).unwrap_err().to_string().contains("Lacey cell size"));
    assert!(Lacey::new(0, f64::NAN).is_err());
    // Only one species present: undefined, and said so.
    let one = lattice(8, 8, 4, |_, _, _| 1);
    let e = Lacey::new(0, CELL).unwrap().index(&one).unwrap_err().to_string();
    assert!(e.contains("undefined"), "{e}");
}

#[test]
fn radial_index_sees_a_core() {
    let (n, c) = (24usize, 12.0 * SPACING);
    let core = |ix: usize, iy: usize| {
        let (x, y) = ((ix as f64 + 0.5) * SPACING - c, (iy as f64 + 0.5) * SPACING - c);
        x * x + y * y < (5.0 * SPACING).powi(2)
    };
    // Species 0 in the core, species 1 around it.
    let p = lattice(n, n, 4, |ix, iy, _| u16::from(!core(ix, iy)));
    let s0 = radial_segregation(&p, 0).unwrap();
    let s1 = radial_segregation(&p, 1).unwrap();
    assert!(s0 > 0.4 && s1 < 0.0, "core {s0}, periphery {s1}");
    // Mixed at random: about 0.
    let mut rng = ChaCha8Rng::seed_from_u64(9);
    let p = lattice(n, n, 4, |_, _, _| u16::from(rng.random::<f64>() < 0.5));
    let s = radial_segregation(&p, 0).unwrap();
    assert!(s.abs() < 0.05, "{s}");
    assert!(radial_segregation(&p, 7).is_none());
}

#[test]
fn axial_profile_sees_bands() {
    // Bands of 4 layers: species 0, 1, 0, 1 along z.
    let p = lattice(6, 6, 16, |_, _, iz| u16::from((iz / 4) % 2 == 1));
    let prof = axial_profile(&p, 2, 4, 0.0, 16.0 * SPACING).unwrap();
    for (b, row) in prof.iter().enumerate() {
        let want = if b % 2 == 0 { [1.0, 0.0] } else { [0.0, 1.0] };
        assert_eq!(row.as_slice(), want.as_slice(), "slice {b}");
    }
    assert!(axial_profile(&p, 2, 0, 0.0, 1.0).unwrap_err().to_string().contains("bins"));
    assert!(axial_profile(&p, 2, 4, 1.0, 0.0).unwrap_err().to_string().contains("axial profile"));
}

#[test]
fn mixing_log_writes_csv_and_survives_a_restart() {
    let dir = std::env::temp_dir().join(format!("drumdem-mixing-{}", std::process::id()));
    let build = || {
        SimulationBuilder::new()
            .geometry(Drum::periodic(0.03, 0.02, rpm(20.0)))
            .species(Species::new("small", 2500.0, SizeDistribution::monodisperse(2.5e-3)).volume_fraction(0.5))
            .species(Species::new("large", 2500.0, SizeDistribution::monodisperse(3.5e-3)).volume_fraction(0.5))
            .fill(Fill::lattice(300))
            .threads(1)
            .build()
            .unwrap()
    };
    let log = || MixingLog::new(Lacey::new(0, 0.01).unwrap().min_per_cell(5), 2, 5, (0.0, 0.02)).unwrap();
    let mut a = build();
    let id = a.attach(200, log().with_csv(&dir).unwrap()).unwrap();
    a.run_steps(400).unwrap();
    let ckpt = dir.join("run.ckpt");
    a.save_checkpoint(&ckpt).unwrap();
    a.run_steps(400).unwrap();
    let rows = a.observer::<MixingLog>(id).unwrap().rows().to_vec();
    assert_eq!(rows.len(), 5);
    assert!(rows.iter().all(|r| r.lacey.is_some() && r.radial.len() == 2), "{rows:?}");
    let csv = std::fs::read_to_string(dir.join("mixing.csv")).unwrap();
    assert_eq!(csv.lines().count(), 6);
    assert!(csv.starts_with("time_s,lacey,lacey_cells,lacey_mean_per_cell,radial_0,radial_1\n"));
    let prof = std::fs::read_to_string(dir.join("axial_profile.csv")).unwrap();
    assert_eq!(prof.lines().count(), 1 + 5 * 5);
    // Restored mid-run, the log continues with the same rows.
    let mut b = build();
    let idb = b.attach(200, log()).unwrap();
    b.restore_checkpoint(&ckpt).unwrap();
    b.run_steps(400).unwrap();
    assert_eq!(b.observer::<MixingLog>(idb).unwrap().rows(), rows.as_slice());
    std::fs::remove_dir_all(&dir).unwrap();
}
