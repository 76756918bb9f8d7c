//! The GPU backend's contact kernels (feature `gpu`) against the CPU's single-contact
//! evaluation, bitwise, for random contacts of every law and option the device has. Runs on
//! any Vulkan adapter with f64 (CI: Mesa's lavapipe, which does not fuse multiply–add).
#![cfg(feature = "gpu")]

use drumdem::contact::{
    Body, CoulombCap, FrictionLimit, HertzMindlin, LinearSpringDashpot, Material, TangentialUpdate, evaluate_pair,
    evaluate_wall,
};
use drumdem::geometry::{WallContact, WallId};
use drumdem::gpu::{GpuDevice, GpuLaw};
use drumdem::{Vec3, vec3};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn device() -> GpuDevice {
    GpuDevice::new().unwrap_or_else(|e| panic!("the GPU tests need a Vulkan adapter with f64: {e}"))
}

fn random_vec(rng: &mut ChaCha8Rng, scale: f64) -> Vec3 {
    vec3(rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0)) * scale
}

/// Pairs of spheres of radius 0.5–1.5 mm at random separations (most of them touching, some
/// apart, one coincident), random velocities, spins and springs (some zero, some sliding).
fn pairs(rng: &mut ChaCha8Rng, count: usize) -> (Vec<(Body, Body)>, Vec<Vec3>) {
    let mut pairs = Vec::with_capacity(count);
    let mut springs = Vec::with_capacity(count);
    for k in 0..count {
        let (ri, rj) = (rng.random_range(0.5e-3..1.5e-3), rng.random_range(0.5e-3..1.5e-3));
        let (mi, mj) = (2500.0 * 4.18879 * ri * ri * ri, 2500.0 * 4.18879 * rj * rj * rj);
        let dir = random_vec(rng, 1.0).normalize();
        let gap = if k == 0 { 0.0 } else { (ri + rj) * rng.random_range(0.9..1.02) };
        let xi = random_vec(rng, 0.01);
        let a = Body::new(xi, random_vec(rng, 0.5), random_vec(rng, 50.0), ri, mi);
        let b = Body::new(xi - dir * gap, random_vec(rng, 0.5), random_vec(rng, 50.0), rj, mj);
        pairs.push((a, b));
        springs.push(match k % 4 {
            0 => Vec3::zeros(),
            1 => random_vec(rng, 1e-3),
            _ => random_vec(rng, 1e-6),
        });
    }
    (pairs, springs)
}

fn walls(rng: &mut ChaCha8Rng, count: usize) -> (Vec<(Body, WallContact)>, Vec<Vec3>) {
    let mut contacts = Vec::with_capacity(count);
    let mut springs = Vec::with_capacity(count);
    for k in 0..count {
        let r = rng.random_range(0.5e-3..1.5e-3);
        let body = Body::new(
            random_vec(rng, 0.01),
            random_vec(rng, 0.5),
            random_vec(rng, 50.0),
            r,
            2500.0 * 4.18879 * r * r * r,
        );
        let normal = random_vec(rng, 1.0).normalize();
        let wall =
            WallContact::new(WallId(0), normal, r * rng.random_range(0.0..0.1), random_vec(rng, 0.2), k % 5 != 0);
        contacts.push((body, wall));
        springs.push(if k % 3 == 0 { Vec3::zeros() } else { random_vec(rng, 1e-4) });
    }
    (contacts, springs)
}

fn bits(v: &Vec3) -> [u64; 3] {
    [v.x.to_bits(), v.y.to_bits(), v.z.to_bits()]
}

/// Every pair and wall contact of `law` on the device equals the CPU's, bit for bit.
fn check<L: GpuLaw<History = Vec3>>(gpu: &GpuDevice, name: &str, law: &L, seed: u64) {
    let dt = 1e-5;
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let (pairs, springs) = pairs(&mut rng, 4000);
    let mut on_gpu = springs.clone();
    let forces = gpu.evaluate_pairs(law, &pairs, &mut on_gpu, dt).expect("pairs on the device");
    let mut touching = 0;
    for (k, ((a, b), spring)) in pairs.iter().zip(&springs).enumerate() {
        let mut cpu_spring = *spring;
        let cpu = evaluate_pair(law, a, b, &mut cpu_spring, dt);
        let g = &forces[k];
        touching += usize::from(cpu.overlap > 0.0);
        for (what, x, y) in [
            ("force on i", cpu.force_i, g.force_i),
            ("torque on i", cpu.torque_i, g.torque_i),
            ("torque on j", cpu.torque_j, g.torque_j),
            ("spring", cpu_spring, on_gpu[k]),
        ] {
            assert_eq!(bits(&x), bits(&y), "{name}: pair {k}, {what}: CPU {x:?}, GPU {y:?}");
        }
        assert_eq!(cpu.overlap.to_bits(), g.overlap.to_bits(), "{name}: pair {k}, overlap");
    }
    assert!(touching > 3000 && touching < 4000, "{name}: {touching} of 4000 pairs touch");
    let (contacts, springs) = walls(&mut rng, 2000);
    let mut on_gpu = springs.clone();
    let forces = gpu.evaluate_walls(law, &contacts, &mut on_gpu, dt).expect("walls on the device");
    for (k, ((body, wall), spring)) in contacts.iter().zip(&springs).enumerate() {
        let mut cpu_spring = *spring;
        let (f, t) = evaluate_wall(law, body, wall, &mut cpu_spring, dt);
        for (what, x, y) in [("force", f, forces[k].0), ("torque", t, forces[k].1), ("spring", cpu_spring, on_gpu[k])] {
            assert_eq!(bits(&x), bits(&y), "{name}: wall contact {k}, {what}: CPU {x:?}, GPU {y:?}");
        }
    }
}

#[test]
fn the_linear_law_on_the_device_is_the_cpus_bit_for_bit() {
    let gpu = device();
    eprintln!("adapter: {}", gpu.adapter());
    let paper = LinearSpringDashpot::table1();
    check(&gpu, "Table 1, midpoint", &paper, 1);
    check(&gpu, "Table 1, explicit", &LinearSpringDashpot::table1_explicit(), 2);
    let total = LinearSpringDashpot { cap: CoulombCap::TotalNormal, ..paper };
    check(&gpu, "Table 1, mu F_n on the cone", &total, 3);
    let slippery = LinearSpringDashpot { mu: 0.0, tangential: TangentialUpdate::Explicit, ..paper };
    check(&gpu, "mu = 0", &slippery, 4);
    // The composition of the same parts is the same law on the device too.
    check_composed(&gpu, &paper);
}

fn check_composed(gpu: &GpuDevice, law: &LinearSpringDashpot) {
    let composed = law.composed();
    let mut rng = ChaCha8Rng::seed_from_u64(9);
    let (pairs, springs) = pairs(&mut rng, 500);
    let mut plain: Vec<Vec3> = springs.clone();
    let mut parts: Vec<_> = springs.iter().map(|s| (*s, (), ())).collect();
    let a = gpu.evaluate_pairs(law, &pairs, &mut plain, 1e-5).unwrap();
    let b = gpu.evaluate_pairs(&composed, &pairs, &mut parts, 1e-5).unwrap();
    for k in 0..pairs.len() {
        assert_eq!(bits(&a[k].force_i), bits(&b[k].force_i), "composed law, pair {k}");
        assert_eq!(bits(&plain[k]), bits(&parts[k].0), "composed law, spring {k}");
    }
}

#[test]
fn hertz_mindlin_on_the_device_is_the_cpus_bit_for_bit() {
    let gpu = device();
    let glass = Material::new("glass", 5e6, 0.3, 0.6, 0.7);
    let law = HertzMindlin::mixed(&glass, &glass).unwrap();
    check(&gpu, "Hertz-Mindlin, mu F_n", &law, 5);
    check(&gpu, "Hertz-Mindlin, LIGGGHTS' spring-only limit", &law.with_friction_limit(FrictionLimit::SpringOnly), 6);
    check(&gpu, "Hertz-Mindlin, explicit", &law.with_tangential(TangentialUpdate::Explicit), 7);
}

#[test]
fn histories_of_the_wrong_length_are_refused() {
    let gpu = device();
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let (pairs, _) = pairs(&mut rng, 10);
    let mut springs = vec![Vec3::zeros(); 9];
    let e = gpu.evaluate_pairs(&LinearSpringDashpot::table1(), &pairs, &mut springs, 1e-5).unwrap_err();
    assert!(e.to_string().contains("10 contacts but 9 histories"), "{e}");
    assert!(gpu.evaluate_pairs(&LinearSpringDashpot::table1(), &[], &mut [], 1e-5).unwrap().is_empty());
}

/// Without a Vulkan driver the error says so, names no adapter and the packages to install
/// (the test runs itself again with the loader pointed at a driver file that does not exist).
#[test]
fn without_a_driver_the_error_names_the_packages() {
    const NAME: &str = "without_a_driver_the_error_names_the_packages";
    if std::env::var_os("DRUMDEM_GPU_TEST_NO_DRIVER").is_some() {
        let text = GpuDevice::new().expect_err("no driver, no device").to_string();
        assert!(text.starts_with("GPU backend on none: no Vulkan adapter"), "{text}");
        assert!(text.contains("libvulkan1") && text.contains("mesa-vulkan-drivers"), "{text}");
        return;
    }
    let out = std::process::Command::new(std::env::current_exe().unwrap())
        .args(["--exact", NAME, "--test-threads", "1"])
        .env("DRUMDEM_GPU_TEST_NO_DRIVER", "1")
        .env("VK_DRIVER_FILES", "/nonexistent/icd.json")
        .env("VK_ICD_FILENAMES", "/nonexistent/icd.json")
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success() && stdout.contains("1 passed"), "{stdout}\n{}", String::from_utf8_lossy(&out.stderr));
}
