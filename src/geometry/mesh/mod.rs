//! Triangle-mesh walls: real equipment (kiln dams, blades, flighted shells, end walls that are
//! not flat) read from STL and attached to the shell or fixed in space.
//!
//! * [`TriangleMesh`]: the triangles, with shared vertices welded; read from and written to
//!   STL (ASCII or binary), or generated ([`TriangleMesh::cylinder`]).
//! * [`MeshWall`]: a mesh as a wall: turning with the shell ([`Attachment::Shell`]) or fixed
//!   ([`Attachment::Fixed`]), split into smooth patches (each a [`super::Wall`] with its own
//!   tangential history slot per particle), with a grid index so that the wall pass costs
//!   about the same per particle for 10³ or 10⁵ triangles.
//! * [`Meshed`]: any geometry with a mesh wall added; [`DrumEnds`]: a drum's ends without its
//!   exact shell, for a drum whose shell is a mesh (`Meshed<DrumEnds<E>>`).
//!
//! **Contact.** A sphere meets each triangle at the triangle's point closest to its centre:
//! on the face, an edge or a vertex. A particle sees one contact per smooth surface even
//! where it lies over an edge or a vertex shared by several triangles (the closest-feature
//! rule of [`MeshWall`]), so a sphere rolling across a flat mesh of many triangles feels the
//! same force as on a flat wall, continuous from one triangle to the next.

mod index;
mod meshed;
mod stl;
#[cfg(test)]
mod tests;

pub use meshed::{Attachment, DEFAULT_FEATURE_ANGLE_DEGREES, DrumEnds, MeshWall, Meshed};

use super::Aabb;
use crate::error::{Error, Result};
use crate::math::{Vec3, vec3};
use std::collections::HashMap;
use std::path::Path;

/// Most triangles a mesh may have (indices are 32-bit).
pub const MAX_TRIANGLES: usize = 50_000_000;

/// A triangle mesh: vertices (m) and triangles over them, shared vertices welded.
///
/// ```
/// use drumdem::geometry::TriangleMesh;
/// use drumdem::math::vec3;
///
/// // One square of two triangles in the plane y = 0.
/// let (a, b, c, d) = (vec3(0.0, 0.0, 0.0), vec3(1.0, 0.0, 0.0), vec3(1.0, 0.0, 1.0), vec3(0.0, 0.0, 1.0));
/// let mesh = TriangleMesh::from_triangles("square", &[[a, b, c], [a, c, d]])?;
/// assert_eq!((mesh.triangles().len(), mesh.vertices().len()), (2, 4)); // a and c are shared
/// # Ok::<(), drumdem::Error>(())
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct TriangleMesh {
    name: String,
    vertices: Vec<Vec3>,
    triangles: Vec<[u32; 3]>,
}

impl TriangleMesh {
    /// A mesh named `name` (what errors print) of `triangles` over `vertices` (m). Refuses
    /// no triangles, an index out of range, a non-finite vertex, and a degenerate triangle
    /// (two equal corners, or an area below 10⁻¹² of its longest edge squared), naming the
    /// triangle.
    pub fn new(name: impl Into<String>, vertices: Vec<Vec3>, triangles: Vec<[u32; 3]>) -> Result<Self> {
        let mesh = TriangleMesh { name: name.into(), vertices, triangles };
        mesh.check()?;
        Ok(mesh)
    }

    /// A mesh of the triangles `corners` (m, three corners each), welding corners with the
    /// same coordinates (bit for bit; `-0.0` and `0.0` are one) into one vertex, so that
    /// neighbouring triangles share their edges. Refuses what [`TriangleMesh::new`] does.
    pub fn from_triangles(name: impl Into<String>, corners: &[[Vec3; 3]]) -> Result<Self> {
        let name = name.into();
        if corners.len() > MAX_TRIANGLES {
            return Err(Error::InvalidMesh {
                mesh: name,
                triangle: None,
                reason: format!("{} triangles, more than the {MAX_TRIANGLES} allowed", corners.len()),
            });
        }
        let key = |p: &Vec3| [p.x, p.y, p.z].map(|c| (c + 0.0).to_bits());
        let mut ids: HashMap<[u64; 3], u32> = HashMap::new();
        let mut vertices = Vec::new();
        let mut triangles = Vec::with_capacity(corners.len());
        for (t, tri) in corners.iter().enumerate() {
            if let Some(k) = tri.iter().position(|p| !(p.x.is_finite() && p.y.is_finite() && p.z.is_finite())) {
                return Err(Error::InvalidMesh {
                    mesh: name,
                    triangle: Some(t),
                    reason: format!("corner {k} is not finite: ({}, {}, {})", tri[k].x, tri[k].y, tri[k].z),
                });
            }
            triangles.push(tri.map(|p| {
                *ids.entry(key(&p)).or_insert_with(|| {
                    vertices.push(p);
                    (vertices.len() - 1) as u32
                })
            }));
        }
        Self::new(name, vertices, triangles)
    }

    /// Reads an STL file, ASCII or binary (told apart by the binary header's triangle count
    /// matching the file's size), welding shared corners ([`TriangleMesh::from_triangles`]).
    /// The mesh is named by the file. Coordinates are taken as metres: scale a file drawn in
    /// millimetres with [`TriangleMesh::scaled`].
    pub fn read_stl(path: impl AsRef<Path>) -> Result<Self> {
        let path = path.as_ref();
        let bytes = std::fs::read(path).map_err(|e| Error::io(path, e))?;
        Self::parse_stl(path.display().to_string(), &bytes)
    }

    /// Parses the bytes of an STL file ([`TriangleMesh::read_stl`]), the mesh named `name`.
    pub fn parse_stl(name: impl Into<String>, bytes: &[u8]) -> Result<Self> {
        let name = name.into();
        let corners = stl::parse(&name, bytes)?;
        Self::from_triangles(name, &corners)
    }

    /// Writes the mesh as binary STL (through a temporary file and a rename), each facet's
    /// normal the right-hand normal of its corners.
    pub fn write_stl(&self, path: impl AsRef<Path>) -> Result<()> {
        crate::fs::write_atomic(path, &stl::binary(self))
    }

    /// Writes the mesh as ASCII STL, every coordinate in full precision, so that
    /// [`TriangleMesh::read_stl`] reads back the same mesh bit for bit (the format LIGGGHTS'
    /// `fix mesh/surface` reads).
    pub fn write_stl_ascii(&self, path: impl AsRef<Path>) -> Result<()> {
        crate::fs::write_atomic(path, stl::ascii(self).as_bytes())
    }

    /// The inside of a cylindrical shell about the z axis: radius `radius` (m, the vertices
    /// lie on it), `0 ≤ z ≤ length` (m), `segments` facets around (≥ 3) and `rings` along
    /// (≥ 1), each facet two triangles, wound so that their normals point to the axis. The
    /// facets' planes lie `radius · (1 − cos(π/segments))` inside the circle.
    pub fn cylinder(radius: f64, length: f64, segments: u32, rings: u32) -> Result<Self> {
        let name = format!("cylinder R = {radius} m, L = {length} m, {segments} × {rings}");
        if !(radius.is_finite() && radius > 0.0 && length.is_finite() && length > 0.0) || segments < 3 || rings < 1 {
            return Err(Error::InvalidMesh {
                mesh: name,
                triangle: None,
                reason: "a cylinder needs radius > 0, length > 0, segments ≥ 3 and rings ≥ 1".into(),
            });
        }
        if u64::from(segments) * u64::from(rings) * 2 > MAX_TRIANGLES as u64 {
            return Err(Error::InvalidMesh { mesh: name, triangle: None, reason: "too many triangles".into() });
        }
        let (ns, nr) = (segments as usize, rings as usize);
        let mut vertices = Vec::with_capacity(ns * (nr + 1));
        for k in 0..=nr {
            let z = if k == nr { length } else { length * k as f64 / nr as f64 };
            for a in 0..ns {
                let (s, c) = (std::f64::consts::TAU * a as f64 / ns as f64).sin_cos();
                vertices.push(vec3(radius * c, radius * s, z));
            }
        }
        let mut triangles = Vec::with_capacity(2 * ns * nr);
        for k in 0..nr {
            for a in 0..ns {
                let b = (a + 1) % ns;
                let (p, q, r, s) = (k * ns + a, k * ns + b, (k + 1) * ns + b, (k + 1) * ns + a);
                // Counter-clockwise seen from the axis: the normal points inward.
                triangles.push([p, r, q].map(|i| i as u32));
                triangles.push([p, s, r].map(|i| i as u32));
            }
        }
        Self::new(name, vertices, triangles)
    }

    /// The same mesh with every coordinate multiplied by `factor` (finite, > 0): 10⁻³ for a
    /// file drawn in millimetres.
    pub fn scaled(mut self, factor: f64) -> Result<Self> {
        crate::error::check_positive("mesh scale factor", factor)?;
        for p in &mut self.vertices {
            *p *= factor;
        }
        self.check()?;
        Ok(self)
    }

    /// The same mesh moved by `offset` (m).
    pub fn translated(mut self, offset: Vec3) -> Result<Self> {
        for p in &mut self.vertices {
            *p += offset;
        }
        self.check()?;
        Ok(self)
    }

    /// The name errors print.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The vertices, m.
    pub fn vertices(&self) -> &[Vec3] {
        &self.vertices
    }

    /// The triangles, three vertex indices each.
    pub fn triangles(&self) -> &[[u32; 3]] {
        &self.triangles
    }

    /// The three corners of triangle `t`, m.
    pub fn corners(&self, t: usize) -> [Vec3; 3] {
        self.triangles[t].map(|i| self.vertices[i as usize])
    }

    /// The box around every vertex, m.
    pub fn bounds(&self) -> Aabb {
        let mut b = Aabb { min: Vec3::repeat(f64::INFINITY), max: Vec3::repeat(f64::NEG_INFINITY) };
        for p in &self.vertices {
            b.min = b.min.inf(p);
            b.max = b.max.sup(p);
        }
        b
    }

    /// The unit normal of triangle `t` by the right-hand rule over its corners.
    pub fn normal(&self, t: usize) -> Vec3 {
        let [a, b, c] = self.corners(t);
        (b - a).cross(&(c - a)).normalize()
    }

    fn err(&self, triangle: Option<usize>, reason: impl Into<String>) -> Error {
        Error::InvalidMesh { mesh: self.name.clone(), triangle, reason: reason.into() }
    }

    fn check(&self) -> Result<()> {
        if self.triangles.is_empty() {
            return Err(self.err(None, "the mesh has no triangles"));
        }
        if self.triangles.len() > MAX_TRIANGLES {
            return Err(self.err(None, format!("more than {MAX_TRIANGLES} triangles")));
        }
        if let Some(k) = self.vertices.iter().position(|p| !(p.x.is_finite() && p.y.is_finite() && p.z.is_finite())) {
            let t = self.triangles.iter().position(|t| t.contains(&(k as u32)));
            return Err(self.err(t, format!("vertex {k} is not finite: {:?}", self.vertices[k])));
        }
        for (t, tri) in self.triangles.iter().enumerate() {
            if let Some(&i) = tri.iter().find(|&&i| i as usize >= self.vertices.len()) {
                return Err(
                    self.err(Some(t), format!("vertex index {i} out of range ({} vertices)", self.vertices.len()))
                );
            }
            let [a, b, c] = self.corners(t);
            let longest = (b - a).norm_squared().max((c - b).norm_squared()).max((a - c).norm_squared());
            let area2 = (b - a).cross(&(c - a)).norm_squared();
            if tri[0] == tri[1]
                || tri[1] == tri[2]
                || tri[0] == tri[2]
                || area2 <= 1e-24 * longest * longest
                || area2.is_nan()
            {
                return Err(self.err(
                    Some(t),
                    format!("degenerate (corners {a:?}, {b:?}, {c:?}: two coincide or all lie on a line)"),
                ));
            }
            if !(longest.is_finite() && area2.is_finite()) {
                return Err(self.err(Some(t), "too large: its area overflows"));
            }
        }
        Ok(())
    }
}
