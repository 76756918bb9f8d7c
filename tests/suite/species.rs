//! Species: a fill of several species with their own sizes and densities, a contact law per
//! species pair, species through checkpoints and the data reader, and errors that name the
//! species or pair.

use drumdem::contact::{PairTable, evaluate_pair};
use drumdem::prelude::*;

fn mixture() -> SimulationBuilder<LinearSpringDashpot, Drum<Capped>> {
    SimulationBuilder::new()
        .geometry(Drum::capped(0.04, 0.04, rpm(10.0)))
        .species(Species::new("small", 2500.0, SizeDistribution::monodisperse(2e-3)).volume_fraction(0.5))
        .species(Species::new("large heavy", 7800.0, SizeDistribution::uniform_spread(4e-3, 0.05)).volume_fraction(0.5))
        .fill(Fill::lattice(900))
        .dt(5e-6) // the 2 mm beads' collision time is 2.3e-4 s
        .seed(4)
        .threads(1)
}

#[test]
fn a_fill_draws_each_species_with_its_sizes_density_and_volume_share() {
    let sim = mixture().build().unwrap();
    let p = sim.particles();
    let (mut vol, mut count) = ([0.0; 2], [0usize; 2]);
    for i in 0..p.len() {
        let s = usize::from(p.species()[i]);
        let r = p.radii()[i];
        count[s] += 1;
        vol[s] += r.powi(3);
        let rho = [2500.0, 7800.0][s];
        let m = rho * 4.0 / 3.0 * std::f64::consts::PI * r.powi(3);
        assert!((p.masses()[i] / m - 1.0).abs() < 1e-14);
        if s == 0 {
            assert_eq!(r, 1e-3);
        } else {
            assert!((1.9e-3..=2.1e-3).contains(&r), "{r}");
        }
    }
    // Equal volumes: about 8 small particles per large one; the volume shares are 50/50
    // within the sampling noise of 900 draws (a few per cent).
    let share = vol[0] / (vol[0] + vol[1]);
    assert!((share - 0.5).abs() < 0.08, "small share of the volume {share}, counts {count:?}");
    assert!(count[0] > 6 * count[1], "{count:?}");
}

#[test]
fn a_one_species_fill_is_the_fill_without_species() {
    // The same settings given as one species or as density and sizes: the same bits.
    let a = SimulationBuilder::new()
        .geometry(Drum::periodic(0.02, 0.03, rpm(10.0)))
        .density(2600.0)
        .sizes(SizeDistribution::uniform_spread(3e-3, 0.05))
        .fill(Fill::lattice(150))
        .seed(2)
        .threads(1);
    let b = SimulationBuilder::new()
        .geometry(Drum::periodic(0.02, 0.03, rpm(10.0)))
        .species(Species::new("only", 2600.0, SizeDistribution::uniform_spread(3e-3, 0.05)))
        .fill(Fill::lattice(150))
        .seed(2)
        .threads(1);
    let (mut a, mut b) = (a.build().unwrap(), b.build().unwrap());
    a.run_steps(100).unwrap();
    b.run_steps(100).unwrap();
    assert_eq!(a.state_hash(), b.state_hash());
}

#[test]
fn the_pair_table_gives_each_pair_its_law() {
    let base = LinearSpringDashpot::table1();
    let soft = LinearSpringDashpot { kn: 200.0, ..base };
    let table = PairTable::new(2, base).pair(0, 1, soft);
    let m = 3.5e-5;
    let r = 1.5e-3;
    let body =
        |x: f64, v: f64, s: u16| Body::new(vec3(x, 0.0, 0.0), vec3(v, 0.0, 0.0), Vec3::zeros(), r, m).with_species(s);
    for (si, sj, law) in [(0, 0, base), (0, 1, soft), (1, 0, soft), (1, 1, base)] {
        let (a, b) = (body(-r + 1e-5, 0.1, si), body(r - 1e-5, -0.1, sj));
        let got = evaluate_pair(&table, &a, &b, &mut Vec3::zeros(), 1e-5);
        let want = evaluate_pair(&law, &a, &b, &mut Vec3::zeros(), 1e-5);
        assert_eq!(got, want, "pair {si} – {sj}");
    }
    // The pair's own normal stiffness (what a rolling spring is scaled by), not the secant.
    let k = Kinematics::new(vec3(1.0, 0.0, 0.0), 1e-5, vec3(-0.1, 0.0, 0.0), m).with_species(0, 1);
    assert_eq!(table.normal_stiffness(&k), 200.0);
    // The walls' row: species 1 against a wall.
    let table = table.wall(1, soft);
    assert_eq!(*table.get_wall(1), soft);
    assert_eq!(*table.get_wall(0), base);
}

#[test]
fn a_pair_table_runs_a_mixture_and_its_checkpoint_keeps_the_species() {
    let law = PairTable::new(2, LinearSpringDashpot::table1()).pair(
        0,
        1,
        LinearSpringDashpot { mu: 0.3, ..LinearSpringDashpot::table1() },
    );
    let build = || mixture().law(law.clone()).build().unwrap();
    let mut a = build();
    a.run_steps(300).unwrap();
    let bytes = a.checkpoint_bytes();
    let mut b = build();
    b.restore_bytes(&bytes).unwrap();
    assert_eq!(a.particles().species(), b.particles().species());
    a.run_steps(100).unwrap();
    b.run_steps(100).unwrap();
    assert_eq!(a.state_hash(), b.state_hash());
    // The species matter: once the bed has fallen onto itself (0.05 s), the same scene with
    // one law for every pair differs.
    a.run_for(0.05).unwrap();
    let mut c = mixture().build().unwrap();
    c.run_steps(a.steps()).unwrap();
    assert_ne!(a.state_hash(), c.state_hash());
    // And the species reach every stage of the pass alike: a 3-thread team (pairs across
    // blocks) gives the same bits.
    let mut d = mixture().law(law.clone()).threads(3).build().unwrap();
    d.run_steps(a.steps()).unwrap();
    assert_eq!(a.state_hash(), d.state_hash());
}

#[test]
fn errors_name_the_species_or_pair() {
    // A species' bad density names the species and the range.
    let err = SimulationBuilder::new()
        .geometry(Drum::capped(0.04, 0.04, 0.0))
        .species(Species::new("good", 2500.0, SizeDistribution::monodisperse(3e-3)))
        .species(Species::new("lead foam", -1.0, SizeDistribution::monodisperse(3e-3)))
        .fill(Fill::lattice(10))
        .build()
        .unwrap_err()
        .to_string();
    assert!(err.contains("species 1 \"lead foam\"") && err.contains("density") && err.contains("(0, 1e6]"), "{err}");
    // A particle of a species the builder does not define (and no density of its own).
    let err = SimulationBuilder::new()
        .add_particle(ParticleInit::at_rest(Vec3::zeros(), 1e-3).with_species(3))
        .build()
        .unwrap_err()
        .to_string();
    assert!(err.contains("particle 0") && err.contains("species 3"), "{err}");
    // A scene with three species and a table of two.
    let three = |b: SimulationBuilder<PairTable<LinearSpringDashpot>, Drum<Capped>>| {
        b.species(Species::new("a", 2500.0, SizeDistribution::monodisperse(3e-3)))
            .species(Species::new("b", 2500.0, SizeDistribution::monodisperse(3e-3)))
            .species(Species::new("c", 2500.0, SizeDistribution::monodisperse(3e-3)))
            .fill(Fill::lattice(30))
            .build()
    };
    let err = three(
        SimulationBuilder::new()
            .geometry(Drum::capped(0.04, 0.04, 0.0))
            .law(PairTable::new(2, LinearSpringDashpot::table1())),
    )
    .unwrap_err()
    .to_string();
    assert!(err.contains("species 2") && err.contains("pair table"), "{err}");
    // A bad entry names its pair.
    let err = SimulationBuilder::new()
        .law(
            PairTable::new(2, LinearSpringDashpot::table1())
                .wall(1, LinearSpringDashpot { mu: -1.0, ..Default::default() }),
        )
        .add_particle(ParticleInit::at_rest(Vec3::zeros(), 1e-3))
        .build()
        .unwrap_err()
        .to_string();
    assert!(err.contains("species 1 – the walls") && err.contains("mu"), "{err}");
    // A table too large to hold: setting and reading it does not panic (it indexed past its
    // one law), and the build refuses it.
    let big = PairTable::new(5000, LinearSpringDashpot::table1())
        .pair(0, 1, LinearSpringDashpot { mu: 0.1, ..LinearSpringDashpot::table1() })
        .wall(4999, LinearSpringDashpot::table1());
    assert_eq!(big.get(0, 1).mu, LinearSpringDashpot::table1().mu);
    assert_eq!(big.get_wall(4999).mu, LinearSpringDashpot::table1().mu);
    let err = SimulationBuilder::new()
        .law(big)
        .add_particle(ParticleInit::at_rest(Vec3::zeros(), 1e-3))
        .build()
        .unwrap_err()
        .to_string();
    assert!(err.contains("4095"), "{err}");
    // A pair beyond the table.
    let err = SimulationBuilder::new()
        .law(PairTable::new(2, LinearSpringDashpot::table1()).pair(0, 5, LinearSpringDashpot::table1()))
        .add_particle(ParticleInit::at_rest(Vec3::zeros(), 1e-3))
        .build()
        .unwrap_err()
        .to_string();
    assert!(err.contains("pair()") && err.contains("[0, 1]"), "{err}");
    // Density and species together: which one is meant?
    let err = SimulationBuilder::new()
        .density(2000.0)
        .species(Species::new("a", 2500.0, SizeDistribution::monodisperse(3e-3)))
        .add_particle(ParticleInit::at_rest(Vec3::zeros(), 1e-3))
        .build()
        .unwrap_err()
        .to_string();
    assert!(err.contains("density") && err.contains("species"), "{err}");
}

#[test]
fn the_data_reader_keeps_atom_types_and_densities() {
    let text = "LAMMPS data file\n\n3 atoms\n2 atom types\n\nAtoms # sphere\n\n\
                1 1 0.003 2500 0.0 -0.04 0.05\n\
                2 2 0.003 7800 0.0 -0.04 0.06\n\
                3 2 0.002 7000 0.0 -0.04 0.07\n";
    let atoms = drumdem::io::parse_lammps_data(text).unwrap();
    let sim = SimulationBuilder::new()
        .geometry(Drum::periodic(0.05, 0.152, rpm(10.0)))
        .add_particles(atoms.iter().map(|a| a.init))
        .threads(1)
        .build()
        .unwrap();
    let p = sim.particles();
    assert_eq!(p.species(), &[0, 1, 1]);
    for (i, rho) in [2500.0, 7800.0, 7000.0].into_iter().enumerate() {
        let m = rho * 4.0 / 3.0 * std::f64::consts::PI * p.radii()[i].powi(3);
        assert!((p.masses()[i] / m - 1.0).abs() < 1e-14);
    }
}

#[test]
fn a_pair_table_prints_as_older_checkpoints_hold_it() {
    // The scene fingerprint holds the law's Debug text; the field that keeps an oversized
    // request appears only for such a table.
    let law = LinearSpringDashpot::table1_explicit();
    let t = drumdem::contact::PairTable::new(2, law);
    assert_eq!(format!("{t:?}"), format!("PairTable {{ count: 2, laws: {:?}, beyond: None }}", vec![law; 9]));
    let big = format!("{:?}", drumdem::contact::PairTable::new(5000, law));
    assert!(big.starts_with("PairTable { count: 4096, requested: 5000, laws: ["), "{big}");
}
