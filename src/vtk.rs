//! ParaView output: particle frames and the drum surface as VTK XML PolyData (`.vtp`, raw
//! binary appended data, little-endian, UInt64 block headers), and a `.pvd` collection that
//! lists the frames with their times.
//!
//! In ParaView: open `particles.pvd`, apply the *Glyph* filter with glyph type *Sphere*,
//! *Scale Array* = `radius`, *Scale Factor* = 2 (the sphere source has radius 0.5, so this
//! draws each sphere at its true size), *Glyph Mode* = *All Points*; colour by `velocity`
//! or `unwrapped_z`. Open `drum.vtp` for the shell (set its opacity to 0.3).

use std::fmt::Write as _;
use std::io::Write;
use std::path::{Path, PathBuf};

use crate::error::{Error, Result};

use crate::geometry::{Drum, Ends, Geometry};
use crate::particles::{Particles, VtkArray};
use crate::simulation::{Frame, Observer};

enum Block<'a> {
    F64(&'a [f64], usize, &'a str),
    U32(&'a [u32], &'a str),
}

/// Serialises one PolyData piece: points, named point-data arrays, and vertex or polygon
/// cells.
fn write_polydata(
    path: &Path,
    points: &[f64],
    point_data: &[Block<'_>],
    cells: (&str, Vec<i64>, Vec<i64>),
    field_time: Option<f64>,
) -> Result<()> {
    let n_points = points.len() / 3;
    let (cell_kind, connectivity, offsets) = cells;
    let n_cells = offsets.len();
    let mut xml = String::new();
    let mut blob: Vec<u8> = Vec::new();
    let push = |blob: &mut Vec<u8>, bytes: &[u8]| -> usize {
        let at = blob.len();
        blob.extend_from_slice(&(bytes.len() as u64).to_le_bytes());
        blob.extend_from_slice(bytes);
        at
    };
    let f64_bytes = |v: &[f64]| v.iter().flat_map(|x| x.to_le_bytes()).collect::<Vec<u8>>();
    xml.push_str("<?xml version=\"1.0\"?>\n");
    xml.push_str(
        "<VTKFile type=\"PolyData\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">\n<PolyData>\n",
    );
    if let Some(t) = field_time {
        let at = push(&mut blob, &t.to_le_bytes());
        let _ = writeln!(
            xml,
            "<FieldData><DataArray type=\"Float64\" Name=\"TimeValue\" NumberOfTuples=\"1\" format=\"appended\" offset=\"{at}\"/></FieldData>"
        );
    }
    let (nv, np) = if cell_kind == "Verts" { (n_cells, 0) } else { (0, n_cells) };
    let _ = writeln!(
        xml,
        "<Piece NumberOfPoints=\"{n_points}\" NumberOfVerts=\"{nv}\" NumberOfLines=\"0\" NumberOfStrips=\"0\" NumberOfPolys=\"{np}\">"
    );
    xml.push_str("<PointData>\n");
    for b in point_data {
        match b {
            Block::F64(v, comps, name) => {
                let at = push(&mut blob, &f64_bytes(v));
                let _ = writeln!(
                    xml,
                    "<DataArray type=\"Float64\" Name=\"{name}\" NumberOfComponents=\"{comps}\" format=\"appended\" offset=\"{at}\"/>"
                );
            }
            Block::U32(v, name) => {
                let bytes: Vec<u8> = v.iter().flat_map(|x| x.to_le_bytes()).collect();
                let at = push(&mut blob, &bytes);
                let _ =
                    writeln!(xml, "<DataArray type=\"UInt32\" Name=\"{name}\" format=\"appended\" offset=\"{at}\"/>");
            }
        }
    }
    xml.push_str("</PointData>\n<Points>\n");
    let at = push(&mut blob, &f64_bytes(points));
    let _ = writeln!(
        xml,
        "<DataArray type=\"Float64\" Name=\"Points\" NumberOfComponents=\"3\" format=\"appended\" offset=\"{at}\"/>"
    );
    let _ = writeln!(xml, "</Points>\n<{cell_kind}>");
    let conn: Vec<u8> = connectivity.iter().flat_map(|x| x.to_le_bytes()).collect();
    let at = push(&mut blob, &conn);
    let _ = writeln!(xml, "<DataArray type=\"Int64\" Name=\"connectivity\" format=\"appended\" offset=\"{at}\"/>");
    let offs: Vec<u8> = offsets.iter().flat_map(|x| x.to_le_bytes()).collect();
    let at = push(&mut blob, &offs);
    let _ = writeln!(xml, "<DataArray type=\"Int64\" Name=\"offsets\" format=\"appended\" offset=\"{at}\"/>");
    let _ = writeln!(xml, "</{cell_kind}>\n</Piece>\n</PolyData>\n<AppendedData encoding=\"raw\">");
    crate::fs::write_atomic_with(path, |f| {
        f.write_all(xml.as_bytes())?;
        f.write_all(b"_")?;
        f.write_all(&blob)?;
        f.write_all(b"\n</AppendedData>\n</VTKFile>\n")
    })
}

/// Writes the particles as a `.vtp` file: points at the centres (axial coordinate wrapped),
/// one vertex cell per particle, and point arrays `id`, `radius` (m), `velocity` (m/s),
/// `angular_velocity` (rad/s), `unwrapped_z` (m); the time (s) as field data `TimeValue`.
pub fn write_particles(path: impl AsRef<Path>, p: &Particles, time: f64) -> Result<()> {
    let n = p.len();
    let points: Vec<f64> = p.positions().iter().flat_map(|x| [x.x, x.y, x.z]).collect();
    let uz: Vec<f64> = (0..n).map(|i| p.unwrapped_z(i)).collect();
    // Every column the particle table marks for ParaView, then the unwrapped axial coordinate.
    let columns = p.vtk_columns();
    let mut blocks: Vec<Block<'_>> = columns
        .iter()
        .map(|(name, a)| match a {
            VtkArray::F64(v, comps) => Block::F64(v, *comps, name),
            VtkArray::U32(v) => Block::U32(v, name),
        })
        .collect();
    blocks.push(Block::F64(&uz, 1, "unwrapped_z"));
    write_polydata(
        path.as_ref(),
        &points,
        &blocks,
        ("Verts", (0..n as i64).collect(), (1..=n as i64).collect()),
        Some(time),
    )
}

/// Writes a geometry's surface ([`Geometry::surface`]) with the container turned by `angle`
/// (rad) as polygons, with the wall velocity (m/s) as point data `surface_velocity` and the
/// mesh's own scalars; `time` (s) is stored as the file's time. A geometry with no surface
/// to draw is an error naming it.
///
/// ```
/// use drumdem::prelude::*;
/// let dir = std::env::temp_dir().join(format!("drumdem-doc-surface-{}", std::process::id()));
/// std::fs::create_dir_all(&dir)?;
/// let drum = Drum::capped(0.05, 0.152, rpm(10.0));
/// drumdem::vtk::write_surface(dir.join("drum.vtp"), &drum, 0.3, 0.5)?;
/// let file = std::fs::read(dir.join("drum.vtp"))?; // XML header, then raw binary data
/// assert!(String::from_utf8_lossy(&file).contains("surface_velocity"));
/// # std::fs::remove_dir_all(&dir)?;
/// # Ok::<(), drumdem::Error>(())
/// ```
pub fn write_surface<G: Geometry>(path: impl AsRef<Path>, geometry: &G, angle: f64, time: f64) -> Result<()> {
    let Some(mesh) = geometry.surface(angle) else {
        return Err(Error::OutOfRange {
            name: "geometry surface (this geometry draws none)",
            value: angle,
            range: "none",
        });
    };
    let pts: Vec<f64> = mesh.points.iter().flat_map(|p| [p.x, p.y, p.z]).collect();
    let vel: Vec<f64> = mesh.velocities.iter().flat_map(|v| [v.x, v.y, v.z]).collect();
    let (mut conn, mut offs) = (Vec::new(), Vec::new());
    for poly in &mesh.polygons {
        conn.extend(poly.iter().map(|&k| k as i64));
        offs.push(conn.len() as i64);
    }
    let mut blocks = vec![Block::F64(&vel, 3, "surface_velocity")];
    blocks.extend(mesh.scalars.iter().map(|(name, v)| Block::F64(v, 1, name.as_str())));
    write_polydata(path.as_ref(), &pts, &blocks, ("Polys", conn, offs), Some(time))
}

/// Writes the drum's shell (and, for capped drums, its end plates) as polygons, with the
/// surface velocity Ω × x (m/s) as point data and a point array `azimuth` (rad, measured in
/// the turning frame at time `t`, taking the angle as Ω t). [`write_surface`] with the
/// drum's [`Geometry::surface`]; use that one with the simulation's integrated angle
/// ([`crate::Simulation::phase`]) after speed changes.
pub fn write_drum<E: Ends>(path: impl AsRef<Path>, drum: &Drum<E>, t: f64) -> Result<()> {
    write_surface(path, drum, drum.omega * t, t)
}

/// Writes a `.pvd` collection listing `frames` as (time in s, file name relative to the
/// collection). File names are escaped for XML.
pub fn write_collection(path: impl AsRef<Path>, frames: &[(f64, String)]) -> Result<()> {
    let mut s = String::from("<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\">\n<Collection>\n");
    for (t, file) in frames {
        let _ = writeln!(s, "<DataSet timestep=\"{t:e}\" part=\"0\" file=\"{}\"/>", xml_escape(file));
    }
    s.push_str("</Collection>\n</VTKFile>\n");
    crate::fs::write_atomic(path, s.as_bytes())
}

fn xml_escape(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            c => out.push(c),
        }
    }
    out
}

/// An observer that writes one particle frame per call into a directory, and keeps
/// `particles.pvd` there up to date.
///
/// Frames and the collection are written atomically ([`crate::fs`]): a frame is listed in
/// `particles.pvd` only once it is complete on disk, and the collection is replaced by a
/// rename, so after a kill or a full disk it still parses and lists only complete frames.
///
/// I/O errors do not stop the simulation; the first one is kept in [`VtkOutput::error`].
///
/// ```
/// use drumdem::prelude::*;
/// use drumdem::vtk::VtkOutput;
///
/// let dir = std::env::temp_dir().join(format!("drumdem-doc-vtk-{}", std::process::id()));
/// let mut sim = SimulationBuilder::new()
///     .geometry(Drum::periodic(0.02, 0.02, rpm(10.0)))
///     .fill(Fill::lattice(100))
///     .threads(1)
///     .build()?;
/// let id = sim.attach(50, VtkOutput::new(&dir)?)?; // a frame now and every 50 steps
/// sim.run_steps(100)?;
/// drumdem::vtk::write_surface(dir.join("drum.vtp"), sim.geometry(), sim.phase(), sim.time())?;
/// let out = sim.observer::<VtkOutput>(id).unwrap();
/// assert_eq!(out.frames().len(), 3);
/// assert!(out.error().is_none() && dir.join("particles.pvd").exists());
/// # std::fs::remove_dir_all(&dir)?;
/// # Ok::<(), drumdem::Error>(())
/// ```
#[derive(Debug)]
pub struct VtkOutput {
    dir: PathBuf,
    frames: Vec<(f64, String)>,
    error: Option<String>,
}

impl VtkOutput {
    /// Writes into `dir`, creating it.
    pub fn new(dir: impl Into<PathBuf>) -> Result<Self> {
        let dir = dir.into();
        std::fs::create_dir_all(&dir).map_err(|e| Error::io(&dir, e))?;
        Ok(VtkOutput { dir, frames: Vec::new(), error: None })
    }
    /// Frames written so far: (time in s, file name).
    pub fn frames(&self) -> &[(f64, String)] {
        &self.frames
    }
    /// The first I/O error met, if any.
    pub fn error(&self) -> Option<&str> {
        self.error.as_deref()
    }
}

impl Observer for VtkOutput {
    fn observe(&mut self, frame: &Frame<'_>) {
        let name = format!("particles_{:08}.vtp", frame.step);
        let r = write_particles(self.dir.join(&name), frame.particles, frame.time).and_then(|()| {
            // A frame written again for the same step (after a restore) replaces its entry.
            match self.frames.iter_mut().find(|(_, f)| *f == name) {
                Some(entry) => entry.0 = frame.time,
                None => self.frames.push((frame.time, name)),
            }
            write_collection(self.dir.join("particles.pvd"), &self.frames)
        });
        if let Err(e) = r
            && self.error.is_none()
        {
            self.error = Some(e.to_string());
        }
    }
}
