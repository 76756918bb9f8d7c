//! Issue 18, builder side: late failures are refused where they are given (absurd density,
//! overlapping particles, negative run durations, an observer interval of 0, a wall law
//! dropped by `law`), speeds that can cross the period in one step are refused, and the
//! messages name the particle, both bounds and the shortest collision.

use drumdem::prelude::*;

fn builder() -> SimulationBuilder<LinearSpringDashpot, Drum<Periodic>> {
    SimulationBuilder::new().geometry(Drum::periodic(0.02, 0.02, rpm(10.0))).fill(Fill::lattice(40)).seed(5).threads(1)
}

#[test]
fn late_failures_are_refused_at_build() {
    // Density 1e300 passed the build and stopped with NonFiniteState at step 197.
    let err = builder().density(1e300).build().unwrap_err();
    assert!(matches!(err, Error::OutOfRange { name: "density (kg/m³)", .. }), "{err:?}");
    assert!(err.to_string().contains("(0, 1e6] kg/m³"), "{err}");
    builder().density(1e6).build().unwrap();

    // Overlapping explicit particles passed the build and failed at step 0.
    let two = |dz: f64| {
        SimulationBuilder::new()
            .geometry(Drum::periodic(0.02, 0.02, 0.0))
            .add_particle(ParticleInit::at_rest(vec3(0.0, 0.0, 0.010), 1.5e-3))
            .add_particle(ParticleInit::at_rest(vec3(0.0, 0.0, 0.010 + dz), 1.5e-3))
            .build()
    };
    match two(1.5e-3).unwrap_err() {
        Error::InitialOverlap { id: 0, other: 1, overlap, radius, max_fraction } => {
            assert!((overlap - 1.5e-3).abs() < 1e-12 && radius == 1.5e-3 && max_fraction == 0.5);
        }
        e => panic!("{e:?}"),
    }
    assert!(two(1.5e-3).unwrap_err().to_string().contains("particles 0 and 1 overlap"));
    two(2.9e-3).unwrap(); // 0.1 mm overlap: below half the radius
    two(4e-3).unwrap();
    // Across the periodic seam (z = 0.5 mm and z = 19.5 mm in a 20 mm cell: 1 mm apart).
    let seam = SimulationBuilder::new()
        .geometry(Drum::periodic(0.02, 0.02, 0.0))
        .add_particle(ParticleInit::at_rest(vec3(0.0, 0.0, 0.0005), 1.5e-3))
        .add_particle(ParticleInit::at_rest(vec3(0.0, 0.0, 0.0195), 1.5e-3))
        .build();
    assert!(matches!(seam, Err(Error::InitialOverlap { id: 0, other: 1, .. })), "{seam:?}");
    // Among many particles, the pair is found (a lattice fill plus one explicit intruder).
    let crowded = SimulationBuilder::new()
        .geometry(Drum::periodic(0.02, 0.02, 0.0))
        .add_particles((0..384).map(|k| {
            let (i, j, m) = ((k % 8) as f64, ((k / 8) % 8) as f64, (k / 64) as f64);
            ParticleInit::at_rest(vec3(-0.0112 + 3.2e-3 * i, -0.0112 + 3.2e-3 * j, 0.001 + 3.2e-3 * m), 1.5e-3)
        }))
        .build();
    let ok = crowded.is_ok();
    let with_intruder = SimulationBuilder::new()
        .geometry(Drum::periodic(0.02, 0.02, 0.0))
        .add_particles((0..384).map(|k| {
            let (i, j, m) = ((k % 8) as f64, ((k / 8) % 8) as f64, (k / 64) as f64);
            ParticleInit::at_rest(vec3(-0.0112 + 3.2e-3 * i, -0.0112 + 3.2e-3 * j, 0.001 + 3.2e-3 * m), 1.5e-3)
        }))
        // 0.8 mm above particle 172 (i = 4, j = 5, layer 2): 2.2 mm of overlap with it,
        // 0.6 mm (below the guard's 0.75 mm) with the one above.
        .add_particle(ParticleInit::at_rest(vec3(-0.0112 + 3.2e-3 * 4.0, -0.0112 + 3.2e-3 * 5.0, 0.0082), 1.5e-3))
        .build();
    assert!(ok, "{crowded:?}");
    assert!(matches!(with_intruder, Err(Error::InitialOverlap { id: 172, other: 384, .. })), "{with_intruder:?}");

    // run_for(-1.0) was clamped to 0; NaN and infinite durations too.
    let mut sim = builder().build().unwrap();
    for bad in [-1.0, -1e-9, f64::NAN, f64::INFINITY, 1e300] {
        let err = sim.run_for(bad).unwrap_err();
        println!("run_for({bad}): {err}");
        assert!(err.to_string().contains("run duration"), "{err}");
    }
    assert_eq!(sim.steps(), 0);
    sim.run_for(0.0).unwrap();
    sim.run_for(2e-4).unwrap();
    assert_eq!(sim.steps(), 20);

    // attach(0, ...) silently meant every step.
    let err = sim.attach(0, |_: &Frame<'_>| {}).unwrap_err();
    assert!(err.to_string().contains("observer interval"), "{err}");
    sim.attach(1, |_: &Frame<'_>| {}).unwrap();

    // wall_law(w).law(l) silently dropped w.
    let soft = LinearSpringDashpot { kn: 500.0, ..LinearSpringDashpot::table1() };
    let err = builder().wall_law(soft).law(LinearSpringDashpot::table1()).build().unwrap_err();
    assert!(matches!(err, Error::WallLawDropped), "{err:?}");
    assert!(err.to_string().contains("call law() first, then wall_law()"), "{err}");
    let sim = builder().law(LinearSpringDashpot::table1()).wall_law(soft).build().unwrap();
    assert_eq!(sim.wall_law().kn, 500.0);
    builder().wall_law(soft).law(LinearSpringDashpot::table1()).wall_law(soft).build().unwrap();
}

#[test]
fn speeds_that_cross_the_period_in_one_step_are_refused() {
    // The limit: 0.1 × 20 mm / 1e-5 s = 200 m/s.
    let one = |v: Vec3| {
        SimulationBuilder::new()
            .geometry(Drum::periodic(0.02, 0.02, 0.0))
            .add_particle(ParticleInit::at_rest(vec3(0.0, 0.0, 0.01), 1.5e-3))
            .add_particle(ParticleInit::at_rest(vec3(0.0, 0.01, 0.01), 1.5e-3).with_velocity(v))
            .allow_large_dt()
            .build()
    };
    let err = one(vec3(0.0, 0.0, 1e12)).unwrap_err();
    println!("{err}");
    match &err {
        Error::InvalidParticle { id: 1, field, value, range } => {
            assert!(field.contains("axial velocity") && *value == 1e12, "{err}");
            assert!(range.contains("2.000e2] m/s"), "{range}");
        }
        e => panic!("{e:?}"),
    }
    one(vec3(0.0, 0.0, -201.0)).unwrap_err();
    one(vec3(0.0, 0.0, 199.0)).unwrap();
    one(vec3(1e3, 0.0, 0.0)).unwrap(); // only the axial component can cross the period
    let err = builder().fill(Fill::lattice(40).with_speed(1e15)).build().unwrap_err();
    assert!(matches!(err, Error::OutOfLimit { name: "fill speed (m/s)", .. }), "{err:?}");
    assert!(err.to_string().contains("[0, 2.000e2] m/s"), "{err}");
}

#[test]
fn messages_name_particles_both_bounds_and_the_shortest_collision() {
    let err = builder().dt(2e-5).build().unwrap_err();
    let msg = err.to_string();
    assert!(
        msg.contains("dt = 2.00e-5 s") && msg.contains("the shortest collision of a particle with its twin or a wall"),
        "{msg}"
    );
    assert!(!msg.contains("stiffest"), "{msg}");
    let err = builder().sizes(SizeDistribution { min_diameter: 3e-3, max_diameter: 2e-3 }).build().unwrap_err();
    let msg = err.to_string();
    assert!(msg.contains("0.003") && msg.contains("0.002"), "{msg}");
    let err = builder()
        .add_particle(ParticleInit::at_rest(vec3(0.0, 0.0, 0.01), 1.5e-3))
        .add_particle(ParticleInit::at_rest(vec3(0.0, 0.01, 0.01), 0.0))
        .build()
        .unwrap_err();
    assert!(err.to_string().starts_with("particle 1: radius = 0"), "{err}");
}

/// A law whose collision time is NaN against a wall only (a user law's bad parameter) is
/// refused, not taken as no limit: the check used to take the smaller of the twins' and the
/// wall's time, which drops a NaN.
#[test]
fn a_nan_collision_time_against_a_wall_alone_is_refused() {
    use drumdem::contact::CollisionScale;
    #[derive(Debug, Clone, Copy)]
    struct NanAtWalls(LinearSpringDashpot);
    impl ContactLaw for NanAtWalls {
        type History = Vec3;
        fn force(&self, k: &Kinematics, h: &mut Vec3, dt: f64) -> Vec3 {
            self.0.force(k, h, dt)
        }
        fn normal_force(&self, k: &Kinematics) -> f64 {
            self.0.normal_force(k)
        }
        fn collision_time(&self, c: &CollisionScale) -> f64 {
            if c.wall { f64::NAN } else { self.0.collision_time(c) }
        }
        fn validate(&self) -> drumdem::Result<()> {
            self.0.validate()
        }
    }
    let err = SimulationBuilder::new()
        .geometry(Drum::periodic(0.02, 0.02, rpm(10.0)))
        .law(NanAtWalls(LinearSpringDashpot::table1()))
        .fill(Fill::lattice(40))
        .threads(1)
        .build()
        .map(|_| ())
        .unwrap_err();
    assert!(matches!(err, Error::NotPositive { .. }), "{err}");
    assert!(err.to_string().contains("collision time"), "{err}");
}
