//! Rigid clumps of spheres in the simulation: a clump at rest stays at rest, contacts
//! balance momentum and angular momentum, a dissipative bounce never gains energy, the
//! members of a clump never meet, and the bits are those of any thread count and of a
//! restored checkpoint.

use crate::common_floor::Floor;

use drumdem::geometry::Aabb;
use drumdem::math::Quat;
use drumdem::particles::clump::ClumpTemplate;
use drumdem::prelude::*;

/// The floor y = 0 of this file's tests.
fn floor() -> Floor {
    Floor { bounds: Some(Aabb { min: vec3(-0.05, 0.0, -0.05), max: vec3(0.05, 0.1, 0.05) }) }
}

const D: f64 = 3e-3;

fn shaped(template: ClumpTemplate) -> Species {
    Species::new("clumps", 2500.0, SizeDistribution::monodisperse(D)).with_shape(template)
}

fn dimer() -> ClumpTemplate {
    ClumpTemplate::dimer(1.0, 1.0).unwrap()
}

/// The dimer's long axis (its smallest principal moment: the template's x) turned onto z.
fn along_z() -> Quat {
    Quat::from_axis_angle(&Vec3::y_axis(), std::f64::consts::FRAC_PI_2)
}

#[test]
fn a_dimer_lying_on_a_floor_stays_at_rest() {
    let t = dimer();
    let scale = 0.5 * D / t.equivalent_radius();
    let r = t.spheres()[0].radius * scale;
    let mut sim = SimulationBuilder::new()
        .geometry(floor())
        .species(shaped(t))
        .add_particle(ParticleInit::at_rest(vec3(0.0, r, 0.0), 0.5 * D).with_orientation(along_z()))
        .threads(1)
        .build()
        .unwrap();
    // It sinks into the floor by m g / k and the dashpot damps the bounce; then it rests.
    sim.run_for(0.2).unwrap();
    let g = sim.grains();
    let (v, w) = (g.velocities()[0], g.angular_velocities()[0]);
    assert!(v.norm() < 1e-7 && w.norm() < 1e-4, "still moving: v {v:?} m/s, ω {w:?} rad/s");
    let x = g.positions()[0];
    assert!(x.x.abs() < 1e-9 && x.z.abs() < 1e-9, "drifted to {x:?}");
    // Still lying flat along z: both spheres at one height.
    let p = sim.particles().positions();
    assert!((p[0].y - p[1].y).abs() < 1e-9, "tilted: heights {} and {}", p[0].y, p[1].y);
    let axis = sim.orientations().unwrap()[0] * Vec3::x();
    assert!(axis.z.abs() > 1.0 - 1e-9, "turned: long axis {axis:?}");
}

#[test]
fn spheres_of_one_clump_never_meet() {
    // A lone tetrahedral clump in free space, no gravity: its overlapping spheres exert no
    // force on each other, so it stays exactly at rest.
    let mut sim = SimulationBuilder::new()
        .species(shaped(ClumpTemplate::tetrahedron(1.0, 1.0).unwrap()))
        .add_particle(ParticleInit::at_rest(Vec3::zeros(), 0.5 * D))
        .gravity(Vec3::zeros())
        .threads(1)
        .build()
        .unwrap();
    let before = sim.particles().positions().to_vec();
    sim.run_steps(100).unwrap();
    assert_eq!(sim.particles().positions(), &before[..]);
    assert!(sim.particles().forces().iter().all(|f| *f == Vec3::zeros()));
}

/// Two rocks thrown at each other off centre, spinning, in free space without gravity.
fn collision(threads: usize) -> Simulation<LinearSpringDashpot, FreeSpace, AdamsBashforth3> {
    SimulationBuilder::new()
        .species(shaped(ClumpTemplate::rock(1.0).unwrap()))
        .add_particle(
            ParticleInit::at_rest(vec3(-1.5 * D, 0.2 * D, 0.0), 0.5 * D)
                .with_velocity(vec3(0.5, 0.0, 0.05))
                .with_angular_velocity(vec3(0.0, 0.0, 30.0)),
        )
        .add_particle(
            ParticleInit::at_rest(vec3(1.5 * D, -0.2 * D, 0.0), 0.5 * D)
                .with_velocity(vec3(-0.5, 0.0, 0.0))
                .with_angular_velocity(vec3(10.0, 0.0, 0.0)),
        )
        .gravity(Vec3::zeros())
        .seed(3)
        .threads(threads)
        .build()
        .unwrap()
}

/// Total linear momentum and angular momentum about the origin (orbital + spin) of the
/// clumps.
fn momenta(sim: &Simulation<LinearSpringDashpot, FreeSpace, AdamsBashforth3>) -> (Vec3, Vec3) {
    let g = sim.grains();
    let spins = sim.clump_angular_momenta().unwrap();
    let mut p = Vec3::zeros();
    let mut l = Vec3::zeros();
    for (k, spin) in spins.iter().enumerate() {
        let mv = g.velocities()[k] * g.masses()[k];
        p += mv;
        l += g.positions()[k].cross(&mv) + spin;
    }
    (p, l)
}

#[test]
fn contacts_between_clumps_balance_momentum_and_angular_momentum() {
    let mut sim = collision(1);
    let (p0, l0) = momenta(&sim);
    let mut touched = 0;
    let mut worst: f64 = 0.0;
    for _ in 0..4000 {
        sim.run_steps(1).unwrap();
        let g = sim.grains();
        let (f, t) = (g.forces(), g.torques());
        if f[0] != Vec3::zeros() {
            touched += 1;
            // Newton's third law for the bodies, and the torques about the origin cancel.
            let scale = f[0].norm();
            assert!((f[0] + f[1]).norm() <= 1e-12 * scale, "forces {:?} {:?}", f[0], f[1]);
            let x = g.positions();
            let net = x[0].cross(&f[0]) + t[0] + x[1].cross(&f[1]) + t[1];
            // The laws' tangential torque acts at the radius, not at the contact point half
            // the overlap inside it (as LIGGGHTS's and the sphere engine's do): the torques
            // about the origin cancel to the overlap's lever arm, δ |F_t| < 0.01 D |F|.
            assert!(net.norm() <= 0.01 * scale * D, "net torque {net:?} N m");
            worst = worst.max(net.norm() / (scale * D));
        }
    }
    assert!(touched > 20, "the rocks met in {touched} steps");
    eprintln!("{touched} steps in contact; largest net torque / (|F| D): {worst:e}");
    let (p1, l1) = momenta(&sim);
    let pscale = p0.norm().max(1e-30) + 2.0 * sim.grains().masses()[0] * 0.5;
    assert!((p1 - p0).norm() <= 1e-12 * pscale, "momentum {p0:?} → {p1:?}");
    let lscale = l0.norm() + pscale * D;
    assert!((l1 - l0).norm() <= 1e-3 * lscale, "angular momentum {l0:?} → {l1:?}");
}

#[test]
fn a_clump_bouncing_on_a_floor_never_gains_energy() {
    let g = 9.81;
    let mut sim = SimulationBuilder::new()
        .geometry(floor())
        .species(shaped(ClumpTemplate::tetrahedron(1.0, 1.2).unwrap()))
        .add_particle(
            ParticleInit::at_rest(vec3(0.0, 3.0 * D, 0.0), 0.5 * D)
                .with_velocity(vec3(0.1, -0.3, 0.0))
                .with_angular_velocity(vec3(5.0, -20.0, 40.0)),
        )
        .gravity(vec3(0.0, -g, 0.0))
        .seed(11)
        .threads(1)
        .build()
        .unwrap();
    let energy = |s: &Simulation<LinearSpringDashpot, Floor, AdamsBashforth3>| {
        let b = s.grains();
        s.kinetic_energy() + b.masses()[0] * g * b.positions()[0].y
    };
    let e0 = energy(&sim);
    let mut highest = e0;
    let mut contacts = 0;
    for _ in 0..20_000 {
        sim.run_steps(1).unwrap();
        let e = energy(&sim);
        // The dashpot and friction only take energy; the integrator's own error is far
        // below this (measured: see the closing note).
        assert!(e <= e0 * (1.0 + 1e-6), "energy {e} J above the start {e0} J");
        highest = highest.max(e);
        contacts += usize::from(sim.particles().forces().iter().any(|f| f.y > 0.0));
    }
    assert!(contacts > 50, "it touched the floor in {contacts} steps");
    assert!(energy(&sim) < 0.9 * e0, "a dissipative bounce lost only {} of {e0} J", e0 - energy(&sim));
    eprintln!("highest energy / start − 1: {:e}", highest / e0 - 1.0);
}

fn drum(threads: usize) -> Simulation<LinearSpringDashpot, Drum<Periodic>, AdamsBashforth3> {
    SimulationBuilder::new()
        .geometry(Drum::periodic(0.02, 0.012, rpm(30.0)))
        .species(shaped(ClumpTemplate::tetrahedron(1.0, 1.0).unwrap()).volume_fraction(1.0))
        .species(Species::new("spheres", 2500.0, SizeDistribution::monodisperse(D)))
        .fill(Fill::lattice(120))
        .seed(5)
        .threads(threads)
        .build()
        .unwrap()
}

#[test]
fn a_clump_drum_has_the_same_bits_on_one_and_two_threads_and_across_a_checkpoint() {
    let (mut a, mut b) = (drum(1), drum(2));
    assert!(a.particles().len() > a.grains().len(), "no clumps in the fill");
    a.run_steps(1500).unwrap();
    b.run_steps(1500).unwrap();
    assert_eq!(a.state_hash(), b.state_hash());
    let saved = a.checkpoint_bytes();
    a.run_steps(500).unwrap();
    let mut c = drum(2);
    c.restore_bytes(&saved).unwrap();
    c.run_steps(500).unwrap();
    assert_eq!(a.state_hash(), c.state_hash());
    assert_eq!(a.particles().positions(), c.particles().positions());
    // A sphere scene's checkpoint does not restore into a clump scene.
    let spheres = SimulationBuilder::new()
        .geometry(Drum::periodic(0.02, 0.012, rpm(30.0)))
        .sizes(SizeDistribution::monodisperse(D))
        .fill(Fill::lattice(120))
        .build()
        .unwrap();
    assert!(c.restore_bytes(&spheres.checkpoint_bytes()).is_err());
}

fn refused(text: &str) -> drumdem::Error {
    drumdem::scene::Scene::from_toml(text).and_then(|s| s.build().map(|_| ())).unwrap_err()
}

#[test]
fn a_scene_file_names_a_shape_and_refuses_an_unknown_one() {
    let text = "[particles]\ncount = 60\nshape = \"dimer\"\n";
    let sim = drumdem::scene::Scene::from_toml(text).unwrap().build().unwrap();
    assert_eq!(sim.particles().len(), 120, "two spheres per dimer");
    let err = refused("[particles]\nshape = \"cube\"\n");
    let msg = err.to_string();
    assert!(msg.contains("particles.shape") && msg.contains("cube") && msg.contains("tetrahedron"), "{msg}");
    let missing = "[[species]]\nname = \"a\"\nshape_file = \"no/such/template.txt\"\n";
    let err = refused(missing);
    assert!(err.to_string().contains("species[0].shape_file"), "{err}");
}

/// The clump step's bits, recorded: a mixed clump and sphere drum after 1 000 steps on AB3,
/// and dimers under velocity Verlet (its own order of kicks and rotations). A change that
/// alters them says so and records them again.
#[test]
fn clump_state_hashes_are_the_recorded_ones() {
    let mut a = drum(2);
    a.run_steps(1000).unwrap();
    let mut vv = SimulationBuilder::new()
        .geometry(Drum::capped(0.02, 0.012, rpm(30.0)))
        .law(LinearSpringDashpot::table1_explicit())
        .integrator(VelocityVerlet::new())
        .species(shaped(dimer()))
        .fill(Fill::lattice(60))
        .seed(9)
        .threads(2)
        .build()
        .unwrap();
    vv.run_steps(1000).unwrap();
    let got = (a.state_hash(), vv.state_hash());
    println!("clump hashes: {:#018x} {:#018x}", got.0, got.1);
    assert_eq!(got, (0xad06896d36587dc9, 0x316bdaebcb2c53c3));
}
