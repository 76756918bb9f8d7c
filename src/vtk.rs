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
use crate::math::time_text;

use crate::contact::ContactLaw;
use crate::geometry::{Drum, Ends, Geometry, SurfaceMesh};
use crate::network::{AppliedContacts, ContactLine};
use crate::particles::{Particles, VtkArray};
use crate::simulation::{Frame, Observer, OutputFailure};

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
    cell_data: &[Block<'_>],
    field_time: Option<f64>,
) -> Result<()> {
    let n_points = points.len() / 3;
    let (cell_kind, connectivity, offsets) = cells;
    let n_cells = offsets.len();
    let mut xml = String::new();
    let mut blob: Vec<u8> = Vec::new();
    xml.push_str("<?xml version=\"1.0\"?>\n");
    xml.push_str(
        "<VTKFile type=\"PolyData\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">\n<PolyData>\n",
    );
    if let Some(t) = field_time {
        let at = append(&mut blob, &t.to_le_bytes());
        let _ = writeln!(
            xml,
            "<FieldData><DataArray type=\"Float64\" Name=\"TimeValue\" NumberOfTuples=\"1\" format=\"appended\" offset=\"{at}\"/></FieldData>"
        );
    }
    let count = |kind: &str| if cell_kind == kind { n_cells } else { 0 };
    let (nv, nl, np) = (count("Verts"), count("Lines"), count("Polys"));
    let _ = writeln!(
        xml,
        "<Piece NumberOfPoints=\"{n_points}\" NumberOfVerts=\"{nv}\" NumberOfLines=\"{nl}\" NumberOfStrips=\"0\" NumberOfPolys=\"{np}\">"
    );
    for (tag, data) in [("PointData", point_data), ("CellData", cell_data)] {
        if tag == "CellData" && data.is_empty() {
            continue;
        }
        data_arrays(&mut xml, &mut blob, tag, data);
    }
    xml.push_str("<Points>\n");
    let at = append(&mut blob, &f64_bytes(points));
    let _ = writeln!(
        xml,
        "<DataArray type=\"Float64\" Name=\"Points\" NumberOfComponents=\"3\" format=\"appended\" offset=\"{at}\"/>"
    );
    let _ = writeln!(xml, "</Points>\n<{cell_kind}>");
    let conn: Vec<u8> = connectivity.iter().flat_map(|x| x.to_le_bytes()).collect();
    let at = append(&mut blob, &conn);
    let _ = writeln!(xml, "<DataArray type=\"Int64\" Name=\"connectivity\" format=\"appended\" offset=\"{at}\"/>");
    let offs: Vec<u8> = offsets.iter().flat_map(|x| x.to_le_bytes()).collect();
    let at = append(&mut blob, &offs);
    let _ = writeln!(xml, "<DataArray type=\"Int64\" Name=\"offsets\" format=\"appended\" offset=\"{at}\"/>");
    let _ = writeln!(xml, "</{cell_kind}>\n</Piece>\n</PolyData>\n<AppendedData encoding=\"raw\">");
    crate::fs::write_atomic_with(path, |f| {
        f.write_all(xml.as_bytes())?;
        f.write_all(b"_")?;
        f.write_all(&blob)?;
        f.write_all(b"\n</AppendedData>\n</VTKFile>\n")
    })
}

/// Appends one block of the appended-data section to `blob` (a UInt64 byte count, then the
/// bytes) and returns its offset.
fn append(blob: &mut Vec<u8>, bytes: &[u8]) -> usize {
    let at = blob.len();
    blob.extend_from_slice(&(bytes.len() as u64).to_le_bytes());
    blob.extend_from_slice(bytes);
    at
}

fn f64_bytes(v: &[f64]) -> Vec<u8> {
    v.iter().flat_map(|x| x.to_le_bytes()).collect()
}

/// Appends a `<tag>` section of named data arrays to `xml`, their bytes to `blob`.
fn data_arrays(xml: &mut String, blob: &mut Vec<u8>, tag: &str, data: &[Block<'_>]) {
    let _ = writeln!(xml, "<{tag}>");
    for b in data {
        match b {
            Block::F64(v, comps, name) => {
                let at = append(blob, &f64_bytes(v));
                let _ = writeln!(
                    xml,
                    "<DataArray type=\"Float64\" Name=\"{name}\" NumberOfComponents=\"{comps}\" format=\"appended\" offset=\"{at}\"/>"
                );
            }
            Block::U32(v, name) => {
                let bytes: Vec<u8> = v.iter().flat_map(|x| x.to_le_bytes()).collect();
                let at = append(blob, &bytes);
                let _ =
                    writeln!(xml, "<DataArray type=\"UInt32\" Name=\"{name}\" format=\"appended\" offset=\"{at}\"/>");
            }
        }
    }
    let _ = writeln!(xml, "</{tag}>");
}

/// Writes the particles as a `.vtp` file: points at the centres (axial coordinate wrapped),
/// one vertex cell per particle, and point arrays `id`, `radius` (m), `velocity` (m/s),
/// `angular_velocity` (rad/s), `unwrapped_z` (m); the time (s) as field data `TimeValue`.
pub fn write_particles(path: impl AsRef<Path>, p: &Particles, time: f64) -> Result<()> {
    write_particles_oriented(path, p, None, time)
}

/// [`write_particles`], with clumps: each sphere's `body` (its clump's index; written
/// whenever a sphere belongs to one) and, given the clumps' `orientations` (principal frame
/// to space, as [`crate::Simulation::orientations`] gives them), its clump's orientation as
/// a quaternion `orientation` (w, i, j, k).
pub fn write_particles_oriented(
    path: impl AsRef<Path>,
    p: &Particles,
    orientations: Option<&[crate::math::Quat]>,
    time: f64,
) -> Result<()> {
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
    let clumped = p.bodies().iter().any(|&b| b != crate::neighbour::NO_BODY);
    let quats: Vec<f64> = match orientations {
        Some(q) if clumped => p
            .bodies()
            .iter()
            .flat_map(|&b| {
                let q = q.get(b as usize).map_or(crate::math::Quaternion::identity(), |q| *q.quaternion());
                [q.w, q.i, q.j, q.k]
            })
            .collect(),
        _ => Vec::new(),
    };
    if clumped {
        blocks.push(Block::U32(p.bodies(), "body"));
    }
    if !quats.is_empty() {
        blocks.push(Block::F64(&quats, 4, "orientation"));
    }
    write_polydata(
        path.as_ref(),
        &points,
        &blocks,
        ("Verts", (0..n as i64).collect(), (1..=n as i64).collect()),
        &[],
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
    write_surface_mesh(path, &mesh, time)
}

/// Writes a surface mesh as polygons, with its velocities (m/s) as point data
/// `surface_velocity` and its own scalars, `time` (s) as the file's time (see
/// [`write_surface`]; [`AnySimulation::surface`](crate::simulation::AnySimulation::surface)
/// gives the mesh of any simulation).
pub fn write_surface_mesh(path: impl AsRef<Path>, mesh: &SurfaceMesh, time: f64) -> Result<()> {
    let path = path.as_ref();
    let pts: Vec<f64> = mesh.points.iter().flat_map(|p| [p.x, p.y, p.z]).collect();
    let vel: Vec<f64> = mesh.velocities.iter().flat_map(|v| [v.x, v.y, v.z]).collect();
    let (mut conn, mut offs) = (Vec::new(), Vec::new());
    for poly in &mesh.polygons {
        conn.extend(poly.iter().map(|&k| k as i64));
        offs.push(conn.len() as i64);
    }
    let mut blocks = vec![Block::F64(&vel, 3, "surface_velocity")];
    blocks.extend(mesh.scalars.iter().map(|(name, v)| Block::F64(v, 1, name.as_str())));
    write_polydata(path, &pts, &blocks, ("Polys", conn, offs), &[], Some(time))
}

/// Writes the drum's shell (and, for capped drums, its end plates) as polygons, with the
/// surface velocity Ω × x (m/s) as point data and a point array `azimuth` (rad, measured in
/// the turning frame at time `t`, taking the angle as Ω t). [`write_surface`] with the
/// drum's [`Geometry::surface`]; use that one with the simulation's integrated angle
/// ([`crate::Simulation::phase`]) after speed changes.
pub fn write_drum<E: Ends>(path: impl AsRef<Path>, drum: &Drum<E>, t: f64) -> Result<()> {
    write_surface(path, drum, drum.omega * t, t)
}

/// Writes a contact network ([`crate::network::contact_network`]) as a `.vtp` file of lines
/// for force-chain pictures: one line per contact between the two centres (the second end
/// at the first's minimum image, so a line across a periodic seam leaves the cell instead
/// of spanning it), with cell and point arrays `normal_force` (N) and `overlap` (m) and the
/// time (s) as field data `TimeValue`. In ParaView: the *Tube* filter, radius varied by
/// `normal_force`.
///
/// ```
/// use drumdem::prelude::*;
/// let dir = std::env::temp_dir().join(format!("drumdem-doc-contacts-{}", std::process::id()));
/// std::fs::create_dir_all(&dir)?;
/// let sim = SimulationBuilder::new()
///     .geometry(FreeSpace)
///     .add_particle(ParticleInit::at_rest(vec3(0.0, 0.0, 0.0), 1.5e-3))
///     .add_particle(ParticleInit::at_rest(vec3(2.9e-3, 0.0, 0.0), 1.5e-3))
///     .threads(1)
///     .build()?;
/// let net = drumdem::network::contact_network(sim.particles(), sim.law(), sim.geometry());
/// drumdem::vtk::write_contacts(dir.join("contacts.vtp"), sim.particles(), &net, sim.time())?;
/// let file = std::fs::read(dir.join("contacts.vtp"))?;
/// assert!(String::from_utf8_lossy(&file).contains("NumberOfLines=\"1\""));
/// # std::fs::remove_dir_all(&dir)?;
/// # Ok::<(), drumdem::Error>(())
/// ```
pub fn write_contacts(
    path: impl AsRef<Path>,
    p: &Particles,
    contacts: &[crate::network::ContactLine],
    time: f64,
) -> Result<()> {
    write_lines(path.as_ref(), p, contacts, &[], time)
}

/// Writes the contacts a step applied ([`crate::Simulation::applied_contacts`]) as a `.vtp`
/// file of lines, as [`write_contacts`] does for pairs, and one line per wall contact from
/// the particle's centre to the contact point. Cell and point arrays: `normal_force` (N),
/// `tangential_force` (its magnitude, N), `force` (the vector on the first particle, N),
/// `overlap` (m) and `wall` (1 for a wall contact, 0 for a pair); the time (s) as
/// `TimeValue`.
///
/// ```
/// use drumdem::prelude::*;
/// let dir = std::env::temp_dir().join(format!("drumdem-doc-applied-{}", std::process::id()));
/// std::fs::create_dir_all(&dir)?;
/// let mut sim = SimulationBuilder::new()
///     .geometry(Drum::periodic(0.02, 0.02, rpm(10.0)))
///     .fill(Fill::lattice(200))
///     .threads(1)
///     .build()?;
/// sim.run_steps(2000)?;
/// sim.record_contacts(true);
/// sim.step()?;
/// let net = sim.applied_contacts().expect("recorded");
/// drumdem::vtk::write_applied_contacts(dir.join("contacts.vtp"), sim.particles(), &net, sim.time())?;
/// let file = String::from_utf8_lossy(&std::fs::read(dir.join("contacts.vtp"))?).into_owned();
/// let lines = net.pairs.len() + net.walls.len();
/// assert!(file.contains(&format!("NumberOfLines=\"{lines}\"")));
/// # std::fs::remove_dir_all(&dir)?;
/// # Ok::<(), drumdem::Error>(())
/// ```
pub fn write_applied_contacts(
    path: impl AsRef<Path>,
    p: &Particles,
    contacts: &crate::network::AppliedContacts,
    time: f64,
) -> Result<()> {
    write_lines(path.as_ref(), p, &contacts.pairs, &contacts.walls, time)
}

/// Pair lines, then wall lines, with their arrays.
fn write_lines(
    path: &Path,
    p: &Particles,
    pairs: &[crate::network::ContactLine],
    walls: &[crate::network::WallLine],
    time: f64,
) -> Result<()> {
    let m = pairs.len() + walls.len();
    let mut points = Vec::with_capacity(6 * m);
    let (mut normal, mut tangential, mut overlap) =
        (Vec::with_capacity(m), Vec::with_capacity(m), Vec::with_capacity(m));
    let (mut force, mut wall) = (Vec::with_capacity(3 * m), Vec::with_capacity(m));
    // A network of other particles (or of these before a rebuild reordered them) names
    // indices this set may not have.
    let index = |i: u32| {
        ((i as usize) < p.len()).then_some(i as usize).ok_or_else(|| Error::OutOfLimit {
            name: "contact line's particle index",
            value: f64::from(i),
            range: format!("[0, {}): the particles given hold {}", p.len(), p.len()),
        })
    };
    for c in pairs {
        index(c.j)?;
        let a = p.positions()[index(c.i)?];
        let b = a + c.branch;
        points.extend([a.x, a.y, a.z, b.x, b.y, b.z]);
        normal.push(c.normal_force);
        tangential.push(c.tangential_force.norm());
        overlap.push(c.overlap);
        force.extend(c.force.iter());
        wall.push(0.0);
    }
    for w in walls {
        let a = p.positions()[index(w.i)?];
        points.extend([a.x, a.y, a.z, w.point.x, w.point.y, w.point.z]);
        normal.push(w.normal_force);
        tangential.push(w.tangential_force.norm());
        overlap.push(w.overlap);
        force.extend(w.force.iter());
        wall.push(1.0);
    }
    let twice = |v: &[f64], k: usize| v.chunks(k).flat_map(|c| c.iter().chain(c).copied()).collect::<Vec<f64>>();
    let (pn, pt, po, pf, pw) =
        (twice(&normal, 1), twice(&tangential, 1), twice(&overlap, 1), twice(&force, 3), twice(&wall, 1));
    let m = m as i64;
    write_polydata(
        path,
        &points,
        &[
            Block::F64(&pn, 1, "normal_force"),
            Block::F64(&pt, 1, "tangential_force"),
            Block::F64(&pf, 3, "force"),
            Block::F64(&po, 1, "overlap"),
            Block::F64(&pw, 1, "wall"),
        ],
        ("Lines", (0..2 * m).collect(), (1..=m).map(|k| 2 * k).collect()),
        &[
            Block::F64(&normal, 1, "normal_force"),
            Block::F64(&tangential, 1, "tangential_force"),
            Block::F64(&force, 3, "force"),
            Block::F64(&overlap, 1, "overlap"),
            Block::F64(&wall, 1, "wall"),
        ],
        Some(time),
    )
}

/// Writes a `.pvd` collection listing `frames` as (time in s, file name relative to the
/// collection). File names are escaped for XML.
pub fn write_collection(path: impl AsRef<Path>, frames: &[(f64, String)]) -> Result<()> {
    let mut s = String::from("<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\">\n<Collection>\n");
    for (t, file) in frames {
        let _ = writeln!(s, "<DataSet timestep=\"{}\" part=\"0\" file=\"{}\"/>", time_text(*t), xml_escape(file));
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
/// A frame that cannot be written stops the run by default: the step after which it failed
/// returns the error ([`OutputFailure::Stop`]; the frames before it stay listed and
/// complete). With [`VtkOutput::on_failure`]`(`[`OutputFailure::Warn`]`)` the first failure
/// is printed to stderr and the run goes on. Either way the first one is kept in
/// [`VtkOutput::error`].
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
pub struct VtkOutput {
    dir: PathBuf,
    frames: Vec<(f64, String)>,
    error: Option<String>,
    policy: OutputFailure,
    /// A failure not yet taken by the simulation (under [`OutputFailure::Stop`]).
    pending: Option<Error>,
    surface: Option<Extra<f64, Option<SurfaceMesh>>>,
    contacts: Option<Extra<Particles, Vec<ContactLine>>>,
    /// Writes the contacts the step applied ([`VtkOutput::with_applied_contacts`]), and the
    /// frames so far.
    applied: Option<Vec<(f64, String)>>,
}

/// A further series written with each frame: how to make it, and the frames so far.
struct Extra<A: ?Sized, B> {
    make: Box<dyn Fn(&A) -> B + Send>,
    frames: Vec<(f64, String)>,
}

impl std::fmt::Debug for VtkOutput {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("VtkOutput")
            .field("dir", &self.dir)
            .field("frames", &self.frames.len())
            .field("surface", &self.surface.is_some())
            .field("contacts", &self.contacts.is_some())
            .field("error", &self.error)
            .finish()
    }
}

impl VtkOutput {
    /// Writes into `dir`, creating it.
    pub fn new(dir: impl Into<PathBuf>) -> Result<Self> {
        let dir = dir.into();
        std::fs::create_dir_all(&dir).map_err(|e| Error::io(&dir, e))?;
        Ok(VtkOutput {
            dir,
            frames: Vec::new(),
            error: None,
            policy: OutputFailure::Stop,
            pending: None,
            surface: None,
            contacts: None,
            applied: None,
        })
    }

    /// The same, also writing the geometry's surface with each frame, turned by the
    /// frame's phase (`surface_<step>.vtp`, listed in `surface.pvd`): what shows lifters
    /// turning with the shell.
    pub fn with_surface<G: Geometry>(mut self, geometry: G) -> Self {
        self.surface = Some(Extra { make: Box::new(move |angle: &f64| geometry.surface(*angle)), frames: Vec::new() });
        self
    }

    /// The same, also writing the contact network with each frame (`contacts_<step>.vtp`,
    /// listed in `contacts.pvd`; see [`write_contacts`]): force chains, with the normal
    /// force of `law` (the simulation's law, [`crate::Simulation::law`]).
    pub fn with_contacts<L: ContactLaw, G: Geometry>(mut self, law: L, geometry: G) -> Self {
        self.contacts = Some(Extra {
            make: Box::new(move |p: &Particles| crate::network::contact_network(p, &law, &geometry)),
            frames: Vec::new(),
        });
        self
    }

    /// The same, also writing with each frame the contacts of the step's force pass with
    /// the forces it applied (`contacts_<step>.vtp`, listed in `contacts.pvd`; see
    /// [`write_applied_contacts`]): force chains with normal and tangential parts, and the
    /// wall and lifter contacts as lines to their contact points. The simulation must
    /// record them ([`crate::Simulation::record_contacts`]`(true)` before attaching); a
    /// frame before the first step has no lines.
    pub fn with_applied_contacts(mut self) -> Self {
        self.applied = Some(Vec::new());
        self
    }

    /// The same, with `policy` for a frame that cannot be written (default
    /// [`OutputFailure::Stop`]).
    pub fn on_failure(mut self, policy: OutputFailure) -> Self {
        self.policy = policy;
        self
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

/// Records `name` at `time` in `frames` (replacing an entry for the same file, after a
/// restore) and rewrites the collection `pvd`.
fn list_frame(dir: &Path, pvd: &str, frames: &mut Vec<(f64, String)>, time: f64, name: String) -> Result<()> {
    match frames.iter_mut().find(|(_, f)| *f == name) {
        Some(entry) => entry.0 = time,
        None => frames.push((time, name)),
    }
    write_collection(dir.join(pvd), frames)
}

impl Observer for VtkOutput {
    fn observe(&mut self, frame: &Frame<'_>) {
        let VtkOutput { dir, frames, error, surface, contacts, applied, policy, pending } = self;
        let name = format!("particles_{:08}.vtp", frame.step);
        let mut r = write_particles_oriented(dir.join(&name), frame.particles, frame.orientations, frame.time)
            .and_then(|()| list_frame(dir, "particles.pvd", frames, frame.time, name));
        if let Some(extra) = surface
            && let Some(mesh) = (extra.make)(&frame.phase)
        {
            let name = format!("surface_{:08}.vtp", frame.step);
            r = r
                .and_then(|()| write_surface_mesh(dir.join(&name), &mesh, frame.time))
                .and_then(|()| list_frame(dir, "surface.pvd", &mut extra.frames, frame.time, name));
        }
        if let Some(extra) = contacts {
            let net = (extra.make)(frame.particles);
            let name = format!("contacts_{:08}.vtp", frame.step);
            r = r
                .and_then(|()| write_contacts(dir.join(&name), frame.particles, &net, frame.time))
                .and_then(|()| list_frame(dir, "contacts.pvd", &mut extra.frames, frame.time, name));
        }
        if let Some(listed) = applied {
            let name = format!("contacts_{:08}.vtp", frame.step);
            let path = dir.join(&name);
            let net = match (frame.contacts_recorded(), frame.applied_contacts()) {
                (true, Some(net)) => Ok(net),
                (true, None) => Ok(AppliedContacts { time: frame.time, ..Default::default() }),
                (false, _) => Err(Error::io(
                    &path,
                    std::io::Error::other(
                        "the applied contacts are not recorded: call Simulation::record_contacts(true)",
                    ),
                )),
            };
            r = r
                .and(net)
                .and_then(|net| write_applied_contacts(&path, frame.particles, &net, frame.time))
                .and_then(|()| list_frame(dir, "contacts.pvd", listed, frame.time, name));
        }
        if let Err(e) = r {
            crate::simulation::output_failed(e, *policy, error, pending, "ParaView frame");
        }
    }

    fn take_failure(&mut self) -> Option<Error> {
        self.pending.take()
    }
}
