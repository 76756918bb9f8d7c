//! A mesh as a wall ([`MeshWall`]), any geometry with one ([`Meshed`]), and a drum's ends
//! without its shell ([`DrumEnds`]).

use super::TriangleMesh;
use super::index::{Feature, Hit, Index};
use crate::error::{Error, Result};
use crate::geometry::{
    Aabb, Drum, Ends, Geometry, MAX_HISTORY_SLOTS, MinImage, SurfaceMesh, Wall, WallClock, WallContact, WallId,
    history_slots,
};
use crate::math::{Vec3, vec3};
use std::sync::Arc;

/// How a mesh wall moves.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[non_exhaustive]
pub enum Attachment {
    /// Rigidly attached to the shell: turned about the z axis by the shell's integrated
    /// angle ([`WallClock::angle`]; the mesh's coordinates are its place at angle 0), its
    /// material moving at Ω ẑ × x.
    #[default]
    Shell,
    /// Fixed in space (an inlet chute, a scraper, a stationary end wall).
    Fixed,
}

/// The default feature angle of [`MeshWall`], degrees.
pub const DEFAULT_FEATURE_ANGLE_DEGREES: f64 = 30.0;

/// A triangle mesh as a wall: its grid index, how it moves, and its split into **smooth
/// patches**: triangles joined across edges where their normals differ by less than the
/// feature angle (default [`DEFAULT_FEATURE_ANGLE_DEGREES`]). Each patch is a frictional
/// wall ([`Geometry::walls`]) with its own tangential history slot per particle, so a
/// particle sliding across the triangles of one patch keeps its spring (projected into the
/// new tangent plane like the shell's), and a particle in a corner between two patches (a
/// blade on the shell) drives two springs. A geometry has at most 64 history slots; a mesh
/// with more patches is refused (raise the feature angle).
///
/// Cheap to clone: the mesh and its index are shared.
///
/// ```
/// use drumdem::prelude::*;
/// use drumdem::geometry::{Attachment, DrumEnds, MeshWall, Meshed, TriangleMesh};
///
/// // The paper's drum cross-section as a 96-facet mesh turning with the shell, capped ends.
/// let shell = MeshWall::new(TriangleMesh::cylinder(0.05, 0.03, 96, 4)?)?;
/// assert_eq!((shell.patches(), shell.attachment()), (1, Attachment::Shell));
/// let drum = Meshed::new(DrumEnds::new(Drum::capped(0.05, 0.03, rpm(10.0))), shell)?;
/// let mut sim = SimulationBuilder::new().geometry(drum).fill(Fill::lattice(300)).threads(1).build()?;
/// sim.run_steps(100)?;
/// # Ok::<(), drumdem::Error>(())
/// ```
#[derive(Debug, Clone)]
pub struct MeshWall {
    data: Arc<MeshData>,
    attachment: Attachment,
}

#[derive(Debug)]
struct MeshData {
    mesh: TriangleMesh,
    index: Index,
    /// The patch of each triangle.
    patch: Vec<u16>,
    patches: u16,
    feature_angle: f64,
}

impl PartialEq for MeshWall {
    fn eq(&self, o: &Self) -> bool {
        self.attachment == o.attachment
            && (Arc::ptr_eq(&self.data, &o.data)
                || (self.data.mesh == o.data.mesh && self.data.feature_angle == o.data.feature_angle))
    }
}

impl MeshWall {
    /// `mesh` as a wall attached to the shell, patches by the default feature angle.
    pub fn new(mesh: TriangleMesh) -> Result<Self> {
        Self::with_feature_angle(mesh, DEFAULT_FEATURE_ANGLE_DEGREES)
    }

    /// `mesh` as a wall attached to the shell, patches by `degrees` (in (0, 180]): 180 makes
    /// every connected piece one patch.
    pub fn with_feature_angle(mesh: TriangleMesh, degrees: f64) -> Result<Self> {
        if !(degrees > 0.0 && degrees <= 180.0) {
            return Err(Error::OutOfRange { name: "mesh feature angle, degrees", value: degrees, range: "(0, 180]" });
        }
        let (patch, patches) = patches(&mesh, degrees.to_radians().cos());
        let patches = u16::try_from(patches).map_err(|_| Error::InvalidMesh {
            mesh: mesh.name().into(),
            triangle: None,
            reason: format!("{patches} smooth patches at a feature angle of {degrees}°; at most 64 (raise the angle)"),
        })?;
        let index = Index::new(&mesh, 0.0, patch.clone());
        Ok(MeshWall {
            data: Arc::new(MeshData { mesh, index, patch, patches, feature_angle: degrees }),
            attachment: Attachment::Shell,
        })
    }

    /// The same wall with its grid index built for spheres up to radius `r_max` (m), so that
    /// a sphere's contacts are found in the one cell its centre is in (what
    /// [`Geometry::prepare`] does for the scene's largest particle). Without it, or for a
    /// larger sphere, the query visits the cells the sphere reaches: the same contacts,
    /// found more slowly.
    pub fn indexed_for(self, r_max: f64) -> Self {
        if !(r_max.is_finite() && r_max > self.data.index.pad()) {
            return self;
        }
        let d = &self.data;
        let index = Index::new(&d.mesh, r_max, d.patch.clone());
        let data = MeshData {
            mesh: d.mesh.clone(),
            index,
            patch: d.patch.clone(),
            patches: d.patches,
            feature_angle: d.feature_angle,
        };
        MeshWall { data: Arc::new(data), attachment: self.attachment }
    }

    /// The same wall, moving as `attachment` says.
    pub fn attached(mut self, attachment: Attachment) -> Self {
        self.attachment = attachment;
        self
    }

    /// How the wall moves.
    pub fn attachment(&self) -> Attachment {
        self.attachment
    }

    /// The mesh.
    pub fn mesh(&self) -> &TriangleMesh {
        &self.data.mesh
    }

    /// The number of smooth patches (walls).
    pub fn patches(&self) -> usize {
        usize::from(self.data.patches)
    }

    /// The patch of triangle `t`.
    pub fn patch_of(&self, t: usize) -> usize {
        usize::from(self.data.patch[t])
    }

    /// The feature angle the patches were found with, degrees.
    pub fn feature_angle_degrees(&self) -> f64 {
        self.data.feature_angle
    }

    /// Calls `f` with each contact of a sphere of radius `r` (m) at `x` (m, the world's
    /// frame) with the mesh turned by `rotation` = (cos, sin) of the shell's angle (ignored
    /// when fixed), in the world's frame: the patch, unit normal into the sphere, overlap (m)
    /// and the contact point (m). `shift` (m) moves the mesh along z first (a periodic
    /// image); hits on the seam planes are filtered by `seam`.
    #[inline]
    fn contacts(&self, x: &Vec3, r: f64, rotation: (f64, f64), mut f: impl FnMut(u16, Vec3, f64, Vec3, &Hit)) {
        let (c, s) = if self.attachment == Attachment::Shell { rotation } else { (1.0, 0.0) };
        let xb = vec3(c * x.x + s * x.y, c * x.y - s * x.x, x.z);
        let rot = |v: Vec3| vec3(c * v.x - s * v.y, s * v.x + c * v.y, v.z);
        self.data.index.query(&xb, r, |h| {
            let (n, p) =
                if self.attachment == Attachment::Shell { (rot(h.normal), rot(h.point)) } else { (h.normal, h.point) };
            f(self.data.patch[h.tri as usize], n, r - h.dist, p, h);
        });
    }
}

/// Patches by union over edges whose two triangles' normals have a cosine ≥ `cos_max`; the
/// patch of each triangle, numbered in order of their first triangle, and their count.
fn patches(mesh: &TriangleMesh, cos_max: f64) -> (Vec<u16>, usize) {
    let n = mesh.triangles().len();
    let mut parent: Vec<usize> = (0..n).collect();
    fn root(p: &mut [usize], mut i: usize) -> usize {
        while p[i] != i {
            p[i] = p[p[i]];
            i = p[i];
        }
        i
    }
    let mut edges: Vec<(u32, u32, usize)> = Vec::with_capacity(3 * n);
    for (t, v) in mesh.triangles().iter().enumerate() {
        for k in 0..3 {
            let (a, b) = (v[k], v[(k + 1) % 3]);
            edges.push((a.min(b), a.max(b), t));
        }
    }
    edges.sort_unstable();
    let normals: Vec<Vec3> = (0..n).map(|t| mesh.normal(t)).collect();
    for w in edges.chunk_by(|a, b| (a.0, a.1) == (b.0, b.1)) {
        for i in 0..w.len() {
            for j in i + 1..w.len() {
                let (a, b) = (w[i].2, w[j].2);
                if normals[a].dot(&normals[b]) >= cos_max {
                    let (ra, rb) = (root(&mut parent, a), root(&mut parent, b));
                    parent[ra.max(rb)] = ra.min(rb);
                }
            }
        }
    }
    let mut id = vec![usize::MAX; n];
    let mut patch = vec![0u16; n];
    let mut count = 0usize;
    for (t, p) in patch.iter_mut().enumerate() {
        let r = root(&mut parent, t);
        if id[r] == usize::MAX {
            id[r] = count;
            count += 1;
        }
        *p = id[r].min(usize::from(u16::MAX)) as u16;
    }
    (patch, count)
}

/// A geometry with a mesh wall: the inner geometry's walls, then one frictional wall per
/// patch of the mesh ([`Meshed::patch_wall`]). Periodicity, the ends, the speed and the
/// bounds are the inner geometry's; lattice sites where a largest sphere would touch the
/// mesh are left out of fills (a closed body's inside is not detected: keep solid bodies
/// out of the filled region, or fill with [`crate::particles::Fill::poured`] above them).
///
/// In a periodic geometry the mesh must be periodic too, cut at `z = 0` and `z = L`, and
/// straight across the cut (its triangles at a seam meet their images without a kink): a
/// particle near an end also meets the mesh's image across the seam, and a contact on a
/// seam plane counts once.
#[derive(Debug, Clone, PartialEq)]
pub struct Meshed<G: Geometry> {
    inner: G,
    mesh: MeshWall,
    base: u16,
}

impl<G: Geometry> Meshed<G> {
    /// `inner` with `mesh` added. Refuses more history slots than the engine has (the inner
    /// geometry's frictional walls plus the patches, at most 64).
    pub fn new(inner: G, mesh: MeshWall) -> Result<Self> {
        let walls = inner.walls();
        let (_, used) = history_slots(&walls);
        if used + mesh.patches() > MAX_HISTORY_SLOTS {
            return Err(Error::InvalidMesh {
                mesh: mesh.mesh().name().into(),
                triangle: None,
                reason: format!(
                    "{} smooth patches (feature angle {}°) and the geometry's {used} history slots exceed {MAX_HISTORY_SLOTS}; \
                     raise the feature angle",
                    mesh.patches(),
                    mesh.feature_angle_degrees()
                ),
            });
        }
        let base = u16::try_from(walls.len() + mesh.patches()).map(|_| walls.len() as u16).map_err(|_| {
            Error::InvalidMesh { mesh: mesh.mesh().name().into(), triangle: None, reason: "too many walls".into() }
        })?;
        Ok(Meshed { inner, mesh, base })
    }

    /// The inner geometry.
    pub fn inner(&self) -> &G {
        &self.inner
    }

    /// The mesh wall.
    pub fn mesh(&self) -> &MeshWall {
        &self.mesh
    }

    /// The wall of the mesh's patch `patch`.
    pub fn patch_wall(&self, patch: usize) -> WallId {
        WallId(self.base + patch as u16)
    }

    #[inline(always)]
    fn wall_contact(&self, patch: u16, normal: Vec3, overlap: f64, point: Vec3) -> WallContact {
        let om = self.inner.angular_velocity();
        let wall = WallId(self.base + patch);
        match self.mesh.attachment {
            Attachment::Shell => WallContact::new(wall, normal, overlap, vec3(-om * point.y, om * point.x, 0.0), true)
                .with_angular_velocity(vec3(0.0, 0.0, om)),
            Attachment::Fixed => WallContact::new(wall, normal, overlap, Vec3::zeros(), true),
        }
    }
}

impl<G: Geometry> Geometry for Meshed<G> {
    fn period(&self) -> Option<f64> {
        self.inner.period()
    }

    fn min_image_kind(&self) -> MinImage {
        self.inner.min_image_kind()
    }

    #[inline(always)]
    fn min_image(&self, d: Vec3) -> Vec3 {
        self.inner.min_image(d)
    }

    #[inline(always)]
    fn wrap(&self, z: f64, image: &mut i32) -> f64 {
        self.inner.wrap(z, image)
    }

    fn walls(&self) -> Vec<Wall> {
        let mut w = self.inner.walls();
        let name = self.mesh.mesh().name();
        let first = |p: usize| self.mesh.data.patch.iter().position(|&q| usize::from(q) == p).unwrap_or(0);
        for p in 0..self.mesh.patches() {
            w.push(Wall::new(format!("mesh {name}, patch {p} (from triangle {})", first(p)), true));
        }
        w
    }

    #[inline(always)]
    fn wall_contacts(&self, x: &Vec3, r: f64, clock: &WallClock, mut f: impl FnMut(WallContact)) {
        self.inner.wall_contacts(x, r, clock, &mut f);
        let rotation = clock.rotation();
        match self.inner.period() {
            None => self.mesh.contacts(x, r, rotation, |p, n, o, q, _| f(self.wall_contact(p, n, o, q))),
            Some(l) => {
                // The cell itself, then the images of the mesh across either end. The seam
                // planes z = 0 and z = L are shared edges between the cell and an image: a
                // contact there is the cell's own when the centre lies on the plane (a face
                // cut by the seam), the image's when the centre is beyond it.
                let tol = 1e-9 * r;
                let on_seam = |z: f64| z.abs() <= tol || (z - l).abs() <= tol;
                let mut at = |xq: Vec3, dz: f64| {
                    self.mesh.contacts(&xq, r, rotation, |p, n, o, q, h| {
                        let seam = on_seam(h.point.z)
                            && (dz != 0.0 || (h.feature != Feature::Face && (xq.z - h.point.z).abs() > tol));
                        if !seam {
                            f(self.wall_contact(p, n, o, q + vec3(0.0, 0.0, dz)));
                        }
                    })
                };
                at(*x, 0.0);
                if x.z + r > l {
                    at(vec3(x.x, x.y, x.z - l), l);
                }
                if x.z - r < 0.0 {
                    at(vec3(x.x, x.y, x.z + l), -l);
                }
            }
        }
    }

    fn bounds(&self) -> Option<Aabb> {
        self.inner.bounds()
    }

    /// The inner geometry's, then the mesh's grid index built for spheres up to `r_max`
    /// ([`MeshWall::indexed_for`]).
    fn prepare(&mut self, r_max: f64) {
        self.inner.prepare(r_max);
        self.mesh = self.mesh.clone().indexed_for(r_max);
    }

    /// The inner geometry's checks, then the mesh inside its bounds (a mesh turning with
    /// the shell within the largest circle about the axis that the bounds hold, at every
    /// angle), to 10⁻⁶ of the bounds' size (binary STL's f32), naming the first vertex outside.
    fn validate(&self, r_max: f64, cutoff: f64) -> Result<()> {
        self.inner.validate(r_max, cutoff)?;
        let Some(b) = self.inner.bounds() else { return Ok(()) };
        // (Binary STL holds f32: a vertex drawn on the shell lies up to 6e-8 of its radius off.)
        let tol = 1e-6 * (b.max - b.min).norm();
        let turning = self.mesh.attachment == Attachment::Shell;
        let rho_max = b.max.x.min(-b.min.x).min(b.max.y).min(-b.min.y);
        let mesh = self.mesh.mesh();
        for (k, p) in mesh.vertices().iter().enumerate() {
            let radial = (p.x * p.x + p.y * p.y).sqrt();
            let out = if turning {
                radial > rho_max + tol || p.z < b.min.z - tol || p.z > b.max.z + tol
            } else {
                (0..3).any(|a| p[a] < b.min[a] - tol || p[a] > b.max[a] + tol)
            };
            if out {
                let t = mesh.triangles().iter().position(|t| t.contains(&(k as u32)));
                return Err(Error::InvalidMesh {
                    mesh: mesh.name().into(),
                    triangle: t,
                    reason: format!(
                        "vertex {k} at ({}, {}, {}) m lies outside the container ({})",
                        p.x,
                        p.y,
                        p.z,
                        if turning { "radius and length of the drum it turns with" } else { "its bounds" }
                    ),
                });
            }
        }
        Ok(())
    }

    fn contains(&self, x: &Vec3) -> bool {
        self.inner.contains(x)
    }

    fn lattice_sites(&self, spacing: f64, r_max: f64, gravity: &Vec3) -> Option<Vec<Vec3>> {
        let mut sites = self.inner.lattice_sites(spacing, r_max, gravity)?;
        let clock = WallClock::default();
        let gap = r_max + 0.05 * spacing;
        sites.retain(|x| {
            let mut touches = false;
            self.mesh.contacts(x, gap, clock.rotation(), |_, _, _, _, _| touches = true);
            if let Some(l) = self.inner.period() {
                for dz in [-l, l] {
                    self.mesh
                        .contacts(&(x + vec3(0.0, 0.0, dz)), gap, clock.rotation(), |_, _, _, _, _| touches = true);
                }
            }
            !touches
        });
        Some(sites)
    }

    fn angular_velocity(&self) -> f64 {
        self.inner.angular_velocity()
    }

    fn set_angular_velocity(&mut self, omega: f64) -> Result<()> {
        self.inner.set_angular_velocity(omega)
    }

    /// The inner geometry's surface (if any) and the mesh's triangles, turned with the shell
    /// when attached to it, with the wall velocity per point and a point array `mesh_patch`
    /// (the patch, −1 on the inner geometry's surface).
    fn surface(&self, angle: f64) -> Option<SurfaceMesh> {
        let mut m = self.inner.surface(angle).unwrap_or_default();
        let first = m.points.len();
        let om = self.inner.angular_velocity();
        let (s, c) = angle.sin_cos();
        let mesh = self.mesh.mesh();
        let mut patch = vec![-1.0; first];
        for p in mesh.vertices() {
            let (q, v) = match self.mesh.attachment {
                Attachment::Shell => {
                    let q = vec3(c * p.x - s * p.y, s * p.x + c * p.y, p.z);
                    (q, vec3(-om * q.y, om * q.x, 0.0))
                }
                Attachment::Fixed => (*p, Vec3::zeros()),
            };
            m.points.push(q);
            m.velocities.push(v);
            patch.push(0.0);
        }
        for (t, tri) in mesh.triangles().iter().enumerate() {
            m.polygons.push(tri.iter().map(|&i| first as u32 + i).collect());
            for &i in tri {
                patch[first + i as usize] = self.mesh.patch_of(t) as f64;
            }
        }
        for (_, values) in &mut m.scalars {
            values.resize(m.points.len(), f64::NAN);
        }
        m.scalars.push(("mesh_patch".into(), patch));
        Some(m)
    }
}

/// A drum's ends without its shell: the periodic wrap or the capped end plates, the speed
/// and the bounds of [`Drum`], for a drum whose shell is a mesh (`Meshed<DrumEnds<E>>`).
/// Its walls are the end plates (capped) or none (periodic).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DrumEnds<E: Ends> {
    drum: Drum<E>,
}

impl<E: Ends> DrumEnds<E> {
    /// The ends of `drum`; its radius bounds the container (fills, the mesh's check).
    pub fn new(drum: Drum<E>) -> Self {
        DrumEnds { drum }
    }

    /// The drum whose ends these are.
    pub fn drum(&self) -> &Drum<E> {
        &self.drum
    }
}

impl<E: Ends> Geometry for DrumEnds<E> {
    fn period(&self) -> Option<f64> {
        self.drum.period()
    }
    fn min_image_kind(&self) -> MinImage {
        self.drum.min_image_kind()
    }
    #[inline(always)]
    fn min_image(&self, d: Vec3) -> Vec3 {
        self.drum.min_image(d)
    }
    #[inline(always)]
    fn wrap(&self, z: f64, image: &mut i32) -> f64 {
        self.drum.wrap(z, image)
    }
    fn walls(&self) -> Vec<Wall> {
        self.drum.walls().into_iter().skip(1).collect()
    }
    #[inline(always)]
    fn wall_contacts(&self, x: &Vec3, r: f64, _: &WallClock, f: impl FnMut(WallContact)) {
        self.drum.plate_contacts(x, r, [WallId(0), WallId(1)], f);
    }
    fn bounds(&self) -> Option<Aabb> {
        self.drum.bounds()
    }
    fn validate(&self, r_max: f64, cutoff: f64) -> Result<()> {
        self.drum.validate(r_max, cutoff)
    }
    fn contains(&self, x: &Vec3) -> bool {
        self.drum.contains(x)
    }
    fn lattice_sites(&self, spacing: f64, r_max: f64, gravity: &Vec3) -> Option<Vec<Vec3>> {
        self.drum.lattice_sites(spacing, r_max, gravity)
    }
    fn angular_velocity(&self) -> f64 {
        self.drum.angular_velocity()
    }
    fn set_angular_velocity(&mut self, omega: f64) -> Result<()> {
        self.drum.set_angular_velocity(omega)
    }
}
