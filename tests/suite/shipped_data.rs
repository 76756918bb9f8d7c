//! The spun-up states the examples, benchmarks and the LIGGGHTS comparison start from are in
//! the repository (`peers/data/`), and they continue here: 11 220 atoms of Table 1's sizes
//! inside the reference drum.

use drumdem::io::read_lammps_data;

fn check(file: &str) {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("peers/data").join(file);
    let atoms = read_lammps_data(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    assert_eq!(atoms.len(), 11_220, "{file}");
    for a in &atoms {
        let d = 2.0 * a.init.radius;
        assert!((2.85e-3 * 0.999..=3.15e-3 * 1.001).contains(&d), "{file}: diameter {d}");
        let x = a.init.position;
        let rho = (x.x * x.x + x.y * x.y).sqrt();
        assert!(rho < 0.05, "{file}: atom outside the shell at radius {rho}");
        assert!((0.0..=0.152).contains(&x.z), "{file}: z = {}", x.z);
    }
}

#[test]
fn the_periodic_spun_up_state_is_shipped() {
    check("state_spun_pbc.data");
}

#[test]
fn the_capped_spun_up_state_is_shipped() {
    check("state_spun_walls.data");
}
