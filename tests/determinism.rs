//! Determinism contract: the same seed gives bitwise identical particle state after N steps
//! for any rayon thread count.

use drumdem::prelude::*;

fn state<G: Geometry>(sim: &Simulation<LinearSpringDashpot, G>) -> Vec<u64> {
    let p = sim.particles();
    let mut out = Vec::new();
    for i in 0..p.len() {
        for v in [p.positions()[i], p.velocities()[i], p.angular_velocities()[i], p.forces()[i]] {
            out.extend(v.iter().map(|c| c.to_bits()));
        }
        out.push(p.images()[i] as u64);
    }
    out.extend(sim.pair_history().iter().flat_map(|h| h.iter().map(|c| c.to_bits())));
    out
}

fn run<G: Geometry>(g: G, threads: usize, steps: u64) -> Vec<u64> {
    let mut sim =
        SimulationBuilder::new().geometry(g).fill(Fill::lattice(1500)).seed(11).threads(threads).build().unwrap();
    sim.run_steps(steps).unwrap();
    assert!(sim.neighbours().builds() > 1, "the test must cover neighbour rebuilds");
    state(&sim)
}

#[test]
fn periodic_drum_is_bitwise_identical_for_1_and_2_threads() {
    let g = Drum::periodic(0.03, 0.04, rpm(10.0));
    let a = run(g, 1, 4000);
    let b = run(g, 2, 4000);
    assert!(a == b, "1 and 2 threads differ");
}

#[test]
fn capped_drum_is_bitwise_identical_for_1_and_3_threads() {
    let g = Drum::capped(0.03, 0.04, rpm(10.0));
    let a = run(g, 1, 3000);
    let b = run(g, 3, 3000);
    assert!(a == b, "1 and 3 threads differ");
}

#[test]
fn different_seeds_differ() {
    let g = Drum::periodic(0.03, 0.04, rpm(10.0));
    let a = SimulationBuilder::new().geometry(g).fill(Fill::lattice(200)).seed(1).build().unwrap();
    let b = SimulationBuilder::new().geometry(g).fill(Fill::lattice(200)).seed(2).build().unwrap();
    assert_ne!(state(&a), state(&b));
}

/// Positions after 2000 steps with integrator `I` on `threads` threads, as bit patterns.
fn positions_with<I: Integrator + Clone>(integrator: I, threads: usize) -> Vec<u64> {
    let g = Drum::periodic(0.03, 0.04, rpm(10.0));
    let mut sim = SimulationBuilder::new()
        .geometry(g)
        .law(LinearSpringDashpot::table1_explicit())
        .fill(Fill::lattice(800))
        .seed(5)
        .threads(threads)
        .integrator(integrator)
        .build()
        .unwrap();
    sim.run_steps(2000).unwrap();
    sim.particles().positions().iter().flat_map(|x| x.iter().map(|c| c.to_bits()).collect::<Vec<_>>()).collect()
}

#[test]
fn other_integrators_are_bitwise_identical_across_thread_counts() {
    assert!(
        positions_with(VelocityVerlet::new(), 1) == positions_with(VelocityVerlet::new(), 2),
        "velocity Verlet differs between 1 and 2 threads"
    );
    assert!(
        positions_with(SymplecticEuler::new(), 1) == positions_with(SymplecticEuler::new(), 2),
        "symplectic Euler differs between 1 and 2 threads"
    );
}

#[test]
fn stepping_one_at_a_time_matches_run_steps_on_2_threads() {
    // `step()` runs the step's parallel regions on rayon; `run_steps(n)` on a team of
    // spinning threads. Both, and any mix of the two, give the same bits.
    let g = Drum::periodic(0.03, 0.04, rpm(10.0));
    let build = || SimulationBuilder::new().geometry(g).fill(Fill::lattice(800)).seed(3).threads(2).build().unwrap();
    let mut a = build();
    a.run_steps(1500).unwrap();
    let mut b = build();
    for _ in 0..700 {
        b.step().unwrap();
    }
    b.run_steps(800).unwrap();
    assert!(a.neighbours().builds() > 1, "the test must cover neighbour rebuilds");
    assert_eq!(a.steps(), b.steps());
    assert!(state(&a) == state(&b), "step() and run_steps() differ");
}

#[test]
fn simulations_running_side_by_side_give_the_same_bits() {
    // Two 2-thread simulations at once on one machine (more threads than cores on a 2-core
    // machine): the spinning team must neither deadlock nor change a bit.
    let g = Drum::periodic(0.03, 0.04, rpm(10.0));
    let build =
        |seed| SimulationBuilder::new().geometry(g).fill(Fill::lattice(600)).seed(seed).threads(2).build().unwrap();
    let alone: Vec<_> = [7, 8]
        .iter()
        .map(|&seed| {
            let mut s = build(seed);
            s.run_steps(600).unwrap();
            state(&s)
        })
        .collect();
    let together: Vec<_> = std::thread::scope(|scope| {
        let handles: Vec<_> = [7, 8]
            .iter()
            .map(|&seed| {
                scope.spawn(move || {
                    let mut s = build(seed);
                    s.run_steps(600).unwrap();
                    state(&s)
                })
            })
            .collect();
        handles.into_iter().map(|h| h.join().unwrap()).collect()
    });
    assert!(alone == together, "concurrent runs differ from runs alone");
}
