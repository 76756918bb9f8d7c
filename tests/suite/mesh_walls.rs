//! Mesh walls in a simulation: a sphere rolling across a flat mesh of many triangles moves as
//! on a flat wall, the force of a mesh contact is the closed-form spring, and no particle
//! passes through a meshed drum turning at 30 rpm.

use crate::common_floor::Floor;

use drumdem::geometry::{Attachment, DrumEnds, MeshWall, Meshed, TriangleMesh};
use drumdem::prelude::*;

/// The floor y = 0 of this file's tests (unbounded, as the mesh it is compared with).
fn floor() -> Floor {
    Floor { bounds: None }
}

const R: f64 = 1.5e-3;

/// The plane y = 0 over [-h, h]² as `n` × `n` squares of two triangles each, diagonals
/// alternating (vertices shared by 4 or 8 triangles).
fn flat_mesh(n: usize, h: f64) -> TriangleMesh {
    let p = |i: usize, k: usize| vec3(-h + 2.0 * h * i as f64 / n as f64, 0.0, -h + 2.0 * h * k as f64 / n as f64);
    let mut t = Vec::new();
    for i in 0..n {
        for k in 0..n {
            let (a, b, c, d) = (p(i, k), p(i + 1, k), p(i + 1, k + 1), p(i, k + 1));
            if (i + k) % 2 == 0 {
                t.extend([[a, c, b], [a, d, c]]);
            } else {
                t.extend([[a, d, b], [b, d, c]]);
            }
        }
    }
    TriangleMesh::from_triangles("flat", &t).unwrap()
}

fn rolling<G: Geometry>(g: G) -> Simulation<LinearSpringDashpot, G, AdamsBashforth3> {
    // Resting on the plane, sliding and spinning across it diagonally.
    let p = ParticleInit::at_rest(vec3(-0.03, R - 1e-5, -0.02), R)
        .with_velocity(vec3(0.4, 0.0, 0.25))
        .with_angular_velocity(vec3(30.0, 0.0, -50.0));
    SimulationBuilder::new().geometry(g).add_particle(p).threads(1).build().unwrap()
}

#[test]
fn a_sphere_rolling_across_a_flat_mesh_moves_as_on_a_flat_wall() {
    let mesh = Meshed::new(FreeSpace, MeshWall::new(flat_mesh(40, 0.05)).unwrap().attached(Attachment::Fixed)).unwrap();
    let (mut a, mut b) = (rolling(floor()), rolling(mesh));
    // 0.15 s: the sphere slides, then rolls, about 4 cm across 2.5 mm squares: over faces,
    // edges and vertices of some 40 triangles. Force, motion and spin stay the flat wall's
    // bit for bit (so the force is as continuous as the flat wall's).
    for step in 0..15_000 {
        a.run_steps(1).unwrap();
        b.run_steps(1).unwrap();
        let (pa, pb) = (a.particles(), b.particles());
        assert_eq!(pa.positions()[0], pb.positions()[0], "position at step {step}");
        assert_eq!(pa.velocities()[0], pb.velocities()[0], "velocity at step {step}");
        assert_eq!(pa.angular_velocities()[0], pb.angular_velocities()[0], "spin at step {step}");
        assert_eq!(pa.forces()[0], pb.forces()[0], "force at step {step}");
    }
    let moved = b.particles().positions()[0] - vec3(-0.03, R, -0.02);
    assert!(moved.x.hypot(moved.z) > 0.03, "crossed {moved:?}");
}

#[test]
fn a_mesh_contact_pushes_with_the_closed_form_spring() {
    // One sphere pressed 20 µm into a facet of a still meshed drum, no gravity.
    let (big_r, n) = (0.05, 96u32);
    let apothem = big_r * (std::f64::consts::PI / f64::from(n)).cos();
    let phi = std::f64::consts::PI / f64::from(n);
    let delta = 2e-5;
    let rho = apothem - R + delta;
    let mesh = MeshWall::new(TriangleMesh::cylinder(big_r, 0.02, n, 3).unwrap()).unwrap();
    let drum = Meshed::new(DrumEnds::new(Drum::periodic(big_r, 0.02, 0.0)), mesh).unwrap();
    let mut sim = SimulationBuilder::new()
        .geometry(drum)
        .gravity(Vec3::zeros())
        .add_particle(ParticleInit::at_rest(vec3(rho * phi.cos(), rho * phi.sin(), 0.01), R))
        .threads(1)
        .build()
        .unwrap();
    sim.run_steps(1).unwrap();
    let kn = LinearSpringDashpot::table1().kn;
    let expected = -kn * delta * vec3(phi.cos(), phi.sin(), 0.0);
    let f = sim.particles().forces()[0];
    assert!((f - expected).norm() <= 1e-9 * kn * delta, "{f} against {expected}");
}

#[test]
fn no_particle_passes_through_a_meshed_drum_at_30_rpm() {
    let (big_r, n, l) = (0.05, 64u32, 0.02);
    let apothem = big_r * (std::f64::consts::PI / f64::from(n)).cos();
    for ends in ["periodic", "capped"] {
        let mesh = MeshWall::new(TriangleMesh::cylinder(big_r, l, n, 4).unwrap()).unwrap();
        let worst = if ends == "periodic" {
            let g = Meshed::new(DrumEnds::new(Drum::periodic(big_r, l, rpm(30.0))), mesh).unwrap();
            deepest(SimulationBuilder::new().geometry(g).fill(Fill::lattice(800)).threads(2).build().unwrap(), apothem)
        } else {
            let g = Meshed::new(DrumEnds::new(Drum::capped(big_r, l, rpm(30.0))), mesh).unwrap();
            deepest(SimulationBuilder::new().geometry(g).fill(Fill::lattice(800)).threads(2).build().unwrap(), apothem)
        };
        // The largest overlap with the facets over the run (bounded above by ρ + r − the
        // facets' apothem): a small fraction of the radius, as on the exact shell.
        assert!(worst < 0.1 * R, "{ends}: a particle reached {worst} m into the mesh");
    }
}

/// Runs 0.4 s (the bed lifted by the turning mesh and tumbling), returning the largest
/// overlap of a particle with the facets' circumscribed plane distance `apothem` seen every
/// 500 steps; every particle stays inside the drum.
fn deepest<G: Geometry>(mut sim: Simulation<LinearSpringDashpot, G, AdamsBashforth3>, apothem: f64) -> f64 {
    let mut worst: f64 = 0.0;
    for _ in 0..80 {
        sim.run_steps(500).unwrap();
        let p = sim.particles();
        for (x, r) in p.positions().iter().zip(p.radii()) {
            let rho = x.x.hypot(x.y);
            assert!(rho < apothem, "a centre at ρ = {rho} m left the drum");
            worst = worst.max(rho + r - apothem);
        }
    }
    let ke: f64 = {
        let p = sim.particles();
        p.velocities().iter().zip(p.masses()).map(|(v, m)| 0.5 * m * v.norm_squared()).sum()
    };
    assert!(ke > 0.0, "the bed moves");
    worst
}

#[test]
fn a_scene_file_runs_a_meshed_drum_and_refuses_what_it_cannot() {
    use drumdem::scene::Scene;
    let dir = std::env::temp_dir().join(format!("drumdem-mesh-scene-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    // The shell in millimetres, as CAD files often are.
    let stl = dir.join("shell_mm.stl");
    TriangleMesh::cylinder(30.0, 12.0, 48, 3).unwrap().write_stl(&stl).unwrap();
    let text = format!(
        "[drum]\nradius_m = 0.03\nlength_m = 0.012\nends = \"capped\"\nshell = \"mesh\"\nspeed_rpm = 30\n\
         [drum.mesh]\nfile = \"{}\"\nscale = 0.001\n[particles]\ncount = 150\n[run]\nthreads = 1\n",
        stl.display()
    );
    let mut sim = Scene::from_toml(&text).unwrap().build().unwrap();
    sim.run_steps(500).unwrap();
    assert!(sim.surface().is_some_and(|m| m.polygons.len() >= 96), "the frames draw the mesh");
    let refused = |t: &str| Scene::from_toml(t).and_then(|s| s.build().map(|_| ())).unwrap_err().to_string();
    assert!(refused("[drum]\nshell = \"mesh\"\n").contains("drum.mesh"));
    let e = refused("[drum.mesh]\nfile = \"x.stl\"\n");
    assert!(e.contains("drum.mesh") && e.contains("set shell"), "{e}");
    let e = refused("[drum]\nshell = \"mesh\"\n[drum.mesh]\nfile = \"/nonexistent/x.stl\"\n");
    assert!(e.contains("/nonexistent/x.stl"), "{e}");
    let e = refused(&text.replace("scale = 0.001", "scale = -1"));
    assert!(e.contains("drum.mesh.scale"), "{e}");
    // In metres the same file is a drum of 30 m: outside the 0.03 m drum, named.
    let e = refused(&text.replace("scale = 0.001\n", ""));
    assert!(e.contains("outside the container") && e.contains("shell_mm.stl"), "{e}");
    std::fs::remove_dir_all(&dir).unwrap();
}
