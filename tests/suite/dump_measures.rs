//! Measures on data that did not come from drumdem: a real LIGGGHTS 3.8.0 dump of the
//! spun-up reference drum (`tests/data/liggghts_slab.dump`, the atoms with z < 0.02 m, 200
//! steps after `peers/data/state_spun_pbc.data`) read with `io::read_dump` into
//! `Particles::new`, against the same bed read from the LAMMPS data file it started from.

use drumdem::io::{parse_dump, read_dump, read_lammps_data};
use drumdem::measure::free_surface;
use drumdem::mixing::Lacey;
use drumdem::prelude::*;

const DUMP: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/liggghts_slab.dump");
const DATA: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/peers/data/state_spun_pbc.data");

#[test]
fn a_liggghts_dump_reads_into_particles_with_its_columns() {
    let s = read_dump(DUMP).unwrap();
    assert_eq!(s.timestep, 200);
    assert_eq!(s.atoms.len(), 1478);
    assert!(s.atoms.windows(2).all(|w| w[0].id < w[1].id), "sorted by id");
    for a in &s.atoms {
        // Table 1's sizes: diameters in [2.85, 3.15] mm; the slab's axial range; the drum's radius.
        assert!((1.425e-3..=1.575e-3).contains(&a.init.radius), "radius {}", a.init.radius);
        assert!((0.0..0.02).contains(&a.init.position.z));
        assert!(a.init.position.x.hypot(a.init.position.y) < 0.05);
        assert_eq!(u32::from(a.init.species) + 1, a.kind);
    }
    // The first atom of the file, as LIGGGHTS wrote it.
    let first = s.atoms.iter().find(|a| a.id == 6).unwrap();
    assert_eq!(first.init.position, vec3(3.342812418998e-02, -3.508774734580e-02, 1.191628462761e-02));
    assert_eq!(first.init.radius, 1.540292683000e-03);
    let p = Particles::new(&s.atoms.iter().map(|a| a.init).collect::<Vec<_>>(), 2500.0).unwrap();
    assert_eq!(p.len(), 1478);
    let m = p.masses()[0];
    let r = p.radii()[0];
    assert!((m - 2500.0 * 4.0 / 3.0 * std::f64::consts::PI * r * r * r).abs() < 1e-12 * m);
}

#[test]
fn the_dump_and_the_data_file_give_the_same_free_surface() {
    let s = read_dump(DUMP).unwrap();
    let dump = Particles::new(&s.atoms.iter().map(|a| a.init).collect::<Vec<_>>(), 2500.0).unwrap();
    let atoms = read_lammps_data(DATA).unwrap();
    let data = Particles::new(&atoms.iter().map(|a| a.init).collect::<Vec<_>>(), 2500.0).unwrap();
    let a = free_surface(dump.positions(), dump.radii()).unwrap();
    let b = free_surface(data.positions(), data.radii()).unwrap();
    println!("free surface: dump slab {:.2}°, data file {:.2}°", a.angle_degrees, b.angle_degrees);
    // A bed turning at 10 rpm in the rolling regime, 2 ms apart, 0.02 m against 0.152 m of it.
    assert!((15.0..40.0).contains(&b.angle_degrees));
    assert!((a.angle_degrees - b.angle_degrees).abs() < 1.5);
}

#[test]
fn lacey_index_of_the_dump_tells_mixed_from_unmixed() {
    let s = read_dump(DUMP).unwrap();
    let states: Vec<ParticleInit> = s.atoms.iter().map(|a| a.init).collect();
    // Mixed: every other atom by id is the tracer. Unmixed: the lower-x half is.
    let mixed: Vec<ParticleInit> = states.iter().enumerate().map(|(k, q)| q.with_species((k % 2) as u16)).collect();
    let mut x: Vec<f64> = states.iter().map(|q| q.position.x).collect();
    x.sort_by(f64::total_cmp);
    let median = x[x.len() / 2];
    let unmixed: Vec<ParticleInit> = states.iter().map(|q| q.with_species(u16::from(q.position.x >= median))).collect();
    let index = |states: &[ParticleInit]| {
        let p = Particles::new(states, 2500.0).unwrap();
        Lacey::new(0, Lacey::cell_for(&p, 30)).unwrap().index(&p).unwrap().index
    };
    let (m, u) = (index(&mixed), index(&unmixed));
    println!("Lacey: alternate atoms {m:.3}, halves in x {u:.3}");
    assert!(m > 0.8, "mixed {m}");
    assert!(u < 0.3, "unmixed {u}");
}

#[test]
fn bad_dumps_are_refused_naming_the_line_and_the_column() {
    let head = "ITEM: TIMESTEP\n0\nITEM: NUMBER OF ATOMS\n2\nITEM: BOX BOUNDS pp pp pp\n0 1\n0 1\n0 1\n";
    let e = parse_dump(&format!("{head}ITEM: ATOMS id type x y z\n1 1 0 0 0\n2 1 0 0 0\n")).unwrap_err().to_string();
    assert!(e.contains("`radius` or `diameter`") && e.contains("id type x y z"), "{e}");
    let e = parse_dump(&format!("{head}ITEM: ATOMS id type x y z radius\n1 1 0 0 0 0.1\n")).unwrap_err().to_string();
    assert!(e.contains("1 atoms listed, the header says 2"), "{e}");
    let e = parse_dump(&format!("{head}ITEM: ATOMS id type x y z radius\n1 1 0 0 0 0.1\n1 1 0 0 0 0.1\n"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("atom id 1 appears twice") && e.contains("line 11"), "{e}");
    let e = parse_dump(&format!("{head}ITEM: ATOMS id type x y z radius\n1 1 0 0 nan 0.1\n2 1 0 0 0 0.1\n"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("`z` = NaN is not finite") && e.contains("line 10"), "{e}");
    let e = parse_dump(&format!("{head}ITEM: ATOMS id type x y z diameter\n1 1 0 0 0 -2\n2 1 0 0 0 0.1\n"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("radius -1: must be > 0"), "{e}");
    // Diameters are halved, scaled positions mapped through the box.
    let s = parse_dump("ITEM: TIMESTEP\n5\nITEM: NUMBER OF ATOMS\n1\nITEM: BOX BOUNDS pp pp pp\n-1 1\n0 2\n0 4\nITEM: ATOMS id type xs ys zs diameter\n7 3 0.5 0.25 0.75 0.2\n").unwrap();
    assert_eq!(s.atoms[0].init.position, vec3(0.0, 0.5, 3.0));
    assert_eq!(s.atoms[0].init.radius, 0.1);
    assert_eq!(s.atoms[0].init.species, 2);
    assert!(Particles::new(&[], 0.0).is_err());
}
