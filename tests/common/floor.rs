//! A frictional floor y = 0 and nothing else, the flat wall several tests roll and drop
//! things on (included with `#[path]`).

use drumdem::geometry::{Aabb, Wall, WallClock, WallContact, WallId};
use drumdem::prelude::*;

/// The plane y = 0 as one frictional, still wall; `bounds`: the box the builder's search
/// spans (`None`: unbounded, as free space).
#[derive(Debug, Clone, Copy)]
pub struct Floor {
    pub bounds: Option<Aabb>,
}

impl Geometry for Floor {
    fn period(&self) -> Option<f64> {
        None
    }
    fn walls(&self) -> Vec<Wall> {
        vec![Wall::new("the floor", true)]
    }
    fn wall_contacts(&self, x: &Vec3, r: f64, _: &WallClock, mut f: impl FnMut(WallContact)) {
        if x.y < r {
            f(WallContact::new(WallId(0), vec3(0.0, 1.0, 0.0), r - x.y, Vec3::zeros(), true));
        }
    }
    fn bounds(&self) -> Option<Aabb> {
        self.bounds
    }
    fn validate(&self, _: f64, _: f64) -> drumdem::Result<()> {
        Ok(())
    }
    fn contains(&self, x: &Vec3) -> bool {
        x.y >= 0.0
    }
    fn lattice_sites(&self, _: f64, _: f64, _: &Vec3) -> Option<Vec<Vec3>> {
        None
    }
}
