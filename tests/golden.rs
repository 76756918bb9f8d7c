//! Golden state hashes: the same scenes, run for a few thousand steps, must keep exactly the
//! bits recorded when this test was written (before the restructure of the engine). Any
//! change of a single bit in the positions, velocities, spins, forces, torques, image counts
//! or contact histories fails here. A change that alters the bits on purpose says so and why,
//! and re-records these values in the same commit (`GOLDEN_PRINT=1 cargo test --release
//! --test golden -- --nocapture` prints the current ones).
//!
//! The hashes recorded before the second-order tangential update are pinned to the explicit
//! update it replaced as the default ([`TangentialUpdate::Explicit`], the law's old bits);
//! the `*_midpoint` tests record the default law ([`LinearSpringDashpot::table1`], with
//! [`TangentialUpdate::Midpoint`]) since that change.
//!
//! Re-recorded (all but velocity Verlet's, whose rebuilds never reorder the particles) when
//! a rebuild that swaps the order of a touching pair's particles began to hand the pair its
//! spring from the new first particle's side (−s; it kept +s, reversing the tangential
//! spring force of about 0.15 % of the carried pairs at each rebuild of the reference drum).
//!
//! The values hold for the native and the portable (x86-64) build alike: Rust never fuses a
//! multiply and an add on its own, and every vector path has a scalar twin with the same bits.

use drumdem::contact::TangentialUpdate;
use drumdem::prelude::*;

/// The law of the hashes recorded before the midpoint update: today's explicit update.
fn explicit() -> LinearSpringDashpot {
    LinearSpringDashpot::table1().with_tangential(TangentialUpdate::Explicit)
}

/// Hash, neighbour builds and touching contacts after `steps` steps.
fn run<G: Geometry, I: Integrator + Clone>(g: G, integrator: I, threads: usize, steps: u64) -> (u64, u64, usize) {
    run_with(explicit(), g, integrator, threads, steps)
}

/// [`run`] with the given law.
fn run_with<L: ContactLaw, G: Geometry, I: Integrator + Clone>(
    law: L,
    g: G,
    integrator: I,
    threads: usize,
    steps: u64,
) -> (u64, u64, usize) {
    run_dt(law, g, integrator, threads, steps, 1e-5)
}

/// [`run_with`] at time step `dt` (s).
fn run_dt<L: ContactLaw, G: Geometry, I: Integrator + Clone>(
    law: L,
    g: G,
    integrator: I,
    threads: usize,
    steps: u64,
    dt: f64,
) -> (u64, u64, usize) {
    let mut sim = SimulationBuilder::new()
        .law(law)
        .dt(dt)
        .geometry(g)
        .fill(Fill::lattice(1500))
        .seed(11)
        .threads(threads)
        .integrator(integrator)
        .build()
        .unwrap();
    sim.run_steps(steps).unwrap();
    (sim.state_hash(), sim.neighbours().builds(), sim.contacts().len())
}

fn check(name: &str, got: (u64, u64, usize), want: u64) {
    if std::env::var_os("GOLDEN_PRINT").is_some() {
        println!("{name}: 0x{:016x} (builds {}, contacts {})", got.0, got.1, got.2);
    }
    assert!(got.1 > 3, "{name}: the run must cover neighbour rebuilds (builds {})", got.1);
    assert!(got.2 > 500, "{name}: the run must cover many contacts (contacts {})", got.2);
    assert_eq!(got.0, want, "{name}: state hash 0x{:016x}, recorded 0x{want:016x}", got.0);
}

const STEPS: u64 = 6000;

fn periodic() -> Drum<Periodic> {
    Drum::periodic(0.03, 0.04, rpm(10.0))
}

fn capped() -> Drum<Capped> {
    Drum::capped(0.03, 0.04, rpm(10.0))
}

#[test]
fn adams_bashforth3_periodic() {
    check("ab3 periodic", run(periodic(), AdamsBashforth3::new(), 1, STEPS), 0x15760f7f9478caef);
}

#[test]
fn adams_bashforth3_capped() {
    check("ab3 capped", run(capped(), AdamsBashforth3::new(), 1, STEPS), 0x2325623410f02a02);
}

#[test]
fn adams_bashforth3_periodic_on_a_two_thread_team() {
    check("ab3 periodic, 2 threads", run(periodic(), AdamsBashforth3::new(), 2, STEPS), 0x15760f7f9478caef);
}

#[test]
fn velocity_verlet_periodic() {
    check("velocity Verlet periodic", run(periodic(), VelocityVerlet::new(), 1, STEPS), 0x04f6cf2c331dd081);
}

#[test]
fn velocity_verlet_capped() {
    check("velocity Verlet capped", run(capped(), VelocityVerlet::new(), 1, STEPS), 0xb7cbfb81ef08b381);
}

#[test]
fn symplectic_euler_periodic() {
    check("symplectic Euler periodic", run(periodic(), SymplecticEuler::new(), 1, STEPS), 0xa1836c6858c7f0ac);
}

#[test]
fn symplectic_euler_capped() {
    check("symplectic Euler capped", run(capped(), SymplecticEuler::new(), 1, STEPS), 0xf87198bf1694df1f);
}

/// The paper's scene itself: Table 1 (11 220 particles, AB3, dt = 1e-5 s), both ends.
fn table1<E: drumdem::Ends>(law: LinearSpringDashpot) -> (u64, u64, usize)
where
    Drum<E>: Geometry,
{
    let mut sim = SimulationBuilder::table1(Drum::<E>::table1()).law(law).seed(1).threads(2).build().unwrap();
    sim.run_steps(3000).unwrap();
    (sim.state_hash(), sim.neighbours().builds(), sim.contacts().len())
}

#[test]
fn table1_periodic() {
    check("table 1 periodic", table1::<Periodic>(explicit()), 0x0fb87f715d30665b);
}

#[test]
fn table1_capped() {
    check("table 1 capped", table1::<Capped>(explicit()), 0xd55f02e939f8bef2);
}

// The default law since the second-order tangential update (TangentialUpdate::Midpoint).

#[test]
fn adams_bashforth3_periodic_midpoint() {
    let got = run_with(LinearSpringDashpot::table1(), periodic(), AdamsBashforth3::new(), 1, STEPS);
    check("ab3 periodic, midpoint", got, 0x4c0d2d0c30243a80);
}

#[test]
fn adams_bashforth3_capped_midpoint() {
    let got = run_with(LinearSpringDashpot::table1(), capped(), AdamsBashforth3::new(), 1, STEPS);
    check("ab3 capped, midpoint", got, 0x6311ec59cb8911a0);
}

#[test]
fn table1_periodic_midpoint() {
    check("table 1 periodic, midpoint", table1::<Periodic>(LinearSpringDashpot::table1()), 0x2c56ed8202435bd5);
}

#[test]
fn table1_capped_midpoint() {
    check("table 1 capped, midpoint", table1::<Capped>(LinearSpringDashpot::table1()), 0x7a4ab22b4b73445e);
}

#[test]
fn the_default_law_is_the_midpoint_update() {
    let sim = SimulationBuilder::new().geometry(capped()).fill(Fill::lattice(50)).threads(1).build().unwrap();
    assert_eq!(sim.law().tangential, TangentialUpdate::Midpoint);
    assert_eq!(*sim.law(), LinearSpringDashpot::table1());
    assert_eq!(LinearSpringDashpot::default().tangential, TangentialUpdate::Midpoint);
}

// Every other law and option, recorded before the laws were composed from shared parts
// (normal, tangential spring, rolling): the composition must keep each one's bits.

fn glass() -> HertzMindlin {
    HertzMindlin::mixed(&Material::new("glass", 5e6, 0.3, 0.6, 0.7), &Material::new("glass", 5e6, 0.3, 0.6, 0.7))
        .unwrap()
}

#[test]
fn linear_total_normal_cap() {
    let law = LinearSpringDashpot { cap: CoulombCap::TotalNormal, ..LinearSpringDashpot::table1() };
    check("linear, mu F_n cap", run_with(law, periodic(), AdamsBashforth3::new(), 1, STEPS), 0xf38eef9d9998c430);
}

#[test]
fn hertz_mindlin_total_limit() {
    check("hertz total", run_with(glass(), periodic(), AdamsBashforth3::new(), 1, STEPS), 0x71b7c4eb32bc4b9e);
}

#[test]
fn hertz_mindlin_spring_only_explicit_capped() {
    let law = glass()
        .with_friction_limit(drumdem::contact::FrictionLimit::SpringOnly)
        .with_tangential(TangentialUpdate::Explicit);
    check("hertz spring-only explicit", run_with(law, capped(), AdamsBashforth3::new(), 1, STEPS), 0x7c453be821feb6f3);
}

#[test]
fn hertz_mindlin_velocity_verlet() {
    let law = glass().with_tangential(TangentialUpdate::Explicit);
    check("hertz verlet", run_with(law, periodic(), VelocityVerlet::new(), 1, STEPS), 0x75ec2b944d58ee92);
}

#[test]
fn linear_with_constant_rolling_torque() {
    let law = ConstantRollingTorque::new(LinearSpringDashpot::table1(), 0.1);
    check("linear + cdt", run_with(law, capped(), AdamsBashforth3::new(), 1, STEPS), 0xf571ce9fcf262c05);
}

#[test]
fn linear_with_elastic_plastic_rolling() {
    let law = ElasticPlasticRolling::new(LinearSpringDashpot::table1(), 0.1);
    check("linear + epsd", run_with(law, periodic(), AdamsBashforth3::new(), 1, STEPS), 0xc30125d3461801e6);
}

#[test]
fn hertz_with_epsd2_rolling() {
    let law = ElasticPlasticRolling::epsd2(glass(), 0.1);
    check("hertz + epsd2", run_dt(law, periodic(), AdamsBashforth3::new(), 1, 2 * STEPS, 5e-6), 0x7f3a8103f9b3393c);
}

#[test]
fn pair_table_of_two_species() {
    let law = PairTable::new(2, LinearSpringDashpot::table1())
        .pair(0, 1, LinearSpringDashpot { mu: 0.3, ..LinearSpringDashpot::table1() })
        .wall(1, LinearSpringDashpot { mu: 0.2, kn: 2000.0, ..LinearSpringDashpot::table1() });
    let mut sim = SimulationBuilder::new()
        .law(law)
        .geometry(periodic())
        .species(Species::new("a", 2500.0, SizeDistribution::monodisperse(3e-3)))
        .species(Species::new("b", 2000.0, SizeDistribution::uniform_spread(2.5e-3, 0.1)))
        .dt(5e-6)
        .fill(Fill::lattice(1500))
        .seed(11)
        .threads(1)
        .build()
        .unwrap();
    sim.run_steps(2 * STEPS).unwrap();
    check("pair table", (sim.state_hash(), sim.neighbours().builds(), sim.contacts().len()), 0xb165be2d3f18cc07);
}
