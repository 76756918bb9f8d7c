//! The container: free space, or a horizontal drum whose ends are periodic or capped.
//!
//! The drum axis is the z axis. The shell is the cylinder x² + y² = R² rotating at angular
//! velocity Ω about +z, for z in `[0, L]`. The two ends are chosen by a type parameter
//! ([`Periodic`] or [`Capped`]), so a scene pays only for the boundary it has: the periodic
//! wrap ([`Geometry::wrap`]) and the minimum image ([`Geometry::min_image`]) compile to nothing
//! for capped drums and free space, and the end plates compile to nothing for periodic drums.

mod drum;
mod lifters;
mod mesh;

pub use drum::{Capped, Drum, Ends, Periodic, rpm};
pub use lifters::{LifterContact, LifterDrum, LifterFeature, Lifters, MAX_LIFTERS};
pub use mesh::{Attachment, DEFAULT_FEATURE_ANGLE_DEGREES, DrumEnds, MAX_TRIANGLES, MeshWall, Meshed, TriangleMesh};

use crate::error::{Error, Result};
use crate::math::Vec3;

/// A wall of a geometry: its index in [`Geometry::walls`].
///
/// Open-ended: a geometry declares as many walls as it has (a drum with lifters declares a
/// face and an edge per lifter). Each frictional wall has its own tangential history slot
/// per particle, so a particle touching two walls at once drives two independent springs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct WallId(pub u16);

/// What a geometry says about one of its walls ([`Geometry::walls`]).
#[derive(Debug, Clone, PartialEq, Eq)]
#[non_exhaustive]
pub struct Wall {
    /// The name errors print ("the shell", "the end plate at z = 0").
    pub name: String,
    /// Whether contacts with it have friction, and so a tangential history per particle.
    /// Every [`WallContact`] with this wall must carry the same flag.
    pub frictional: bool,
    /// Frictional walls of one group share one history slot per particle
    /// ([`Wall::in_history_group`]); `None` (the default) gives the wall a slot of its own.
    pub history_group: Option<u16>,
}

/// The history slot of a frictionless wall ([`history_slots`]).
pub(crate) const NO_SLOT: u16 = u16::MAX;

/// Most wall-history slots a geometry may need (the touched slots of one particle are a
/// 64-bit mask): frictional walls outside a history group, plus groups.
pub(crate) const MAX_HISTORY_SLOTS: usize = 64;

/// The tangential-history slot of each of `walls` ([`NO_SLOT`] for a frictionless one): one
/// per frictional wall outside a history group, one per group, in wall order; and how many
/// slots that makes.
pub(crate) fn history_slots(walls: &[Wall]) -> (Vec<u16>, usize) {
    let mut groups: Vec<(u16, u16)> = Vec::new();
    let mut next = 0u16;
    let mut slot_of = Vec::with_capacity(walls.len());
    for w in walls {
        let slot = match (w.frictional, w.history_group) {
            (false, _) => NO_SLOT,
            (true, None) => {
                next = next.saturating_add(1);
                next - 1
            }
            (true, Some(g)) => match groups.iter().find(|(k, _)| *k == g) {
                Some(&(_, slot)) => slot,
                None => {
                    next = next.saturating_add(1);
                    groups.push((g, next - 1));
                    next - 1
                }
            },
        };
        slot_of.push(slot);
    }
    (slot_of, usize::from(next))
}

/// The name of wall `id` among `walls` (a geometry's [`Geometry::walls`]), or `wall <id>`
/// for an id the geometry does not list.
pub(crate) fn wall_name(walls: &[Wall], id: WallId) -> String {
    walls.get(id.0 as usize).map_or_else(|| format!("wall {}", id.0), |w| w.name.clone())
}

impl Wall {
    /// A wall named `name`, frictional or not, with a history slot of its own.
    pub fn new(name: impl Into<String>, frictional: bool) -> Self {
        Wall { name: name.into(), frictional, history_group: None }
    }

    /// The same wall in history group `group`: all frictional walls of a group share one
    /// history slot per particle, which keeps memory flat when a geometry has many walls
    /// (the faces of `N` lifters). The geometry promises that no particle touches two walls
    /// of one group at once, and that a particle cannot pass from one wall of a group to
    /// another between two steps without a step off both (walls of a group are more than a
    /// particle's travel in one step apart); then each wall behaves as if it had its own
    /// slot. A second contact within one group in one evaluation gets a fresh history that
    /// is not kept.
    pub fn in_history_group(mut self, group: u16) -> Self {
        self.history_group = Some(group);
        self
    }
}

/// The clock a geometry's walls move by, as [`Geometry::wall_contacts`] sees it.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub struct WallClock {
    /// Simulated time, s.
    pub time: f64,
    /// Rotation angle of the container about +z since the start, rad: the time integral of
    /// [`Geometry::angular_velocity`] (continuous across speed changes), so walls that turn
    /// with the shell (lifters) are placed by it.
    pub angle: f64,
    /// cos and sin of `angle`, computed once per step for the walls that turn.
    rotation: (f64, f64),
}

impl WallClock {
    /// The clock at `time` (s) with the container turned by `angle` (rad).
    pub fn new(time: f64, angle: f64) -> Self {
        let (s, c) = angle.sin_cos();
        WallClock { time, angle, rotation: (c, s) }
    }

    /// `(cos angle, sin angle)`.
    #[inline(always)]
    pub fn rotation(&self) -> (f64, f64) {
        self.rotation
    }
}

impl Default for WallClock {
    /// Time 0, angle 0.
    fn default() -> Self {
        Self::new(0.0, 0.0)
    }
}

/// A surface for visualisation ([`Geometry::surface`]): points, polygons over them and a
/// velocity per point, as `vtk::write_surface` writes them for ParaView.
#[derive(Debug, Clone, PartialEq, Default)]
#[non_exhaustive]
pub struct SurfaceMesh {
    /// Points, m.
    pub points: Vec<Vec3>,
    /// Velocity of the wall material at each point, m/s.
    pub velocities: Vec<Vec3>,
    /// Polygons, each a list of point indices.
    pub polygons: Vec<Vec<u32>>,
    /// Further per-point scalars (name, one value per point), written as point data.
    pub scalars: Vec<(String, Vec<f64>)>,
}

/// One particle–wall contact, as the geometry sees it.
///
/// Built with [`WallContact::new`] (and [`WallContact::with_angular_velocity`] for a
/// rotating wall).
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub struct WallContact {
    /// Which wall (an index into the geometry's [`Geometry::walls`]).
    pub wall: WallId,
    /// Unit normal pointing from the wall into the particle.
    pub normal: Vec3,
    /// Overlap δ > 0, m.
    pub overlap: f64,
    /// Velocity of the wall material at the contact point, m/s.
    pub wall_velocity: Vec3,
    /// Whether the wall exerts friction (the shell) or only a normal force (end plates); the
    /// same as the wall's [`Wall::frictional`].
    pub frictional: bool,
    /// Angular velocity of the wall, rad/s (the drum's Ω ẑ for the shell; zero for a wall
    /// that does not turn): what a rolling-resistance law measures the particle's rolling
    /// against.
    pub wall_angular_velocity: Vec3,
}

impl WallContact {
    /// A contact with wall `wall`: unit normal from the wall into the particle, overlap (m),
    /// velocity of the wall material at the contact point (m/s), whether the wall is
    /// frictional; the wall does not turn.
    pub fn new(wall: WallId, normal: Vec3, overlap: f64, wall_velocity: Vec3, frictional: bool) -> Self {
        WallContact { wall, normal, overlap, wall_velocity, frictional, wall_angular_velocity: Vec3::zeros() }
    }

    /// The same contact with a wall turning at `omega` (rad/s).
    pub fn with_angular_velocity(mut self, omega: Vec3) -> Self {
        self.wall_angular_velocity = omega;
        self
    }
}

/// The form of a geometry's minimum-image convention ([`Geometry::min_image_kind`]).
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub enum MinImage {
    /// `min_image` returns its argument.
    Identity,
    /// Period `L` (m, finite and positive) along z: `min_image` subtracts `L` from d.z when
    /// d.z > L/2, adds it when d.z < −L/2, and leaves x, y alone.
    AxialPeriod(f64),
    /// Anything else.
    Custom,
}

/// Axis-aligned box, m.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Aabb {
    /// Lower corner.
    pub min: Vec3,
    /// Upper corner.
    pub max: Vec3,
}

/// A container for particles. Implemented by [`FreeSpace`] and [`Drum`].
///
/// The methods called per particle per step are `#[inline]` and generic code is
/// monomorphised over the implementing type, so a geometry without walls does no wall work.
///
/// A geometry of one's own: a box with a frictional floor (walls beyond the floor are left
/// out for brevity).
///
/// ```
/// use drumdem::prelude::*;
/// use drumdem::geometry::{Aabb, Wall, WallClock, WallContact, WallId};
///
/// #[derive(Debug, Clone, Copy)]
/// struct Floor;
///
/// impl Geometry for Floor {
///     fn period(&self) -> Option<f64> {
///         None
///     }
///     fn walls(&self) -> Vec<Wall> {
///         vec![Wall::new("the floor", true)]
///     }
///     fn wall_contacts(&self, x: &Vec3, r: f64, _: &WallClock, mut f: impl FnMut(WallContact)) {
///         if x.y < r {
///             f(WallContact::new(WallId(0), vec3(0.0, 1.0, 0.0), r - x.y, Vec3::zeros(), true));
///         }
///     }
///     fn bounds(&self) -> Option<Aabb> {
///         Some(Aabb { min: vec3(-0.1, 0.0, -0.1), max: vec3(0.1, 0.2, 0.1) })
///     }
///     fn validate(&self, _: f64, _: f64) -> drumdem::Result<()> {
///         Ok(())
///     }
///     fn contains(&self, x: &Vec3) -> bool {
///         x.y >= 0.0
///     }
///     fn lattice_sites(&self, _: f64, _: f64, _: &Vec3) -> Option<Vec<Vec3>> {
///         None
///     }
/// }
///
/// // A sphere dropped onto the floor comes to rest on it.
/// let mut sim = SimulationBuilder::new()
///     .geometry(Floor)
///     .add_particle(ParticleInit::at_rest(vec3(0.0, 0.005, 0.0), 1.5e-3))
///     .threads(1)
///     .build()?;
/// sim.run_for(0.2)?;
/// let y = sim.particles().positions()[0].y;
/// assert!((y - 1.5e-3).abs() < 1e-4, "resting height {y}");
/// # Ok::<(), drumdem::Error>(())
/// ```
pub trait Geometry: Clone + Send + Sync + std::fmt::Debug + 'static {
    /// Period along z, m, when the geometry is periodic along its axis.
    fn period(&self) -> Option<f64>;

    /// Minimum-image convention applied to a separation vector (identity unless periodic).
    #[inline(always)]
    fn min_image(&self, d: Vec3) -> Vec3 {
        d
    }

    /// What [`Geometry::min_image`] does, when it is one of the two forms the engine's
    /// vectorised pair test knows ([`MinImage::Identity`] or [`MinImage::AxialPeriod`]).
    /// The default, [`MinImage::Custom`], keeps the engine on `min_image` itself, so a
    /// geometry that overrides `min_image` stays correct without overriding this.
    fn min_image_kind(&self) -> MinImage {
        MinImage::Custom
    }

    /// Wraps an axial coordinate into the periodic cell `[0, L)`, counting crossings in
    /// `image`. Identity unless periodic.
    ///
    /// Never corrupts the counter: when `z` is not finite, or the crossing count would leave
    /// the range of `i32` (a particle that ran more than about 2·10⁹ periods), the periodic
    /// drum returns NaN and leaves `image` unchanged, so the simulation's check of the state
    /// after each step stops the run with [`crate::Error::NonFiniteState`] (position) instead
    /// of continuing with a wrong unwrapped coordinate. Implementations should do the same.
    #[inline(always)]
    fn wrap(&self, z: f64, image: &mut i32) -> f64 {
        let _ = image;
        z
    }

    /// The walls of the geometry, in [`WallId`] order (`WallId(k)` is the `k`-th); empty for
    /// a geometry without walls. Called when a simulation is built and when an error names a
    /// wall, never in the force loop.
    fn walls(&self) -> Vec<Wall> {
        Vec::new()
    }

    /// Calls `f` for every wall touched by a sphere of radius `r` at `x`, with the walls
    /// where `clock` puts them, in a fixed order (the order the engine adds their forces).
    /// Must be a pure function of its arguments: the engine may call it more than once for
    /// the same particle in one evaluation (a first call to count the contacts).
    fn wall_contacts(&self, x: &Vec3, r: f64, clock: &WallClock, f: impl FnMut(WallContact));

    /// Fixed bounds for the neighbour-search grid, or `None` to use the particles' extent.
    fn bounds(&self) -> Option<Aabb>;

    /// Precomputes for particles up to radius `r_max` (m), before [`Geometry::validate`]:
    /// the builder calls it with the scene's largest radius (a mesh wall builds its grid
    /// index for it). It must not change what [`Geometry::wall_contacts`] finds, only how
    /// fast. The default does nothing.
    fn prepare(&mut self, r_max: f64) {
        let _ = r_max;
    }

    /// Checks the geometry for particles up to radius `r_max` and a search cutoff `cutoff`
    /// (largest diameter + skin).
    fn validate(&self, r_max: f64, cutoff: f64) -> Result<()>;

    /// Whether a sphere centre at `x` lies inside the container.
    fn contains(&self, x: &Vec3) -> bool;

    /// Lattice sites of spacing `spacing` (m) where a sphere of radius `r_max` fits without
    /// touching a wall, lowest along `gravity` first. `None` when the geometry cannot be
    /// filled (free space).
    ///
    /// At most one site per cell of a cubic grid of spacing `spacing` over [`Self::bounds`]:
    /// before calling this, a lattice fill refuses a count above that many sites
    /// ([`crate::Error::FillImpossible`]) and a grid of more than 10⁸ sites
    /// ([`crate::Error::OutOfRange`]), so the list is never larger than that.
    fn lattice_sites(&self, spacing: f64, r_max: f64, gravity: &Vec3) -> Option<Vec<Vec3>>;

    /// Angular velocity of the container about z, rad/s (zero for non-rotating ones); the
    /// simulation integrates it into the shell's rotation angle.
    fn angular_velocity(&self) -> f64 {
        0.0
    }

    /// Sets the angular velocity about z (rad/s) from the next step on, for staged runs
    /// (settle at rest, then rotate); see [`crate::Simulation::set_drum_speed`]. The default
    /// refuses: the geometry does not rotate.
    fn set_angular_velocity(&mut self, omega: f64) -> Result<()> {
        Err(Error::OutOfRange { name: "angular velocity (this geometry does not rotate)", value: omega, range: "none" })
    }

    /// The geometry's surface for visualisation with the container turned by `angle`
    /// (rad), or `None` (the default) when it has none to draw.
    fn surface(&self, angle: f64) -> Option<SurfaceMesh> {
        let _ = angle;
        None
    }
}

/// No container at all: no walls, no periodicity (for collision tests).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct FreeSpace;

impl Geometry for FreeSpace {
    fn period(&self) -> Option<f64> {
        None
    }
    fn min_image_kind(&self) -> MinImage {
        MinImage::Identity
    }
    #[inline(always)]
    fn wall_contacts(&self, _: &Vec3, _: f64, _: &WallClock, _: impl FnMut(WallContact)) {}
    fn bounds(&self) -> Option<Aabb> {
        None
    }
    fn validate(&self, _: f64, _: f64) -> Result<()> {
        Ok(())
    }
    fn contains(&self, _: &Vec3) -> bool {
        true
    }
    fn lattice_sites(&self, _: f64, _: f64, _: &Vec3) -> Option<Vec<Vec3>> {
        None
    }
}
