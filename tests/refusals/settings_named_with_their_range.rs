//! Bad input is refused with a typed error that names the value and the allowed range; a
//! table of bad settings with the expected error beside each.

use drumdem::prelude::*;

fn drum() -> SimulationBuilder<LinearSpringDashpot, Drum<Periodic>> {
    SimulationBuilder::new().geometry(Drum::periodic(0.02, 0.03, 1.0)).fill(Fill::lattice(50))
}

fn law(f: impl FnOnce(&mut LinearSpringDashpot)) -> LinearSpringDashpot {
    let mut l = LinearSpringDashpot::table1();
    f(&mut l);
    l
}

#[test]
fn good_scene_builds() {
    drum().build().unwrap();
    SimulationBuilder::table1(Drum::<Capped>::table1()).build().unwrap();
}

#[test]
fn bad_settings_are_refused_with_named_errors() {
    let cases: Vec<(&str, drumdem::Result<()>, &str)> = vec![
        (
            "negative radius",
            SimulationBuilder::new().add_particle(ParticleInit::at_rest(Vec3::zeros(), -1e-3)).build().map(|_| ()),
            "particle 0: radius = -0.001 is outside the allowed range (0, inf) m",
        ),
        ("zero density", drum().density(0.0).build().map(|_| ()), "density must be > 0"),
        ("NaN density", drum().density(f64::NAN).build().map(|_| ()), "density must be finite"),
        ("zero k_n", drum().law(law(|l| l.kn = 0.0)).build().map(|_| ()), "normal stiffness k_n must be > 0"),
        ("negative k_t", drum().law(law(|l| l.kt = -1.0)).build().map(|_| ()), "tangential stiffness k_t must be > 0"),
        (
            "eta_n = 1",
            drum().law(law(|l| l.eta_n = 1.0)).build().map(|_| ()),
            "normal damping ratio eta_n = 1 is outside the allowed range [0, 1)",
        ),
        (
            "eta_t < 0",
            drum().law(law(|l| l.eta_t = -0.1)).build().map(|_| ()),
            "tangential damping ratio eta_t = -0.1 is outside",
        ),
        (
            "negative mu",
            drum().law(law(|l| l.mu = -0.5)).build().map(|_| ()),
            "friction coefficient mu = -0.5 is outside the allowed range [0, inf)",
        ),
        (
            "infinite mu",
            drum().law(law(|l| l.mu = f64::INFINITY)).build().map(|_| ()),
            "friction coefficient mu must be finite",
        ),
        ("large dt", drum().dt(2e-5).build().map(|_| ()), "exceeds t_col/30"),
        ("zero dt", drum().dt(0.0).build().map(|_| ()), "time step dt must be > 0"),
        (
            "drum smaller than particle",
            SimulationBuilder::new()
                .geometry(Drum::periodic(0.001, 0.03, 0.0))
                .fill(Fill::lattice(1))
                .build()
                .map(|_| ()),
            "drum radius",
        ),
        (
            "short period",
            SimulationBuilder::new()
                .geometry(Drum::periodic(0.02, 0.005, 0.0))
                .fill(Fill::lattice(1))
                .build()
                .map(|_| ()),
            "periodic length 0.005 m must be at least",
        ),
        ("overfull", drum().fill(Fill::lattice(100_000)).build().map(|_| ()), "cannot place 100000 particles"),
        ("fill free space", SimulationBuilder::new().fill(Fill::lattice(10)).build().map(|_| ()), "free space"),
        ("NaN gravity", drum().gravity(vec3(0.0, f64::NAN, 0.0)).build().map(|_| ()), "gravity must be finite"),
        (
            "NaN velocity",
            SimulationBuilder::new()
                .add_particle(ParticleInit::at_rest(Vec3::zeros(), 1e-3).with_velocity(vec3(f64::NAN, 0.0, 0.0)))
                .build()
                .map(|_| ()),
            "particle 0: velocity = NaN is outside the allowed range finite numbers",
        ),
        (
            "infinite position",
            SimulationBuilder::new()
                .add_particle(ParticleInit::at_rest(vec3(0.0, f64::INFINITY, 0.0), 1e-3))
                .build()
                .map(|_| ()),
            "particle 0: position = inf is outside the allowed range finite numbers",
        ),
        (
            "outside drum",
            drum().add_particle(ParticleInit::at_rest(vec3(0.5, 0.0, 0.01), 1.5e-3)).build().map(|_| ()),
            "lies outside the geometry",
        ),
        ("no particles", SimulationBuilder::new().build().map(|_| ()), "no particles"),
        ("empty fill", drum().fill(Fill::lattice(0)).build().map(|_| ()), "no particles"),
        ("zero skin", drum().skin(0.0).build().map(|_| ()), "skin must be > 0"),
        ("overlap fraction", drum().max_overlap_fraction(1.5).build().map(|_| ()), "max overlap fraction = 1.5"),
        (
            "bad sizes",
            drum().sizes(SizeDistribution { min_diameter: 3e-3, max_diameter: 2e-3 }).build().map(|_| ()),
            "maximum diameter",
        ),
        // Before the check, the lattice of 0.1 mm spheres in the Table 1 drum asked for 24 GB
        // and aborted the process.
        (
            "lattice too large",
            SimulationBuilder::table1(Drum::<Periodic>::table1())
                .sizes(SizeDistribution::monodisperse(1e-4))
                .fill(Fill::lattice(10))
                .build()
                .map(|_| ()),
            "lattice sites of the fill",
        ),
        (
            "huge fill speed",
            SimulationBuilder::new()
                .geometry(Drum::capped(0.02, 0.03, 1.0))
                .fill(Fill::lattice(50).with_speed(1e308))
                .build()
                .map(|_| ()),
            "is outside the allowed range [0, f64::MAX / 4]",
        ),
        (
            "fill speed that crosses the period",
            drum().fill(Fill::lattice(50).with_speed(1e308)).build().map(|_| ()),
            "is outside the allowed range [0, 3.000e2] m/s (0.1 × period 0.03 m / dt 0.00001 s)",
        ),
        (
            "infinite mass",
            SimulationBuilder::new().add_particle(ParticleInit::at_rest(Vec3::zeros(), 1e103)).build().map(|_| ()),
            "particle 0: mass = inf is outside",
        ),
        (
            "overflowing density",
            drum().density(1e308).build().map(|_| ()),
            "is outside the allowed range (0, 1e6] kg/m³",
        ),
        (
            "vanishing mass",
            SimulationBuilder::new().add_particle(ParticleInit::at_rest(Vec3::zeros(), 1e-120)).build().map(|_| ()),
            "particle 0: mass = 0 is outside",
        ),
        (
            "a billion periods out",
            drum().add_particle(ParticleInit::at_rest(vec3(0.0, 0.0, 1e9), 1.5e-3)).build().map(|_| ()),
            "particle 0: axial position / period = 3.33333e10",
        ),
        ("too many threads", drum().threads(30_000).build().map(|_| ()), "threads = 30000 is outside"),
    ];
    for (what, result, expect) in cases {
        let err = result.expect_err(what);
        let msg = err.to_string();
        println!("{what}: {msg}");
        assert!(msg.contains(expect), "{what}: message {msg:?} lacks {expect:?}");
    }
}

#[test]
fn time_step_error_states_both_values_and_can_be_opted_out() {
    let err = drum().dt(2e-5).build().unwrap_err();
    match err {
        Error::TimeStepTooLarge { dt, limit, t_col, steps_per_collision } => {
            assert_eq!(dt, 2e-5);
            assert_eq!(steps_per_collision, 30);
            assert!((limit - t_col / 30.0).abs() < 1e-18);
            assert!(limit < 2e-5 && limit > 1e-5);
        }
        e => panic!("unexpected {e:?}"),
    }
    drum().dt(2e-5).allow_large_dt().build().unwrap();
}

#[test]
fn run_time_errors_name_particle_and_step() {
    // A particle placed deep into the shell is pushed out hard; with a tight overlap limit
    // the first step reports it.
    let mut sim = SimulationBuilder::new()
        .geometry(Drum::capped(0.02, 0.03, 0.0))
        .add_particle(ParticleInit::at_rest(vec3(0.0195, 0.0, 0.015), 1.5e-3))
        .max_overlap_fraction(0.2)
        .build()
        .unwrap();
    let err = sim.step().unwrap_err();
    println!("{err}");
    match err {
        Error::ExcessiveOverlap { id, ref other, step, .. } => {
            assert_eq!(id, 0);
            assert_eq!(other, "the shell");
            assert_eq!(step, 0);
        }
        e => panic!("unexpected {e:?}"),
    }
    // The overlap was found in step 0's forces; AB3 updates each particle as soon as its
    // forces are final, so the step completed before the error was returned.
    assert_eq!(sim.steps(), 1);
    assert!(sim.particles().positions()[0].iter().all(|c| c.is_finite()));
}

#[test]
fn the_shipped_scene_file_is_table1_and_builds() {
    let s = drumdem::scene::Scene::from_file(concat!(env!("CARGO_MANIFEST_DIR"), "/examples/table1.toml")).unwrap();
    assert_eq!(s, drumdem::scene::Scene::default());
    let sim = s.periodic_builder().unwrap().threads(1).build().unwrap();
    assert_eq!(sim.particles().len(), 11_220);
    assert_eq!(*sim.law(), LinearSpringDashpot::table1());
    assert!(s.capped_builder().is_err(), "a periodic scene is not capped");
}

#[test]
fn scene_file_errors_name_the_key() {
    use drumdem::scene::Scene;
    for (text, key) in [
        ("[particles]\ndensity_kg_m3 = -1\n", "particles.density_kg_m3"),
        ("[contact]\nfriction = -0.1\n", "contact.friction"),
        ("[particles]\ndiameter_min_m = 3e-3\ndiameter_max_m = 2e-3\n", "particles.diameter_max_m"),
        ("[run]\nskin_mm = 1\n", "skin_mm"),
    ] {
        let err = Scene::from_toml(text).unwrap_err();
        println!("{err}");
        assert!(matches!(err, Error::SceneFile { .. }));
        assert!(err.to_string().contains(key), "{err}");
    }
}

#[test]
fn huge_and_tiny_values_are_printed_in_exponent_form() {
    // `{}` writes 1e300 as 301 digits; the messages switch to exponent form outside
    // [1e-6, 1e9) and keep plain decimals inside it.
    let mut sim = drum().build().unwrap();
    let err = sim.run_for(1e300).unwrap_err().to_string();
    assert!(err.starts_with("run duration (s) = 1e300 is outside the allowed range [0, "), "{err}");
    assert!(err.len() < 120, "{err}");
    assert_eq!(sim.steps(), 0);
    let err = drum().density(-1e-12).build().map(|_| ()).unwrap_err().to_string();
    assert!(err.contains("got -1e-12"), "{err}");
    let err = drum().density(-2.5).build().map(|_| ()).unwrap_err().to_string();
    assert!(err.contains("got -2.5"), "{err}");
    assert_eq!(drumdem::simulation::steps_in(0.25, 1e-5).unwrap(), 25_000);
    assert!(drumdem::simulation::steps_in(1.0, 0.0).is_err(), "dt = 0");
    assert!(drumdem::simulation::steps_in(f64::NAN, 1e-5).is_err());
}
