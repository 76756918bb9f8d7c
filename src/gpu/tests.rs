//! The device's force pass against the CPU engine's, on the paper's spun-up beds: every
//! particle's force and torque and every spring, bit for bit (on a driver that does not fuse
//! multiply–add: lavapipe in CI).

use super::GpuDevice;
use super::law::GpuLaw;
use crate::contact::{CoulombCap, HertzMindlin, LinearSpringDashpot, Material, TangentialUpdate};
use crate::geometry::{Drum, Ends, rpm};
use crate::integrator::AdamsBashforth3;
use crate::io::read_lammps_data;
use crate::math::Vec3;
use crate::particles::Fill;
use crate::simulation::{Simulation, SimulationBuilder};

fn device() -> GpuDevice {
    GpuDevice::new().unwrap_or_else(|e| panic!("the GPU tests need a Vulkan adapter with f64: {e}"))
}

fn spun_up<L: GpuLaw, E: Ends>(file: &str, law: L, drum: Drum<E>) -> Simulation<L, Drum<E>, AdamsBashforth3> {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("peers/data").join(file);
    let atoms = read_lammps_data(&path).expect("the shipped spun-up state");
    SimulationBuilder::new()
        .law(law)
        .geometry(drum)
        .threads(1)
        .density(atoms[0].density)
        .add_particles(atoms.iter().map(|a| a.init))
        .build()
        .expect("the reference drum")
}

fn bits(v: &[Vec3]) -> Vec<[u64; 3]> {
    v.iter().map(|x| [x.x.to_bits(), x.y.to_bits(), x.z.to_bits()]).collect()
}

/// Runs `warm` CPU steps (so that springs build up), then for steps without a rebuild
/// compares the device's force pass on the state before the step with what the CPU's step
/// evaluated; at least `compared` such steps.
fn compare<L: GpuLaw, E: Ends>(
    gpu: &GpuDevice,
    name: &str,
    mut sim: Simulation<L, Drum<E>, AdamsBashforth3>,
    warm: u64,
    compared: usize,
    springs: usize,
) {
    sim.run_steps(warm).unwrap();
    let mut done = 0;
    let mut touching = 0;
    for _ in 0..4 * compared {
        let on_gpu = gpu.drum_forces(&sim).expect("the force pass on the device");
        let (first, second) = (sim.contacts.neighbours.first().to_vec(), sim.contacts.neighbours.second().to_vec());
        let ids = sim.particles.ids.clone();
        sim.step().unwrap();
        let same_list = sim.contacts.neighbours.first() == first.as_slice()
            && sim.contacts.neighbours.second() == second.as_slice()
            && sim.particles.ids == ids;
        if !same_list {
            continue; // the step rebuilt the list first: the device saw the old one
        }
        let p = &sim.particles;
        let n = p.len();
        for (what, cpu, dev) in [("force", &p.forces, &on_gpu.forces), ("torque", &p.torques, &on_gpu.torques)] {
            let (c, d) = (bits(cpu), bits(dev));
            if let Some(i) = (0..n).find(|&i| c[i] != d[i]) {
                panic!("{name}, step {}: particle {i}'s {what}: CPU {:?}, GPU {:?}", sim.step, cpu[i], dev[i]);
            }
        }
        let cpu_pairs: Vec<Vec3> = sim.contacts.pair_history.iter().map(L::spring).collect();
        assert_eq!(bits(&cpu_pairs), bits(&on_gpu.pair_springs), "{name}: pair springs");
        let slots = sim.contacts.wall_slots;
        let shell = sim.contacts.slot_of[Drum::<E>::SHELL.0 as usize] as usize;
        let cpu_walls: Vec<Vec3> = (0..n).map(|i| L::spring(&sim.contacts.wall_history[i * slots + shell])).collect();
        assert_eq!(bits(&cpu_walls), bits(&on_gpu.wall_springs), "{name}: shell springs");
        touching = cpu_pairs.iter().filter(|s| **s != Vec3::zeros()).count();
        done += 1;
        if done == compared {
            break;
        }
    }
    assert_eq!(done, compared, "{name}: too few steps without a rebuild");
    assert!(touching > springs, "{name}: only {touching} pairs with a spring");
    eprintln!("{name}: {compared} steps bitwise, {touching} springs, {} particles", sim.particles.len());
}

#[test]
fn the_capped_drum_s_forces_on_the_device_are_the_cpus() {
    let gpu = device();
    let drum = Drum::capped(0.05, 0.152, rpm(10.0));
    compare(
        &gpu,
        "capped, Table 1",
        spun_up("state_spun_walls.data", LinearSpringDashpot::table1(), drum),
        100,
        3,
        10_000,
    );
}

#[test]
fn the_periodic_drum_s_forces_on_the_device_are_the_cpus() {
    let gpu = device();
    let drum = Drum::periodic(0.05, 0.152, rpm(10.0));
    let law = LinearSpringDashpot { cap: CoulombCap::TotalNormal, ..LinearSpringDashpot::table1() }
        .with_tangential(TangentialUpdate::Explicit);
    compare(&gpu, "periodic, mu F_n, explicit", spun_up("state_spun_pbc.data", law, drum), 100, 3, 10_000);
}

#[test]
fn hertz_mindlin_forces_on_the_device_are_the_cpus() {
    let gpu = device();
    let glass = Material::new("glass", 5e6, 0.3, 0.6, 0.7);
    let law = HertzMindlin::mixed(&glass, &glass).unwrap();
    let sim = SimulationBuilder::new()
        .law(law)
        .geometry(Drum::capped(0.03, 0.03, rpm(30.0)))
        .fill(Fill::lattice(2000))
        .dt(2e-6)
        .threads(1)
        .build()
        .unwrap();
    compare(&gpu, "Hertz-Mindlin, lattice fill", sim, 20_000, 3, 1_000);
}

/// `steps` steps on the device (the CPU taking the rebuilds) against `steps` on the CPU, from
/// the same state: the same state hash, the same forces and springs.
fn run_both<L: GpuLaw, E: Ends>(
    gpu: &GpuDevice,
    name: &str,
    make: impl Fn() -> Simulation<L, Drum<E>, AdamsBashforth3>,
    steps: u64,
) {
    let (mut cpu, mut dev) = (make(), make());
    let builds = cpu.contacts.neighbours.builds();
    let t0 = std::time::Instant::now();
    cpu.run_steps(steps).unwrap();
    let t_cpu = t0.elapsed().as_secs_f64();
    let t0 = std::time::Instant::now();
    let run = gpu.run_steps(&mut dev, steps).unwrap();
    assert_eq!(run.device_steps + run.cpu_steps, steps, "{name}: {run:?}");
    assert!(run.device_steps > steps * 3 / 4, "{name}: {run:?}");
    let t_dev = t0.elapsed().as_secs_f64();
    assert_eq!(dev.step, cpu.step, "{name}: steps");
    assert_eq!(bits(&dev.particles.forces), bits(&cpu.particles.forces), "{name}: forces");
    let springs =
        |s: &Simulation<L, Drum<E>, AdamsBashforth3>| s.contacts.pair_history.iter().map(L::spring).collect::<Vec<_>>();
    assert_eq!(bits(&springs(&dev)), bits(&springs(&cpu)), "{name}: pair springs");
    assert_eq!(dev.state_hash(), cpu.state_hash(), "{name}: state hash after {steps} steps");
    let rebuilt = cpu.contacts.neighbours.builds() - builds;
    eprintln!(
        "{name}: {steps} steps ({run:?}), {rebuilt} builds, the same hash {:016x}; CPU {t_cpu:.2} s, device {t_dev:.2} s",
        cpu.state_hash()
    );
}

#[test]
fn steps_on_the_device_are_the_cpus_bit_for_bit() {
    let gpu = device();
    run_both(
        &gpu,
        "capped, Table 1",
        || spun_up("state_spun_walls.data", LinearSpringDashpot::table1(), Drum::capped(0.05, 0.152, rpm(10.0))),
        300,
    );
    run_both(
        &gpu,
        "periodic, Table 1",
        || spun_up("state_spun_pbc.data", LinearSpringDashpot::table1(), Drum::periodic(0.05, 0.152, rpm(10.0))),
        300,
    );
}

#[test]
fn observers_see_the_device_s_steps() {
    use crate::simulation::{Frame, Observer};
    struct Log(std::sync::Arc<std::sync::Mutex<Vec<(u64, u64)>>>);
    impl Observer for Log {
        fn observe(&mut self, frame: &Frame<'_>) {
            let h = frame.particles.positions.iter().fold(0u64, |h, x| h.rotate_left(5) ^ x.z.to_bits());
            self.0.lock().unwrap().push((frame.step, h));
        }
    }
    let gpu = device();
    let make = || spun_up("state_spun_walls.data", LinearSpringDashpot::table1(), Drum::capped(0.05, 0.152, rpm(10.0)));
    let (mut cpu, mut dev) = (make(), make());
    let (a, b) = (std::sync::Arc::default(), std::sync::Arc::default());
    cpu.attach(37, Log(std::sync::Arc::clone(&a))).unwrap();
    dev.attach(37, Log(std::sync::Arc::clone(&b))).unwrap();
    cpu.run_steps(120).unwrap();
    gpu.run_steps(&mut dev, 120).unwrap();
    let (a, b) = (a.lock().unwrap().clone(), b.lock().unwrap().clone());
    assert_eq!(a.iter().map(|x| x.0).collect::<Vec<_>>(), vec![0, 37, 74, 111]);
    assert_eq!(a, b, "the observers saw other states");
}

#[test]
fn a_step_that_trips_the_guard_fails_as_on_the_cpu() {
    // The spun-up bed's deepest contacts are a few per cent of a radius: a guard at 2 %
    // trips within a few hundred steps. The device stops there and the CPU replays the
    // submission, so the error (step, particles, overlap) is the CPU's.
    let gpu = device();
    let make = || {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("peers/data/state_spun_walls.data");
        let atoms = read_lammps_data(&path).unwrap();
        SimulationBuilder::new()
            .law(LinearSpringDashpot::table1())
            .geometry(Drum::capped(0.05, 0.152, rpm(10.0)))
            .threads(1)
            .max_overlap_fraction(0.02)
            .density(atoms[0].density)
            .add_particles(atoms.iter().map(|a| a.init))
            .build()
    };
    let (mut cpu, mut dev) = match (make(), make()) {
        (Ok(a), Ok(b)) => (a, b),
        (Err(e), _) | (_, Err(e)) => panic!("the scene: {e}"),
    };
    let on_cpu = cpu.run_steps(2000).expect_err("the guard trips on the CPU");
    // The same steps in two calls: the first ends before the error, and says the device
    // took most of its steps; the second trips the guard.
    let run = gpu.run_steps(&mut dev, 500).expect("500 steps before the guard trips");
    assert!(run.device_steps > 400 && run.replayed_steps == 0, "{run:?}");
    let replays = super::step::REPLAYS.load(std::sync::atomic::Ordering::Relaxed);
    let on_dev = gpu.run_steps(&mut dev, 1500).expect_err("the guard trips on the device");
    let replayed = super::step::REPLAYS.load(std::sync::atomic::Ordering::Relaxed) - replays;
    assert!(replayed >= 1, "the device did not see the guard trip: the CPU took the step");
    assert_eq!(on_cpu.to_string(), on_dev.to_string());
    assert!(matches!(on_cpu, crate::error::Error::ExcessiveOverlap { .. }), "{on_cpu}");
    assert_eq!(dev.state_hash(), cpu.state_hash(), "the state at the error");
    eprintln!("both: {on_cpu}");
}

#[test]
fn a_checkpoint_of_a_device_run_continues_on_the_cpu_and_back() {
    let gpu = device();
    let make = || spun_up("state_spun_pbc.data", LinearSpringDashpot::table1(), Drum::periodic(0.05, 0.152, rpm(10.0)));
    let mut reference = make();
    reference.run_steps(240).unwrap();
    // 120 steps on the device, checkpointed, restored into a fresh simulation, 60 on the CPU,
    // checkpointed again, restored, 60 more on the device: the CPU's run of 240.
    let mut dev = make();
    gpu.run_steps(&mut dev, 120).unwrap();
    let mut cpu = make();
    cpu.restore_bytes(&dev.checkpoint_bytes()).unwrap();
    cpu.run_steps(60).unwrap();
    let mut back = make();
    back.restore_bytes(&cpu.checkpoint_bytes()).unwrap();
    let run = gpu.run_steps(&mut back, 60).unwrap();
    assert!(run.device_steps > 40, "{run:?}");
    assert_eq!(back.state_hash(), reference.state_hash());
}

#[test]
fn two_device_runs_give_the_same_hash() {
    let gpu = device();
    let make = || spun_up("state_spun_pbc.data", LinearSpringDashpot::table1(), Drum::periodic(0.05, 0.152, rpm(10.0)));
    let (mut a, mut b) = (make(), make());
    gpu.run_steps(&mut a, 150).unwrap();
    let second = GpuDevice::new().unwrap();
    let run = second.run_steps(&mut b, 150).unwrap();
    assert!(run.device_steps > 140, "{run:?}");
    assert_eq!(a.state_hash(), b.state_hash());
}

#[test]
fn a_pair_table_runs_on_the_device_with_the_cpus_bits() {
    use crate::contact::PairTable;
    let gpu = device();
    let paper = LinearSpringDashpot::table1();
    let table = PairTable::new(2, paper)
        .pair(0, 1, LinearSpringDashpot { kn: 1200.0, mu: 0.3, ..paper })
        .pair(1, 1, LinearSpringDashpot { eta_n: 0.3, ..paper })
        .wall(1, LinearSpringDashpot { mu: 0.5, ..paper });
    let make = || {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("peers/data/state_spun_walls.data");
        let atoms = read_lammps_data(&path).unwrap();
        SimulationBuilder::new()
            .law(table.clone())
            .geometry(Drum::capped(0.05, 0.152, rpm(10.0)))
            .threads(1)
            .density(atoms[0].density)
            .add_particles(atoms.iter().enumerate().map(|(k, a)| a.init.with_species((k % 2) as u16)))
            .build()
            .unwrap()
    };
    compare(&gpu, "two species, a pair table", make(), 100, 3, 10_000);
    run_both(&gpu, "two species, a pair table", make, 300);
    // The single-contact kernels take one law: a table is refused, not read as its first
    // entry.
    let a = crate::contact::Body::new(Vec3::zeros(), Vec3::zeros(), Vec3::zeros(), 1e-3, 1e-5);
    let b = crate::contact::Body::new(Vec3::new(1.9e-3, 0.0, 0.0), Vec3::zeros(), Vec3::zeros(), 1e-3, 1e-5);
    let e = gpu.evaluate_pairs(&table, &[(a, b)], &mut [Vec3::zeros()], 1e-5).unwrap_err();
    assert!(e.to_string().contains("a pair table needs the particles' species"), "{e}");
}
