//! Force chains from the forces a step applied (`Simulation::record_contacts`): pairs and
//! wall contacts (shell and lifters) summed per particle are its force, recording changes no
//! bit, and the record is the same for any thread count.

use drumdem::geometry::{LifterDrum, Lifters};
use drumdem::network::AppliedContacts;
use drumdem::prelude::*;

fn lifter_drum(threads: usize) -> Simulation<LinearSpringDashpot, LifterDrum<Periodic>> {
    SimulationBuilder::new()
        .geometry(LifterDrum::new(Drum::periodic(0.02, 0.02, rpm(30.0)), Lifters::new(4, 0.004, 0.002)))
        .fill(Fill::lattice(300))
        .seed(4)
        .threads(threads)
        .build()
        .unwrap()
}

/// Runs until the bed lies on the shell and against the lifters, then records one step.
fn recorded(threads: usize) -> (Simulation<LinearSpringDashpot, LifterDrum<Periodic>>, AppliedContacts) {
    let mut sim = lifter_drum(threads);
    sim.run_steps(8000).unwrap();
    sim.record_contacts(true);
    assert!(sim.applied_contacts().is_none(), "nothing recorded before a step");
    sim.step().unwrap();
    let net = sim.applied_contacts().unwrap();
    (sim, net)
}

#[test]
fn the_recorded_contacts_sum_to_each_particles_force() {
    let (sim, net) = recorded(1);
    let p = sim.particles();
    let g = vec3(0.0, -9.81, 0.0);
    let n = p.len();
    let (mut sum, mut scale) = (vec![Vec3::zeros(); n], vec![0.0f64; n]);
    for c in &net.pairs {
        let (i, j) = (c.i as usize, c.j as usize);
        sum[i] += c.force;
        sum[j] -= c.force;
        scale[i] += c.force.norm();
        scale[j] += c.force.norm();
        // The split is exact: normal part along the branch plus a perpendicular rest.
        let n_hat = -c.branch / c.branch.norm();
        assert!((c.force - n_hat * c.normal_force - c.tangential_force).norm() <= 1e-12 * c.force.norm());
        assert!(c.tangential_force.dot(&n_hat).abs() <= 1e-9 * c.force.norm());
        assert!(c.overlap > 0.0, "{c:?}");
    }
    for w in &net.walls {
        let i = w.i as usize;
        sum[i] += w.force;
        scale[i] += w.force.norm();
        // The contact point lies between the centre and the wall, r − δ/2 from the centre.
        let r = p.radii()[i];
        assert!(w.overlap > 0.0 && w.normal_force > 0.0, "{w:?}");
        assert!(((w.point - p.positions()[i]).norm() - (r - 0.5 * w.overlap)).abs() < 0.1 * r, "{w:?}");
    }
    for i in 0..n {
        let expect = p.forces()[i] - g * p.masses()[i];
        let tol = 1e-12 * (scale[i] + p.masses()[i] * 9.81);
        assert!((sum[i] - expect).norm() <= tol, "particle {i}: recorded {:?}, step's {:?}", sum[i], expect);
    }
    // Every kind of contact is there, with friction.
    assert!(net.pairs.len() > 300, "{} pairs", net.pairs.len());
    assert!(net.walls.iter().any(|w| w.wall == "the shell"));
    assert!(net.walls.iter().any(|w| w.wall.contains("lifter")), "walls: {:?}", walls(&net));
    assert!(net.pairs.iter().any(|c| c.tangential_force.norm() > 1e-3 * c.normal_force.abs()));
    assert!(net.walls.iter().any(|w| w.tangential_force.norm() > 1e-3 * w.normal_force));
    println!("{} pairs, {} wall contacts ({:?})", net.pairs.len(), net.walls.len(), walls(&net));
}

fn walls(net: &AppliedContacts) -> std::collections::BTreeSet<&str> {
    net.walls.iter().map(|w| w.wall.as_str()).collect()
}

#[test]
fn recording_changes_no_bit_and_reads_the_same_for_any_thread_count() {
    let (mut one, net1) = recorded(1);
    let (mut two, net2) = recorded(2);
    assert_eq!((net1.pairs.len(), net1.walls.len()), (net2.pairs.len(), net2.walls.len()));
    if let Some(k) = (0..net1.pairs.len()).find(|&k| net1.pairs[k] != net2.pairs[k]) {
        panic!("pair {k}: {:?} with 1 thread, {:?} with 2", net1.pairs[k], net2.pairs[k]);
    }
    if let Some(k) = (0..net1.walls.len()).find(|&k| net1.walls[k] != net2.walls[k]) {
        panic!("wall contact {k}: {:?} with 1 thread, {:?} with 2", net1.walls[k], net2.walls[k]);
    }
    assert_eq!(net1, net2, "the record of 1 and 2 threads");
    let mut plain = lifter_drum(1);
    plain.run_steps(8001).unwrap();
    assert_eq!(plain.state_hash(), one.state_hash());
    for s in [&mut one, &mut two, &mut plain] {
        s.run_steps(50).unwrap();
    }
    assert_eq!(plain.state_hash(), one.state_hash());
    assert_eq!(plain.state_hash(), two.state_hash());
    one.record_contacts(false);
    assert!(one.applied_contacts().is_none());
}

#[test]
fn paraview_frames_carry_the_applied_contacts_and_refuse_without_a_record() {
    let dir = std::env::temp_dir().join(format!("drumdem-applied-{}", std::process::id()));
    let mut sim = lifter_drum(1);
    sim.record_contacts(true);
    let id = sim.attach(4000, drumdem::vtk::VtkOutput::new(&dir).unwrap().with_applied_contacts()).unwrap();
    sim.run_steps(8000).unwrap();
    assert!(sim.observer::<drumdem::vtk::VtkOutput>(id).unwrap().error().is_none());
    let net = sim.applied_contacts().unwrap();
    let text = String::from_utf8_lossy(&std::fs::read(dir.join("contacts_00008000.vtp")).unwrap()).into_owned();
    let lines = net.pairs.len() + net.walls.len();
    assert!(net.walls.len() > 10 && text.contains(&format!("NumberOfLines=\"{lines}\"")), "{lines}");
    for array in ["normal_force", "tangential_force", "force", "overlap", "wall"] {
        assert!(text.contains(&format!("Name=\"{array}\"")), "{array}");
    }
    // The frame at attach, before any step, has no lines.
    let first = String::from_utf8_lossy(&std::fs::read(dir.join("contacts_00000000.vtp")).unwrap()).into_owned();
    assert!(first.contains("NumberOfLines=\"0\""));
    // Without the record the frame says what to do, and the run stops on it.
    let mut plain = lifter_drum(1);
    let err = plain.attach(10, drumdem::vtk::VtkOutput::new(&dir).unwrap().with_applied_contacts()).unwrap_err();
    assert!(err.to_string().contains("record_contacts(true)"), "{err}");
    std::fs::remove_dir_all(&dir).unwrap();
}
