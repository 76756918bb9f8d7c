//! Poured (random loose) fills and the contact network: poured particles never start
//! overlapping, the bed settles and says how long it took, bad regions are refused by name;
//! the contact network finds every touching pair, across a periodic seam too.

use drumdem::geometry::{Aabb, LifterDrum, Lifters, WallClock};
use drumdem::network::contact_network;
use drumdem::prelude::*;

/// Half the volume in 2 mm spheres, half in 4 mm ones (the 2 mm ones need dt = 5 µs).
fn two_species(b: SimulationBuilder) -> SimulationBuilder {
    b.dt(5e-6)
        .species(Species::new("small", 2500.0, SizeDistribution::monodisperse(2e-3)).volume_fraction(0.5))
        .species(Species::new("large", 2500.0, SizeDistribution::monodisperse(4e-3)).volume_fraction(0.5))
}

/// Every pair and every wall: nothing overlaps.
fn assert_no_overlap<G: Geometry>(p: &Particles, g: &G) {
    let (x, r) = (p.positions(), p.radii());
    for i in 0..p.len() {
        for j in i + 1..p.len() {
            let d = g.min_image(x[i] - x[j]).norm();
            assert!(d >= r[i] + r[j], "particles {i} and {j} overlap by {}", r[i] + r[j] - d);
        }
        let mut walls = 0;
        g.wall_contacts(&x[i], r[i], &WallClock::default(), |_| walls += 1);
        assert_eq!(walls, 0, "particle {i} at {} touches a wall", x[i]);
        assert!(g.contains(&x[i]));
    }
}

#[test]
fn poured_particles_never_start_overlapping() {
    let capped = Drum::capped(0.03, 0.03, 0.0);
    let sim =
        two_species(SimulationBuilder::new()).geometry(capped).fill(Fill::poured(1500)).threads(1).build().unwrap();
    assert_eq!(sim.particles().len(), 1500);
    let small = sim.particles().species().iter().filter(|&&s| s == 0).count();
    // Half the volume in spheres of half the diameter: 8 small for each large one.
    assert!((small as f64 / 1500.0 - 8.0 / 9.0).abs() < 0.03, "{small} small of 1500");
    assert_no_overlap(sim.particles(), &capped);
    // Across the periodic seam, and around lifters.
    let periodic = Drum::periodic(0.03, 0.02, 0.0);
    let sim =
        two_species(SimulationBuilder::new()).geometry(periodic).fill(Fill::poured(1000)).threads(1).build().unwrap();
    assert_no_overlap(sim.particles(), &periodic);
    let lifters = LifterDrum::new(Drum::periodic(0.03, 0.02, 0.0), Lifters::new(6, 0.006, 0.003));
    let sim =
        two_species(SimulationBuilder::new()).geometry(lifters).fill(Fill::poured(1000)).threads(1).build().unwrap();
    assert_no_overlap(sim.particles(), &lifters);
    // The same seed gives the same fill; another seed another.
    let again =
        two_species(SimulationBuilder::new()).geometry(lifters).fill(Fill::poured(1000)).threads(1).build().unwrap();
    assert_eq!(again.particles().positions(), sim.particles().positions());
    let other = two_species(SimulationBuilder::new())
        .geometry(lifters)
        .fill(Fill::poured(1000))
        .seed(8)
        .threads(1)
        .build()
        .unwrap();
    assert_ne!(other.particles().positions(), sim.particles().positions());
}

#[test]
fn a_poured_bed_settles_and_says_how_long_it_took() {
    // Poured from the upper half of a still drum.
    let region = Aabb { min: vec3(-0.03, 0.0, 0.0), max: vec3(0.03, 0.03, 0.012) };
    let poured = || {
        SimulationBuilder::new()
            .geometry(Drum::periodic(0.03, 0.012, 0.0))
            .fill(Fill::poured(250).in_region(region))
            .threads(1)
            .build()
            .unwrap()
    };
    let mut sim = poured();
    assert!(sim.particles().positions().iter().all(|x| x.y > 0.0));
    let s = sim.settle(3.0, 1e-5).unwrap();
    assert!(s.settled && s.energy_per_mass <= 1e-5, "{s:?}");
    // Free fall from at least the axis to the bed takes more than √(2 · 0.01 / g) = 45 ms.
    assert!(s.time > 0.045 && s.time < 3.0, "{s:?}");
    let mean_y = sim.particles().positions().iter().map(|x| x.y).sum::<f64>() / 250.0;
    assert!(mean_y < -0.015, "the bed lies at the bottom: mean height {mean_y}");
    // A time limit too short: reported, not an error.
    let mut again = poured();
    let s = again.settle(0.01, 1e-5).unwrap();
    assert!(!s.settled && (s.time - 0.01).abs() < 1e-9, "{s:?}");
    assert!(again.settle(1.0, 0.0).unwrap_err().to_string().contains("kinetic energy"));
    assert!(again.settle(f64::NAN, 1e-5).is_err());
    // A limit of more than 2^53 steps is refused at once (it saturated and never returned).
    assert!(again.settle(1e300, 1e-5).unwrap_err().to_string().contains("2^53"));
}

#[test]
fn bad_poured_fills_name_the_parameter() {
    let drum = Drum::periodic(0.03, 0.012, 0.0);
    let outside = Aabb { min: vec3(-0.03, 0.0, 0.0), max: vec3(0.03, 0.05, 0.012) };
    let e = SimulationBuilder::new().geometry(drum).fill(Fill::poured(10).in_region(outside)).build().unwrap_err();
    assert!(e.to_string().contains("fill region"), "{e}");
    let inverted = Aabb { min: vec3(0.01, 0.0, 0.0), max: vec3(0.0, 0.01, 0.01) };
    let e = SimulationBuilder::new().geometry(drum).fill(Fill::poured(10).in_region(inverted)).build().unwrap_err();
    assert!(e.to_string().contains("fill region"), "{e}");
    // Far more than a random fill can hold.
    let e = SimulationBuilder::new().geometry(drum).fill(Fill::poured(20_000)).build().unwrap_err();
    assert!(matches!(e, Error::FillImpossible { .. }), "{e}");
    // Counts no memory could hold are refused before anything is drawn or allocated (they
    // panicked on capacity overflow or aborted on a failed allocation).
    for count in [usize::MAX, 1 << 40, 100_000_000] {
        let e = SimulationBuilder::new().geometry(drum).fill(Fill::poured(count)).build().unwrap_err();
        assert!(matches!(e, Error::FillImpossible { .. }) && e.to_string().contains("smallest diameter"), "{e}");
    }
    // Free space has nothing to fill.
    let e = SimulationBuilder::new().geometry(FreeSpace).fill(Fill::poured(10)).build().unwrap_err();
    assert!(matches!(e, Error::FillImpossible { .. }), "{e}");
}

#[test]
fn contact_network_finds_every_touching_pair() {
    let law = LinearSpringDashpot::table1();
    // A settled poured bed: the network against every pair by brute force.
    let drum = Drum::periodic(0.03, 0.012, 0.0);
    let mut sim = SimulationBuilder::new().geometry(drum).fill(Fill::poured(400)).threads(1).build().unwrap();
    sim.settle(2.0, 1e-5).unwrap();
    let p = sim.particles();
    let net = contact_network(p, &law, &drum);
    let mut brute = Vec::new();
    for i in 0..p.len() {
        for j in i + 1..p.len() {
            let d = drum.min_image(p.positions()[i] - p.positions()[j]).norm();
            if d < p.radii()[i] + p.radii()[j] {
                brute.push((i as u32, j as u32));
            }
        }
    }
    let found: Vec<(u32, u32)> = net.iter().map(|c| (c.i, c.j)).collect();
    assert_eq!(found, brute);
    assert!(net.len() > 400, "a settled bed has about 2.5 contacts per particle or more: {}", net.len());
    // The normal force is the spring–dashpot's, k_n δ − c_n (v_i − v_j)·n with
    // c_n = 2 η_n √(m_ij k_n) and n from j to i, not below zero.
    let mut loaded = 0;
    for c in &net {
        let (i, j) = (c.i as usize, c.j as usize);
        let n = -c.branch / c.branch.norm();
        let (mi, mj) = (p.masses()[i], p.masses()[j]);
        let cn = 2.0 * law.eta_n * (mi * mj / (mi + mj) * law.kn).sqrt();
        let want = (law.kn * c.overlap - cn * (p.velocities()[i] - p.velocities()[j]).dot(&n)).max(0.0);
        assert!((c.normal_force - want).abs() <= 1e-9 * want.abs() + 1e-15, "{c:?}: want {want}");
        loaded += usize::from(c.normal_force > 0.5 * law.kn * c.overlap);
    }
    assert!(loaded * 10 > 9 * net.len(), "at rest the springs dominate: {loaded} of {}", net.len());
    // A pair across the periodic seam, pressed by 0.1 mm.
    let (r, l) = (1.5e-3, 0.012);
    let sim = SimulationBuilder::new()
        .geometry(Drum::periodic(0.03, l, 0.0))
        .gravity(Vec3::zeros())
        .add_particle(ParticleInit::at_rest(vec3(0.0, 0.0, 0.001), r))
        .add_particle(ParticleInit::at_rest(vec3(0.0, 0.0, l - 0.0019), r))
        .threads(1)
        .build()
        .unwrap();
    let net = contact_network(sim.particles(), &law, sim.geometry());
    assert_eq!(net.len(), 1);
    let c = net[0];
    assert!((c.overlap - 1e-4).abs() < 1e-12 && (c.normal_force - law.kn * 1e-4).abs() < 1e-9, "{c:?}");
    // The branch leaves the cell across the seam, from the first centre to the second.
    let a = sim.particles().positions()[c.i as usize];
    let b = sim.particles().positions()[c.j as usize];
    assert!((c.branch.norm() - 2.9e-3).abs() < 1e-12 && (a + c.branch - b).norm() > 0.01, "{c:?}");
}
