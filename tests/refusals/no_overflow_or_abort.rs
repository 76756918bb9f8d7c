//! Inputs that once corrupted a run silently or aborted the process: a particle fast enough
//! to overflow its periodic image counter, and lattice fills far too large to list.

use std::time::Instant;

use drumdem::prelude::*;

#[test]
fn an_image_counter_that_would_overflow_stops_the_run_instead_of_wrapping() {
    // 1e12 m/s along the axis of a 2 cm periodic cell: 5e8 periods per 1e-5 s step, so the
    // i32 counter would overflow in the fifth step. It used to saturate and wrap silently
    // (images = -1961633963, every step Ok). Such a speed is now refused where it is given
    // (at most 0.1 × period / dt, issue 18) ...
    let fast = SimulationBuilder::new()
        .geometry(Drum::periodic(0.02, 0.02, rpm(10.0)))
        .add_particle(ParticleInit::at_rest(vec3(0.0, 0.0, 0.01), 1.5e-3).with_velocity(vec3(0.0, 0.0, 1e12)))
        .dt(1e-5)
        .threads(1)
        .build();
    assert!(matches!(fast, Err(Error::InvalidParticle { id: 0, .. })), "{fast:?}");
    // ... and a particle that reaches it during the run (an absurd axial gravity of
    // 1.6e16 m/s² accelerates it past 1e12 m/s within a few steps) stops the run instead of
    // wrapping the counter.
    let mut sim = SimulationBuilder::new()
        .geometry(Drum::periodic(0.02, 0.02, rpm(10.0)))
        .add_particle(ParticleInit::at_rest(vec3(0.0, 0.0, 0.01), 1.5e-3))
        .gravity(vec3(0.0, 0.0, 1.6e16))
        .dt(1e-5)
        .threads(1)
        .build()
        .unwrap();
    let mut last = 0i32;
    let mut stopped = None;
    for step in 0..40 {
        match sim.run_steps(1) {
            Ok(()) => {
                let (image, z) = (sim.particles().images()[0], sim.particles().positions()[0].z);
                // The counter never decreases (never wraps); the step that cannot count its
                // crossings leaves it as it was and the position NaN, which stops the next
                // step at the latest.
                assert!(image >= last, "step {step}: {last} -> {image}, z = {z}");
                last = image;
            }
            Err(e) => {
                stopped = Some(e);
                break;
            }
        }
    }
    let err = stopped.expect("the run must stop instead of overflowing the counter");
    assert!(matches!(err, Error::NonFiniteState { id: 0, what: "position", .. }), "{err:?}");
    assert!(last >= 1_000_000_000, "it stopped at the overflow, not before: {last}");
}

#[test]
fn a_fill_that_cannot_fit_is_refused_before_any_site_is_listed() {
    // radius 100 m, 1e12 particles of 3 mm: at most 1.7e11 lattice sites fit. This used to
    // abort ("memory allocation of 4294967296 bytes failed").
    let t0 = Instant::now();
    let err = SimulationBuilder::new()
        .geometry(Drum::periodic(100.0, 0.152, rpm(10.0)))
        .fill(Fill::lattice(1_000_000_000_000))
        .threads(1)
        .build()
        .unwrap_err();
    match err {
        Error::FillImpossible { requested, available, .. } => {
            assert_eq!(requested, 1_000_000_000_000);
            assert!((1e11..2e11).contains(&(available as f64)), "{available}");
        }
        e => panic!("{e:?}"),
    }
    // A fill that would fit but needs more than 1e8 sites listed: refused by the site limit.
    let err = SimulationBuilder::new()
        .geometry(Drum::periodic(100.0, 0.152, rpm(10.0)))
        .fill(Fill::lattice(100_000_000_000))
        .threads(1)
        .build()
        .unwrap_err();
    assert!(matches!(err, Error::OutOfRange { .. }), "{err:?}");
    assert!(err.to_string().contains("min(1e8"), "{err}");
    println!("both refused in {:.3} s", t0.elapsed().as_secs_f64());
}

#[test]
fn the_same_scene_from_a_file_gives_a_typed_error() {
    let scene =
        drumdem::scene::Scene::from_toml("[drum]\nradius_m = 100\nspeed_rpm = 1\n[particles]\ncount = 1000000000000\n")
            .unwrap();
    let err = scene.periodic_builder().unwrap().build().unwrap_err();
    assert!(matches!(err, Error::FillImpossible { .. }), "{err:?}");
}
