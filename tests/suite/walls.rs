//! Walls a user geometry declares: each frictional wall has its own tangential history slot
//! per particle, errors print the wall's name, and speed changes and surfaces go through the
//! `Geometry` trait.

use drumdem::geometry::{Aabb, SurfaceMesh, Wall, WallClock, WallContact, WallId};
use drumdem::prelude::*;

/// A corner: a frictional floor y = 0 and a frictional wall x = 0, both still, and a
/// frictionless back plate z = 0 that moves along +x at `speed` (m/s).
#[derive(Debug, Clone, Copy)]
struct Corner {
    speed: f64,
}

impl Geometry for Corner {
    fn period(&self) -> Option<f64> {
        None
    }
    fn walls(&self) -> Vec<Wall> {
        vec![Wall::new("the floor", true), Wall::new("the side wall", true), Wall::new("the back plate", false)]
    }
    fn wall_contacts(&self, x: &Vec3, r: f64, _: &WallClock, mut f: impl FnMut(WallContact)) {
        let still = Vec3::zeros();
        if x.y < r {
            f(WallContact::new(WallId(0), vec3(0.0, 1.0, 0.0), r - x.y, still, true));
        }
        if x.x < r {
            f(WallContact::new(WallId(1), vec3(1.0, 0.0, 0.0), r - x.x, still, true));
        }
        if x.z < r {
            f(WallContact::new(WallId(2), vec3(0.0, 0.0, 1.0), r - x.z, vec3(self.speed, 0.0, 0.0), false));
        }
    }
    fn bounds(&self) -> Option<Aabb> {
        Some(Aabb { min: vec3(0.0, 0.0, 0.0), max: vec3(0.05, 0.05, 0.05) })
    }
    fn validate(&self, _: f64, _: f64) -> drumdem::Result<()> {
        Ok(())
    }
    fn contains(&self, x: &Vec3) -> bool {
        x.x >= 0.0 && x.y >= 0.0 && x.z >= 0.0 && x.x <= 0.05 && x.y <= 0.05 && x.z <= 0.05
    }
    fn lattice_sites(&self, _: f64, _: f64, _: &Vec3) -> Option<Vec<Vec3>> {
        None
    }
    fn set_angular_velocity(&mut self, omega: f64) -> drumdem::Result<()> {
        // Not a rotating container; let the test see the call arrive.
        self.speed = omega;
        Ok(())
    }
    fn surface(&self, _: f64) -> Option<SurfaceMesh> {
        let mut m = SurfaceMesh::default();
        m.points = vec![vec3(0.0, 0.0, 0.0), vec3(0.05, 0.0, 0.0), vec3(0.05, 0.0, 0.05), vec3(0.0, 0.0, 0.05)];
        m.velocities = vec![Vec3::zeros(); 4];
        m.polygons = vec![vec![0, 1, 2, 3]];
        Some(m)
    }
}

const R: f64 = 1.5e-3;

/// A sphere pressed into the corner by gravity (down and towards the side wall), sliding
/// along z.
fn corner(vz: f64) -> Simulation<LinearSpringDashpot, Corner> {
    SimulationBuilder::new()
        .geometry(Corner { speed: 0.0 })
        .gravity(vec3(-5.0, -9.81, 0.0))
        .add_particle(ParticleInit::at_rest(vec3(R * 0.999, R * 0.999, 0.02), R).with_velocity(vec3(0.0, 0.0, vz)))
        .threads(1)
        .build()
        .unwrap()
}

#[test]
fn each_frictional_wall_keeps_its_own_spring() {
    let mut sim = corner(0.002);
    assert_eq!(sim.wall_slots(), 2, "two frictional walls, two slots");
    sim.run_steps(200).unwrap();
    let h = sim.wall_history();
    let (floor, side) = (h[0], h[1]);
    // Both springs are loaded, each in its own wall's tangent plane: the floor's has no y
    // component, the side wall's no x component. A shared slot would mix the two.
    assert!(floor.norm() > 0.0 && side.norm() > 0.0, "floor {floor}, side {side}");
    assert!(floor.y.abs() <= 1e-12 * floor.norm(), "floor spring {floor} leaves the floor's plane");
    assert!(side.x.abs() <= 1e-12 * side.norm(), "side spring {side} leaves the side wall's plane");
    assert!(floor.z != 0.0 && side.z != 0.0, "both springs follow the sliding along z");
}

#[test]
fn a_slot_resets_when_its_wall_is_left_and_the_other_stays() {
    let mut sim = corner(0.002);
    sim.run_steps(100).unwrap();
    assert!(sim.wall_history()[1].norm() > 0.0);
    // Turn the push towards the side wall around: the sphere leaves it, stays on the floor.
    let mut away = SimulationBuilder::new()
        .geometry(Corner { speed: 0.0 })
        .gravity(vec3(30.0, -9.81, 0.0))
        .add_particle(ParticleInit::at_rest(vec3(R * 0.999, R * 0.999, 0.02), R).with_velocity(vec3(0.0, 0.0, 0.002)))
        .threads(1)
        .build()
        .unwrap();
    let mut left_side = false;
    for _ in 0..3000 {
        away.step().unwrap();
        let x = away.particles().positions()[0];
        if x.x > R * 1.01 {
            left_side = true;
            assert_eq!(away.wall_history()[1], Vec3::zeros(), "the side wall's spring outlived the contact");
            assert!(x.y < R, "still on the floor");
            assert!(away.wall_history()[0].norm() > 0.0, "the floor's spring was reset too");
        }
    }
    assert!(left_side, "the sphere must leave the side wall");
}

#[test]
fn an_overlap_error_names_the_wall() {
    let mut sim = SimulationBuilder::new()
        .geometry(Corner { speed: 0.0 })
        .gravity(Vec3::zeros())
        .add_particle(ParticleInit::at_rest(vec3(0.02, 0.02, R * 0.3), R))
        .threads(1)
        .build()
        .unwrap();
    let e = sim.step().unwrap_err().to_string();
    assert!(e.contains("the back plate"), "{e}");
}

#[test]
fn speed_changes_and_surfaces_go_through_the_trait() {
    let mut sim = corner(0.0);
    sim.set_drum_speed(0.25).unwrap();
    assert_eq!(sim.geometry().speed, 0.25);
    let mut free = SimulationBuilder::new().add_particle(ParticleInit::at_rest(Vec3::zeros(), R)).build().unwrap();
    assert!(free.set_drum_speed(1.0).is_err(), "free space does not rotate");
    let dir = std::env::temp_dir().join(format!("drumdem-walls-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    drumdem::vtk::write_surface(dir.join("corner.vtp"), sim.geometry(), sim.phase(), sim.time()).unwrap();
    let text = String::from_utf8_lossy(&std::fs::read(dir.join("corner.vtp")).unwrap()).into_owned();
    assert!(text.contains("NumberOfPolys=\"1\""), "{text}");
    assert!(drumdem::vtk::write_surface(dir.join("none.vtp"), &FreeSpace, 0.0, 0.0).is_err());
    std::fs::remove_dir_all(&dir).unwrap();
}
