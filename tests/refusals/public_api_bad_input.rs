//! Bad input found by an audit of the public API (2026-12-18): each case was a panic, an
//! abort, a silent wrong result or a misleading error, and is now a clear error.

use drumdem::contact::{HertzMindlin, Material, PairTable};
use drumdem::prelude::*;
use drumdem::simulation::MAX_RIM_STEP_FRACTION;

#[test]
fn a_huge_poured_fill_in_a_huge_drum_is_refused_before_allocating() {
    // 1e10 particles fit the volume check of a 100 m drum; the draw asked for about 1 TB
    // and aborted the process.
    let err = SimulationBuilder::new()
        .geometry(Drum::periodic(100.0, 0.152, 0.0))
        .fill(Fill::poured(10_000_000_000))
        .build()
        .map(|_| ())
        .unwrap_err();
    assert!(matches!(err, Error::FillImpossible { .. }), "{err}");
    assert!(err.to_string().contains("more than 1e8 particles"), "{err}");
}

#[test]
fn a_drum_too_large_to_draw_in_is_an_error_not_a_panic() {
    // rand panics on a range of infinite width (2 × 1e308 overflows).
    let err = SimulationBuilder::new()
        .geometry(Drum::capped(1e308, 0.01, 0.0))
        .fill(Fill::poured(1))
        .build()
        .map(|_| ())
        .unwrap_err();
    assert!(err.to_string().contains("too large to draw places in"), "{err}");
}

#[test]
fn the_wall_species_is_refused_for_a_particle() {
    // u16::MAX marks a wall: such a particle met others as a wall, and the simulation could
    // not restore its own checkpoint.
    let err = SimulationBuilder::new()
        .geometry(Drum::capped(0.02, 0.02, 0.0))
        .add_particle(ParticleInit::at_rest(vec3(0.0, 0.0, 0.01), 1e-3).with_species(u16::MAX).with_density(2500.0))
        .build()
        .map(|_| ())
        .unwrap_err();
    assert!(matches!(err, Error::InvalidParticle { field: "species", .. }), "{err}");
}

#[test]
fn a_profile_of_too_many_cells_is_refused_before_allocating() {
    // 65 535 species × 1e6 bins asked for 524 GB of counters.
    let sim = SimulationBuilder::new().geometry(Drum::capped(0.02, 0.02, 0.0)).fill(Fill::lattice(20)).build().unwrap();
    let err = drumdem::mixing::axial_profile(sim.particles(), u16::MAX, 1_000_000, 0.0, 0.02).unwrap_err();
    assert!(err.to_string().contains("species × bins"), "{err}");
    assert!(drumdem::mixing::axial_profile(sim.particles(), 2, 1_000_000, 0.0, 0.02).is_ok());
}

#[test]
fn an_oversized_pair_table_does_not_overflow() {
    // (count + 1)² overflowed in pair() for 2^33 species (a panic in debug builds).
    let law = LinearSpringDashpot::table1();
    let table = PairTable::new(1 << 33, law).pair(0, 1, law).wall(2, law);
    assert_eq!(table.species_count(), 1 << 33);
    let _ = table.get(3, 4);
    let err = SimulationBuilder::new()
        .geometry(Drum::capped(0.02, 0.02, 0.0))
        .law(PairTable::new(usize::MAX, law))
        .fill(Fill::lattice(20))
        .build()
        .map(|_| ())
        .unwrap_err();
    assert!(err.to_string().contains("species of the pair table"), "{err}");
}

#[test]
fn a_drum_of_no_length_is_named_as_such() {
    // It was reported through the axial speed limit it implies ("fill speed ... outside
    // [0, -3.000e2]").
    for length in [-0.03, 0.0] {
        let err = SimulationBuilder::new()
            .geometry(Drum::periodic(0.02, length, 0.0))
            .fill(Fill::lattice(10))
            .build()
            .map(|_| ())
            .unwrap_err();
        assert!(err.to_string().contains("drum length must be > 0"), "{err}");
    }
}

#[test]
fn the_time_step_is_checked_against_every_kind_of_particle() {
    // Under Hertz t_col ∝ (m*² / R*)^(1/5): a 13 mm sphere of 30 kg/m³ is heavier than a
    // 2 mm one of 7800 kg/m³ and has the shorter collision. Only the lightest was checked.
    let glass = Material::new("glass", 5e6, 0.45, 0.9, 0.5);
    let law = HertzMindlin::mixed(&glass, &glass).unwrap();
    let small = ParticleInit::at_rest(vec3(0.0, -0.02, 0.03), 1e-3).with_density(7800.0);
    let large = ParticleInit::at_rest(vec3(0.0, 0.0, 0.03), 6.5e-3).with_density(30.0);
    let limit = |inits: &[ParticleInit]| {
        let mut b = SimulationBuilder::new().geometry(Drum::capped(0.05, 0.06, 0.0)).law(law).dt(1.0);
        for q in inits {
            b = b.add_particle(*q);
        }
        match b.build().map(|_| ()).unwrap_err() {
            Error::TimeStepTooLarge { limit, .. } => limit,
            e => panic!("{e}"),
        }
    };
    let (l_small, l_large) = (limit(&[small]), limit(&[large]));
    println!("dt limits: small heavy-dense {l_small:.3e} s, large light {l_large:.3e} s");
    assert!(l_large < 0.8 * l_small);
    let dt = 0.5 * (l_small + l_large);
    let err = SimulationBuilder::new()
        .geometry(Drum::capped(0.05, 0.06, 0.0))
        .law(law)
        .dt(dt)
        .add_particle(small)
        .add_particle(large)
        .build()
        .map(|_| ())
        .unwrap_err();
    assert!(matches!(err, Error::TimeStepTooLarge { .. }), "{err}");
}

#[test]
fn contact_lines_of_other_particles_are_refused() {
    // Indexing the positions with a line of another set panicked.
    let r = 1e-3;
    let pair = SimulationBuilder::new()
        .geometry(Drum::capped(0.02, 0.03, 0.0))
        .gravity(Vec3::zeros())
        .dt(1e-6)
        .add_particle(ParticleInit::at_rest(vec3(0.0, 0.0, 0.010), r))
        .add_particle(ParticleInit::at_rest(vec3(0.0, 0.0, 0.010 + 2.0 * r - 1e-6), r))
        .threads(1)
        .build()
        .unwrap();
    let lines = drumdem::network::contact_network(pair.particles(), pair.law(), pair.geometry());
    assert_eq!(lines.len(), 1);
    let one = SimulationBuilder::new()
        .geometry(Drum::capped(0.02, 0.03, 0.0))
        .dt(1e-6)
        .add_particle(ParticleInit::at_rest(vec3(0.0, 0.0, 0.010), r))
        .build()
        .unwrap();
    let dir = std::env::temp_dir().join(format!("drumdem-audit-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("contacts.vtp");
    let err = drumdem::vtk::write_contacts(&path, one.particles(), &lines, 0.0).unwrap_err();
    assert!(err.to_string().contains("contact line's particle index"), "{err}");
    assert!(!path.exists(), "nothing written");
    drumdem::vtk::write_contacts(&path, pair.particles(), &lines, 0.0).unwrap();
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_restore_checks_the_restored_sizes_against_the_geometry() {
    // A: 1.5 mm spheres in a 20 mm period. B: 0.5 mm spheres in a 5.6 mm one (2 × its
    // cutoff 1.3 mm). A's state in B: a cutoff of 3.3 mm, more than half the period, so a
    // pair could touch directly and across the seam and one contact would be lost.
    let two = |length: f64, r: f64| {
        SimulationBuilder::new()
            .geometry(Drum::periodic(0.02, length, 0.0))
            .gravity(Vec3::zeros())
            .dt(1e-6)
            .add_particle(ParticleInit::at_rest(vec3(0.0, 0.0, 0.001), r))
            .add_particle(ParticleInit::at_rest(vec3(0.0, 0.0, 0.0045), r))
            .threads(1)
            .build()
            .unwrap()
    };
    let a = two(0.02, 1.5e-3);
    let mut b = two(0.0056, 0.5e-3);
    let before = b.state_hash();
    let err = b.restore_state_from(a.checkpoint_bytes().as_slice()).unwrap_err();
    assert!(err.to_string().contains("periodic length"), "{err}");
    assert_eq!(b.state_hash(), before, "a refused restore changed nothing");
}

#[test]
fn a_restore_checks_the_restored_masses_against_the_time_step() {
    // B is built for steel at dt = 2.3e-5 s (within its limit, 2.35e-5 s); a checkpoint of
    // glass-like spheres (density 2500) would run at about 1.7 times theirs.
    let bed = |density: f64, dt: f64| {
        SimulationBuilder::new()
            .geometry(Drum::capped(0.02, 0.03, 0.0))
            .density(density)
            .dt(dt)
            .fill(Fill::lattice(50))
            .threads(1)
            .build()
    };
    let light = bed(2500.0, 1e-5).unwrap();
    let mut heavy = match bed(7800.0, 2.3e-5) {
        Ok(s) => s,
        Err(e) => panic!("the heavy bed should build at 2.3e-5 s: {e}"),
    };
    assert!(bed(2500.0, 2.3e-5).is_err(), "the light bed's own limit is below 2.3e-5 s");
    let err = heavy.restore_state_from(light.checkpoint_bytes().as_slice()).unwrap_err();
    assert!(err.to_string().contains("time step"), "{err}");
}

#[test]
fn a_shell_too_fast_for_the_time_step_is_refused_at_build_and_when_changed() {
    // `lifters --rpm 1e30` and `segregation --rpm 1e30` ran, and stopped only at an overlap
    // error that blamed the time step. The Table 1 drum at dt = 1e-5 s allows
    // 0.1 × d_min / (R dt) rad/s, d_min being the smallest diameter the fill holds.
    let build = |omega: f64| SimulationBuilder::table1(Drum::<Periodic>::table1().with_omega(omega)).build();
    let limit = {
        let sim = build(0.0).unwrap();
        let r_min = sim.particles().radii().iter().copied().fold(f64::INFINITY, f64::min);
        MAX_RIM_STEP_FRACTION * 2.0 * r_min / (0.05 * sim.dt())
    };
    assert!((500.0..650.0).contains(&limit), "{limit}");
    assert!(build(0.99 * limit).is_ok());
    let err = build(-1.01 * limit).map(|_| ()).unwrap_err();
    assert!(err.to_string().contains("drum angular velocity (rad/s)"), "{err}");
    assert!(err.to_string().contains("smallest particle diameter"), "{err}");
    let err = build(1e30).map(|_| ()).unwrap_err();
    assert!(matches!(err, Error::OutOfLimit { .. }), "{err}");
    // The same bound when the speed changes between stages; allow_large_dt opts out.
    let mut sim = build(0.0).unwrap();
    let err = sim.set_drum_speed(1.01 * limit).unwrap_err();
    assert!(err.to_string().contains("drum angular velocity (rad/s)"), "{err}");
    sim.set_drum_speed(0.99 * limit).unwrap();
    let mut free = SimulationBuilder::table1(Drum::<Periodic>::table1()).allow_large_dt().build().unwrap();
    free.set_drum_speed(1.01 * limit).unwrap();
}

#[test]
fn overlapping_lifters_are_named_without_a_zero_diameter() {
    // 60 lifters of 10 mm × 5 mm in the Table 1 drum overlap at their tips; the dimension
    // check before the particles are known said "a largest particle diameter (0 m)".
    let geometry = LifterDrum::new(Drum::<Periodic>::table1(), Lifters::new(60, 0.010, 0.005));
    let err = SimulationBuilder::table1(geometry).build().map(|_| ()).unwrap_err();
    let text = err.to_string();
    assert!(text.contains("lifter count") && text.contains("do not overlap"), "{text}");
    assert!(!text.contains("(0 m)"), "{text}");
}

#[test]
fn a_rolling_friction_coefficient_beyond_one_is_refused() {
    // `rolling_angle --mu-r 1e300` built and ended in an overlap error: mu_r R* is the
    // torque's lever arm, which cannot leave the contact, and beyond 1 the epsd spring
    // outgrows the normal one. (At mu_r = 1 the epsd spring's half period is 0.6 of the
    // shortest collision, so the time-step check wants dt below about 8e-6 s.)
    use drumdem::contact::{ConstantRollingTorque, ElasticPlasticRolling};
    let build = |mu_r: f64, epsd: bool| {
        let b = SimulationBuilder::new().geometry(Drum::capped(0.03, 0.03, rpm(10.0))).fill(Fill::lattice(50)).dt(5e-6);
        let r = if epsd {
            b.law(ElasticPlasticRolling::new(LinearSpringDashpot::table1(), mu_r)).build().map(|_| ())
        } else {
            b.law(ConstantRollingTorque::new(LinearSpringDashpot::table1(), mu_r)).build().map(|_| ())
        };
        r.map_err(|e| e.to_string())
    };
    for epsd in [false, true] {
        build(1.0, epsd).unwrap();
        for mu_r in [1.5, 1e300, -0.1, f64::NAN] {
            let err = build(mu_r, epsd).unwrap_err();
            assert!(err.contains("rolling friction coefficient mu_r") && err.contains("[0, 1]"), "{err}");
        }
    }
}

#[test]
fn a_restore_checks_the_shell_speed_against_the_restored_sizes() {
    // The same drum at 10 000 rad/s and dt = 1e-6 s allows 15 000 rad/s for 3 mm spheres
    // and 7 500 rad/s for 1.5 mm ones: a checkpoint of the smaller ones (written by a
    // simulation that opted out of the checks) must not restore into the checked one.
    let bed = |d: f64, checked: bool| {
        let b = SimulationBuilder::new()
            .geometry(Drum::capped(0.02, 0.03, 1e4))
            .sizes(SizeDistribution::monodisperse(d))
            .dt(1e-6)
            .fill(Fill::lattice(50))
            .threads(1);
        if checked { b.build() } else { b.allow_large_dt().build() }
    };
    let mut big = bed(3e-3, true).unwrap();
    assert!(bed(1.5e-3, true).is_err(), "1.5 mm spheres allow at most 7 500 rad/s here");
    let small = bed(1.5e-3, false).unwrap();
    let err = big.restore_state_from(small.checkpoint_bytes().as_slice()).unwrap_err();
    assert!(err.to_string().contains("drum angular velocity"), "{err}");
}
