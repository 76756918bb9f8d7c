//! Issue 36, item 3: the memory a scene needs is estimated before anything large is
//! allocated and refused, with the estimate and the limit, above the machine's available
//! memory or the builder's limit; the estimate bounds what a built simulation holds.
//! (One test binary of its own: the peak resident size it reads is the process's.)

use drumdem::prelude::*;

/// The process's peak resident set (VmHWM), bytes; `None` off Linux.
fn peak_rss() -> Option<f64> {
    let s = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = s.lines().find(|l| l.starts_with("VmHWM:"))?;
    line.split_whitespace().nth(1)?.parse::<f64>().ok().map(|kb| kb * 1024.0)
}

#[test]
fn a_scene_of_2e7_particles_is_refused_with_its_estimate_before_it_allocates() {
    // The audit's scene: 2e7 Table 1 spheres in a drum of radius 0.5 m and length 1 m. It
    // passed every check, ran 146 s and aborted at 5.2 GB in the overlap check.
    let scene = || SimulationBuilder::table1(Drum::capped(0.5, 1.0, rpm(10.0))).fill(Fill::lattice(20_000_000));
    let estimate = scene().memory_estimate();
    println!("2e7 particles: estimate {:.4} GB", estimate / 1e9);
    // The particle state and the AB3 history alone are 2e7 x (178 + 144) bytes = 6.4 GB.
    assert!(estimate > 6.4e9 && estimate < 4e10, "{estimate:e}");
    let before = peak_rss();
    let err = scene().memory_limit(4_000_000_000).threads(1).build().unwrap_err();
    println!("{err}");
    match &err {
        Error::OutOfMemory { particles, estimate: e, limit, source_of_limit, parts } => {
            assert_eq!(*particles, 20_000_000);
            assert_eq!(*e, estimate);
            assert_eq!(*limit, 4e9);
            assert!(source_of_limit.contains("memory_limit"), "{source_of_limit}");
            assert!(parts.contains("particle state") && parts.contains("pair list"), "{parts}");
        }
        e => panic!("{e:?}"),
    }
    let text = err.to_string();
    assert!(text.contains(&format!("{:.4} GB", estimate / 1e9)) && text.contains("4.0000 GB"), "{text}");
    // Refused before the fill listed a site or made a particle: the process's peak resident
    // size grew by far less than the 0.7 GB of the fill's sites alone.
    if let (Some(a), Some(b)) = (before, peak_rss()) {
        println!("peak resident size {:.1} MB -> {:.1} MB", a / 1e6, b / 1e6);
        assert!(b - a < 1e8, "the refused build allocated {:.0} MB", (b - a) / 1e6);
    }
    // Without a limit of its own, the machine's available memory is the limit.
    if let Ok(text) = std::fs::read_to_string("/proc/meminfo") {
        let line = text.lines().find(|l| l.starts_with("MemAvailable:")).unwrap();
        let available = line.split_whitespace().nth(1).unwrap().parse::<f64>().unwrap() * 1024.0;
        println!("MemAvailable {:.4} GB", available / 1e9);
        // A scene estimated at well over it (5e7 particles, over 50 GB) is refused naming it.
        let big = SimulationBuilder::table1(Drum::capped(0.7, 1.5, 0.0)).fill(Fill::lattice(50_000_000));
        println!("5e7 particles: estimate {:.4} GB", big.memory_estimate() / 1e9);
        if big.memory_estimate() > 1.2 * available {
            let err = big.threads(1).build().unwrap_err();
            println!("{err}");
            assert!(
                matches!(&err, Error::OutOfMemory { source_of_limit, .. } if source_of_limit.contains("MemAvailable") || source_of_limit.contains("cgroup")),
                "{err:?}"
            );
        }
    }
}

#[test]
fn the_estimate_bounds_what_a_built_drum_holds() {
    let builder = SimulationBuilder::table1(Drum::<Periodic>::table1()).seed(1).threads(1);
    let estimate = builder.memory_estimate();
    let mut sim = builder.build().unwrap();
    sim.run_steps(2000).unwrap();
    let held = sim.memory_bytes() as f64;
    let pairs = sim.neighbours().len() as f64 / sim.particles().len() as f64;
    println!(
        "Table 1: estimate {:.4} MB, held {:.4} MB after 2000 steps, {pairs:.2} pairs per particle",
        estimate / 1e6,
        held / 1e6
    );
    assert!(estimate >= held, "the estimate {estimate:e} is below what the simulation holds {held:e}");
    assert!(estimate < 4.0 * held, "the estimate {estimate:e} is far above {held:e}");
    // A limit below the estimate refuses the same scene; one above builds it.
    let small = SimulationBuilder::table1(Drum::<Periodic>::table1()).memory_limit((0.9 * estimate) as u64).build();
    assert!(matches!(small, Err(Error::OutOfMemory { .. })), "{small:?}");
    assert!(
        SimulationBuilder::table1(Drum::<Periodic>::table1()).memory_limit((1.1 * estimate) as u64).build().is_ok()
    );
}

#[test]
fn the_overlap_check_still_names_the_first_overlapping_pair() {
    // Three particles, 1 and 2 overlapping by 60 % of a radius across the periodic seam.
    let r = 1.5e-3;
    let b = SimulationBuilder::new()
        .geometry(Drum::periodic(0.02, 0.02, 0.0))
        .add_particle(ParticleInit::at_rest(vec3(0.0, 0.0, 0.01), r))
        .add_particle(ParticleInit::at_rest(vec3(0.005, 0.0, 0.0195), r))
        .add_particle(ParticleInit::at_rest(vec3(0.005, 0.0, 0.0195 + 2.0 * r - 0.6 * r - 0.02), r))
        .threads(1)
        .build();
    match b {
        Err(Error::InitialOverlap { id: 1, other: 2, overlap, .. }) => assert!((overlap - 0.6 * r).abs() < 1e-12),
        other => panic!("{other:?}"),
    }
}
