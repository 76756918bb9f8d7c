//! Reading and writing the formats DEM users already have.
//!
//! [`read_dump`] reads a snapshot of a LAMMPS / LIGGGHTS `dump custom` text file (id, type,
//! position, radius or diameter, velocities) into particle states, to measure it here.
//!
//! [`read_lammps_data`] reads a LAMMPS / LIGGGHTS data file of spheres (`atom_style sphere`
//! or `granular`: `id type diameter density x y z` in the Atoms section, `id vx vy vz ωx ωy
//! ωz` in the Velocities section), so a state prepared with those codes (for example the
//! spun-up drums of `peers/data/`) can be continued here. [`write_lammps_data`] writes the
//! same format (atom type = species + 1), so a state prepared here can be continued there, or
//! given to both codes for a side-by-side run.
//!
//! ```
//! use drumdem::prelude::*;
//!
//! let text = "LAMMPS data file\n\n2 atoms\n1 atom types\n\n\
//!             -0.05 0.05 xlo xhi\n-0.05 0.05 ylo yhi\n0 0.152 zlo zhi\n\n\
//!             Atoms # sphere\n\n\
//!             1 1 0.003 2500 0.0 -0.04 0.05\n\
//!             2 1 0.003 2500 0.0 -0.04 0.06\n";
//! let atoms = drumdem::io::parse_lammps_data(text)?;
//! assert_eq!(atoms.len(), 2);
//! // Continue the state in a drum of our own.
//! let mut sim = SimulationBuilder::new()
//!     .geometry(Drum::periodic(0.05, 0.152, rpm(10.0)))
//!     .density(atoms[0].density)
//!     .add_particles(atoms.iter().map(|a| a.init))
//!     .threads(1)
//!     .build()?;
//! sim.run_steps(10)?;
//! # Ok::<(), drumdem::Error>(())
//! ```

mod dump;

use std::collections::BTreeMap;
use std::path::Path;

use crate::error::{Error, Result};
use crate::math::vec3;
use crate::particles::{ParticleInit, Particles};

pub use dump::{DumpAtom, DumpSnapshot, parse_dump, read_dump};

/// One sphere read from a data file.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub struct DataAtom {
    /// The file's atom id.
    pub id: u64,
    /// Atom type.
    pub kind: u32,
    /// Density, kg/m³.
    pub density: f64,
    /// Initial state: radius = diameter / 2, species = atom type − 1, the atom's own density.
    pub init: ParticleInit,
}

/// Errors reading a data file are [`crate::error::Error::DataFile`] (with the file and line) and
/// [`crate::error::Error::Io`]; this alias is kept for code written against earlier versions.
#[deprecated(since = "0.2.0", note = "data-file errors are `drumdem::Error` (`Error::DataFile`, `Error::Io`)")]
pub type DataError = Error;

/// Name used for the text given to [`parse_lammps_data`] in its errors.
pub const TEXT_SOURCE: &str = "<text>";

/// Reads the spheres of a LAMMPS / LIGGGHTS data file, sorted by atom id. Units are the
/// file's; this crate expects SI.
///
/// Errors name the file: [`Error::Io`] when it cannot be read (with its
/// [`std::io::ErrorKind`]), [`Error::DataFile`] with the line when its contents are not a
/// valid data file (not UTF-8, a malformed number, a diameter or density that is not a
/// finite number > 0, a duplicate or unknown atom id, a count that does not match).
pub fn read_lammps_data(path: impl AsRef<Path>) -> Result<Vec<DataAtom>> {
    let path = path.as_ref();
    let bytes = std::fs::read(path).map_err(|source| Error::io(path, source))?;
    let text = match std::str::from_utf8(&bytes) {
        Ok(t) => t,
        Err(e) => {
            let line = 1 + bytes[..e.valid_up_to()].iter().filter(|&&b| b == b'\n').count();
            return Err(Error::DataFile {
                path: path.to_path_buf(),
                line,
                message: format!("not UTF-8 text (invalid byte at offset {})", e.valid_up_to()),
            });
        }
    };
    parse(text, path)
}

/// The first words of LAMMPS data-file section headers ("Pair Coeffs" starts with "Pair").
const SECTIONS: [&str; 25] = [
    "Atoms",
    "Velocities",
    "Masses",
    "Ellipsoids",
    "Lines",
    "Triangles",
    "Bodies",
    "Bonds",
    "Angles",
    "Dihedrals",
    "Impropers",
    "Pair",
    "PairIJ",
    "Bond",
    "Angle",
    "Dihedral",
    "Improper",
    "BondBond",
    "BondAngle",
    "MiddleBondTorsion",
    "EndBondTorsion",
    "AngleTorsion",
    "AngleAngleTorsion",
    "BondBond13",
    "AngleAngle",
];

/// Parses the text of a data file (see [`read_lammps_data`]); errors name the source
/// [`TEXT_SOURCE`].
pub fn parse_lammps_data(text: &str) -> Result<Vec<DataAtom>> {
    parse(text, Path::new(TEXT_SOURCE))
}

fn parse(text: &str, path: &Path) -> Result<Vec<DataAtom>> {
    #[derive(PartialEq)]
    enum Section {
        Header,
        Atoms,
        Velocities,
        Other,
    }
    let err = |line: usize, message: String| Error::DataFile { path: path.to_path_buf(), line, message };
    let mut section = Section::Header;
    let mut atoms: BTreeMap<u64, DataAtom> = BTreeMap::new();
    let mut expected = None;
    let num = |tok: Option<&str>, line: usize, what: &str| -> Result<f64> {
        let t = tok.ok_or_else(|| err(line, format!("missing {what}")))?;
        let v: f64 = t.parse().map_err(|_| err(line, format!("bad {what} {t:?}")))?;
        if v.is_finite() { Ok(v) } else { Err(err(line, format!("non-finite {what} {t:?}"))) }
    };
    // Ids, types and counts are non-negative integers (no sign, no fraction).
    let int = |tok: Option<&str>, line: usize, what: &str| -> Result<u64> {
        let t = tok.ok_or_else(|| err(line, format!("missing {what}")))?;
        let bad = || err(line, format!("bad {what} {t:?} (a non-negative integer)"));
        if !t.bytes().all(|b| b.is_ascii_digit()) {
            return Err(bad());
        }
        t.parse().map_err(|_| bad())
    };
    let mut with_velocity = std::collections::BTreeSet::new();
    for (k, raw) in text.lines().enumerate() {
        let line = k + 1;
        if k == 0 {
            continue; // the title line
        }
        let content = raw.split('#').next().unwrap_or("").trim();
        if content.is_empty() {
            continue;
        }
        let first = content.split_whitespace().next().unwrap_or("");
        if first.chars().next().is_some_and(|c| c.is_ascii_alphabetic()) {
            // Inside Atoms or Velocities a word that names no LAMMPS section is a bad atom
            // line ("nan 1 ..."), not the start of another section that drops the rest.
            if matches!(section, Section::Atoms | Section::Velocities) && !SECTIONS.contains(&first) {
                return Err(err(line, format!("bad atom id {first:?} (a non-negative integer, or a section name)")));
            }
            section = match first {
                "Atoms" => Section::Atoms,
                "Velocities" => Section::Velocities,
                _ => Section::Other,
            };
            continue;
        }
        let mut it = content.split_whitespace();
        match section {
            Section::Header => {
                if content.ends_with(" atoms") {
                    let n = int(it.next(), line, "atom count")?;
                    expected = Some(usize::try_from(n).map_err(|_| err(line, format!("atom count {n} too large")))?);
                }
            }
            Section::Atoms => {
                let id = int(it.next(), line, "atom id")?;
                let kind = u32::try_from(int(it.next(), line, "atom type")?)
                    .map_err(|_| err(line, format!("atom {id}: atom type too large")))?;
                if kind == 0 {
                    return Err(err(line, format!("atom {id}: atom type 0 (types start at 1)")));
                }
                // Every value of an atom's line names the atom.
                let of_atom = |r: Result<f64>| {
                    r.map_err(|e| match e {
                        Error::DataFile { path, line, message } => {
                            Error::DataFile { path, line, message: format!("atom {id}: {message}") }
                        }
                        e => e,
                    })
                };
                let positive = |tok: Option<&str>, what: &str| -> Result<f64> {
                    let v = of_atom(num(tok, line, what))?;
                    if v > 0.0 { Ok(v) } else { Err(err(line, format!("atom {id}: {what} {v} must be > 0"))) }
                };
                let diameter = positive(it.next(), "diameter")?;
                let density = positive(it.next(), "density")?;
                let x = of_atom(num(it.next(), line, "x"))?;
                let y = of_atom(num(it.next(), line, "y"))?;
                let z = of_atom(num(it.next(), line, "z"))?;
                // Atom type t is species t − 1; the atom keeps its own density.
                let species =
                    u16::try_from(kind - 1).ok().filter(|&s| s < crate::contact::Kinematics::WALL_SPECIES).ok_or_else(
                        || err(line, format!("atom {id}: atom type {kind} above 65535 (one species per type)")),
                    )?;
                let init =
                    ParticleInit::at_rest(vec3(x, y, z), 0.5 * diameter).with_species(species).with_density(density);
                if atoms.insert(id, DataAtom { id, kind, density, init }).is_some() {
                    return Err(err(line, format!("atom id {id} appears twice")));
                }
            }
            Section::Velocities => {
                let id = int(it.next(), line, "atom id")?;
                if !with_velocity.insert(id) {
                    return Err(err(line, format!("velocity of atom {id} given twice")));
                }
                let mut v = [0.0; 6];
                for (c, name) in v.iter_mut().zip(["vx", "vy", "vz", "wx", "wy", "wz"]) {
                    *c = num(it.next(), line, name)?;
                }
                let a = atoms.get_mut(&id).ok_or_else(|| err(line, format!("velocity for unknown atom {id}")))?;
                a.init.velocity = vec3(v[0], v[1], v[2]);
                a.init.angular_velocity = vec3(v[3], v[4], v[5]);
                // A spin whose surface outruns sound in steel is a corrupt file, not a state
                // (crate::simulation::MAX_SPIN_SURFACE_SPEED).
                if let Some((w, range)) =
                    crate::simulation::limits::check_spin(&a.init.angular_velocity, a.init.radius, None)
                {
                    return Err(err(line, format!("atom {id}: angular velocity {w:e} rad/s outside {range}")));
                }
            }
            Section::Other => {}
        }
    }
    if let Some(n) = expected
        && n != atoms.len()
    {
        return Err(err(0, format!("header says {n} atoms, found {}", atoms.len())));
    }
    Ok(atoms.into_values().collect())
}

/// Writes `particles` as a LAMMPS / LIGGGHTS data file (`atom_style granular` / `sphere`:
/// `id type diameter density x y z` in the Atoms section, `id vx vy vz ωx ωy ωz` in the
/// Velocities section; SI units) with the box `lo`–`hi` (m). Atom ids are the particle ids
/// plus 1; the atom type is the species plus 1, as [`read_lammps_data`] reads them; numbers
/// are written in Rust's shortest round-trip form, so reading the file back gives the same
/// positions, velocities, angular velocities and radii, bit for bit (the density is the mass
/// over the sphere's volume: it may differ from the scene's in the last bit). The file is written to a temporary file and renamed ([`crate::fs::write_atomic_with`]):
/// it is complete or absent.
///
/// Errors: [`Error::NotFinite`] / [`Error::OutOfRange`] for a box that is not finite or
/// whose `lo` is not below `hi`; [`Error::ParticleOutside`] for a particle centre outside
/// it (LAMMPS would drop it); [`Error::Io`] when the file cannot be written.
///
/// ```
/// use drumdem::prelude::*;
/// let drum = Drum::periodic(0.05, 0.152, rpm(10.0));
/// let sim = SimulationBuilder::new().geometry(drum).fill(Fill::lattice(100)).seed(1).threads(1).build()?;
/// let path = std::env::temp_dir().join(format!("drumdem_doc_{}.data", std::process::id()));
/// drumdem::io::write_lammps_data(&path, sim.particles(), vec3(-0.05, -0.05, 0.0), vec3(0.05, 0.05, 0.152))?;
/// let atoms = drumdem::io::read_lammps_data(&path)?;
/// assert_eq!(atoms[7].init.position, sim.particles().positions()[7]);
/// # std::fs::remove_file(&path).ok();
/// # Ok::<(), drumdem::Error>(())
/// ```
pub fn write_lammps_data(
    path: impl AsRef<Path>,
    particles: &Particles,
    lo: crate::math::Vec3,
    hi: crate::math::Vec3,
) -> Result<()> {
    for (name, v) in [("box lo", lo), ("box hi", hi)] {
        if let Some(&value) = v.iter().find(|x| !x.is_finite()) {
            return Err(Error::NotFinite { name, value });
        }
    }
    if let Some(k) = (0..3).find(|&k| lo[k] >= hi[k]) {
        return Err(Error::OutOfRange { name: "box hi − lo", value: hi[k] - lo[k], range: "(0, ∞) on each axis" });
    }
    let (ids, x, v, w) =
        (particles.ids(), particles.positions(), particles.velocities(), particles.angular_velocities());
    if let Some(i) = (0..particles.len()).find(|&i| (0..3).any(|k| x[i][k] < lo[k] || x[i][k] > hi[k])) {
        return Err(Error::ParticleOutside { id: ids[i], x: x[i].x, y: x[i].y, z: x[i].z });
    }
    // Written in id order, as LAMMPS writes its own.
    let mut order: Vec<usize> = (0..particles.len()).collect();
    order.sort_unstable_by_key(|&i| ids[i]);
    let types = particles.species().iter().map(|&s| u32::from(s) + 1).max().unwrap_or(1);
    crate::fs::write_atomic_with(path, |f| {
        use std::io::Write;
        writeln!(f, "LAMMPS data file written by drumdem {}\n", env!("CARGO_PKG_VERSION"))?;
        writeln!(f, "{} atoms\n{types} atom types\n", particles.len())?;
        writeln!(f, "{:e} {:e} xlo xhi\n{:e} {:e} ylo yhi\n{:e} {:e} zlo zhi\n", lo.x, hi.x, lo.y, hi.y, lo.z, hi.z)?;
        writeln!(f, "Atoms # granular\n")?;
        for &i in &order {
            let r = particles.radii()[i];
            let density = particles.masses()[i] / crate::particles::sphere_mass(1.0, r);
            let t = u32::from(particles.species()[i]) + 1;
            writeln!(
                f,
                "{} {t} {:e} {:e} {:e} {:e} {:e}",
                u64::from(ids[i]) + 1,
                2.0 * r,
                density,
                x[i].x,
                x[i].y,
                x[i].z
            )?;
        }
        writeln!(f, "\nVelocities\n")?;
        for &i in &order {
            let (v, w) = (v[i], w[i]);
            writeln!(f, "{} {:e} {:e} {:e} {:e} {:e} {:e}", u64::from(ids[i]) + 1, v.x, v.y, v.z, w.x, w.y, w.z)?;
        }
        Ok(())
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_atoms_and_velocities() {
        let text = "title\n\n2 atoms\n1 atom types\n\nAtoms\n\n2 1 3e-3 2500 0.1 0.2 0.3\n1 1 2e-3 2500 0 0 0\n\nVelocities\n\n1 1 2 3 4 5 6\n";
        let a = parse_lammps_data(text).unwrap();
        assert_eq!(a.len(), 2);
        assert_eq!(a[0].id, 1);
        assert_eq!(a[0].init.radius, 1e-3);
        assert_eq!(a[0].init.angular_velocity, vec3(4.0, 5.0, 6.0));
        assert_eq!(a[1].init.position, vec3(0.1, 0.2, 0.3));
        assert!(parse_lammps_data("t\n\nAtoms\n\n1 1 x 2500 0 0 0\n").is_err());
        assert!(parse_lammps_data("t\n3 atoms\nAtoms\n\n1 1 1 2500 0 0 0\n").is_err());
    }

    #[test]
    fn written_data_reads_back_the_same_bits() {
        use crate::prelude::*;
        let drum = Drum::periodic(0.05, 0.152, rpm(10.0));
        let mut sim =
            SimulationBuilder::new().geometry(drum).fill(Fill::lattice(300)).seed(3).threads(1).build().unwrap();
        sim.run_steps(200).unwrap(); // velocities and spins that are not zero
        let dir = std::env::temp_dir().join(format!("drumdem_io_{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("state.data");
        let (lo, hi) = (vec3(-0.05, -0.05, 0.0), vec3(0.05, 0.05, 0.152));
        write_lammps_data(&path, sim.particles(), lo, hi).unwrap();
        let atoms = read_lammps_data(&path).unwrap();
        let p = sim.particles();
        assert_eq!(atoms.len(), p.len());
        for a in &atoms {
            let i = p.index_of((a.id - 1) as u32).unwrap();
            assert_eq!(a.init.position, p.positions()[i]);
            assert_eq!(a.init.velocity, p.velocities()[i]);
            assert_eq!(a.init.angular_velocity, p.angular_velocities()[i]);
            assert_eq!(a.init.radius, p.radii()[i]);
            assert_eq!(a.kind, u32::from(p.species()[i]) + 1);
            approx::assert_relative_eq!(a.density, 2500.0, max_relative = 1e-14);
        }
        assert!(p.velocities().iter().any(|v| v.norm() > 0.0));
        // A box that does not hold every centre, or is empty or not finite, is refused and
        // leaves the file as it was.
        let before = std::fs::read(&path).unwrap();
        let small = write_lammps_data(&path, p, lo, vec3(0.05, 0.05, 0.1)).unwrap_err();
        assert!(matches!(small, Error::ParticleOutside { .. }), "{small}");
        assert!(matches!(write_lammps_data(&path, p, hi, lo), Err(Error::OutOfRange { .. })));
        assert!(matches!(write_lammps_data(&path, p, lo, vec3(f64::NAN, 0.05, 0.152)), Err(Error::NotFinite { .. })));
        assert_eq!(std::fs::read(&path).unwrap(), before);
        std::fs::remove_dir_all(&dir).ok();
    }

    #[test]
    fn refuses_bad_ids_and_types() {
        let atoms = |body: &str| parse_lammps_data(&format!("t\n\nAtoms\n\n{body}"));
        for (what, body, expect) in [
            ("duplicate id", "1 1 2e-3 2500 0 0 0\n1 1 2e-3 2500 0.1 0 0\n", "appears twice"),
            ("fractional id", "2.7 1 2e-3 2500 0 0 0\n", "bad atom id \"2.7\""),
            ("negative id", "-5 1 2e-3 2500 0 0 0\n", "bad atom id \"-5\""),
            ("negative type", "1 -1 2e-3 2500 0 0 0\n", "bad atom type \"-1\""),
            ("huge type", "1 99999999999 2e-3 2500 0 0 0\n", "atom type too large"),
            ("type 0", "1 0 2e-3 2500 0 0 0\n", "atom type 0"),
            ("signed id", "+5 1 2e-3 2500 0 0 0\n", "bad atom id \"+5\""),
            ("velocity twice", "1 1 2e-3 2500 0 0 0\n\nVelocities\n\n1 0 0 0 0 0 0\n1 1 0 0 0 0 0\n", "given twice"),
        ] {
            let err = atoms(body).expect_err(what).to_string();
            assert!(err.contains(expect), "{what}: {err}");
        }
        assert!(parse_lammps_data("t\n2.5 atoms\nAtoms\n\n1 1 1 2500 0 0 0\n").is_err(), "fractional count");
        // A word in the Atoms section that is no section name is an error: it ended the
        // section silently, dropping the atoms after it.
        let e = atoms("1 1 1e-3 2500 0 0 0\nnan 1 1e-3 2500 0 0 0\n2 1 1e-3 2500 0 0 0\n").unwrap_err();
        assert!(e.to_string().contains("line 6: bad atom id \"nan\""), "{e}");
        assert_eq!(atoms("1 1 1e-3 2500 0 0 0\n\nMasses\n\n1 1.0\n").unwrap().len(), 1);
    }

    #[test]
    fn refuses_sizes_and_densities_that_are_not_positive_naming_atom_and_line() {
        for (body, expect) in [
            ("7 1 0 2500 0 0 0\n", "line 5: atom 7: diameter 0 must be > 0"),
            ("7 1 -2e-3 2500 0 0 0\n", "line 5: atom 7: diameter -0.002 must be > 0"),
            ("7 1 inf 2500 0 0 0\n", "line 5: atom 7: non-finite diameter \"inf\""),
            ("7 1 NaN 2500 0 0 0\n", "line 5: atom 7: non-finite diameter \"NaN\""),
            ("7 1 2e-3 0 0 0 0\n", "line 5: atom 7: density 0 must be > 0"),
            ("7 1 2e-3 -1 0 0 0\n", "line 5: atom 7: density -1 must be > 0"),
            ("7 1 2e-3 1e400 0 0 0\n", "line 5: atom 7: non-finite density \"1e400\""),
            ("7 1 2e-3 2500 0 nan 0\n", "line 5: atom 7: non-finite y \"nan\""),
        ] {
            let err = parse_lammps_data(&format!("t\n\nAtoms\n\n{body}")).unwrap_err();
            assert!(matches!(err, Error::DataFile { line: 5, .. }), "{body:?}: {err:?}");
            assert_eq!(err.to_string(), format!("<text>: {expect}"), "{body:?}");
        }
    }

    #[test]
    fn errors_name_the_file_and_non_utf8_is_a_format_error() {
        let dir = std::env::temp_dir().join(format!("drumdem-io-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("bed.data");
        std::fs::write(&path, b"title\n\nAtoms\n\n1 1 2e-3 2500 0 0 0\n2 1 \xff 2500 0 0 0\n").unwrap();
        let err = read_lammps_data(&path).unwrap_err();
        assert!(matches!(err, Error::DataFile { line: 6, .. }), "{err:?}");
        assert_eq!(err.path(), Some(path.as_path()));
        assert!(err.to_string().starts_with(&format!("{}: line 6: not UTF-8", path.display())), "{err}");

        std::fs::write(&path, "title\n\nAtoms\n\n1 1 2e-3 2500 0 0 0\n1 1 2e-3 2500 0 0 0\n").unwrap();
        let err = read_lammps_data(&path).unwrap_err();
        assert_eq!(err.to_string(), format!("{}: line 6: atom id 1 appears twice", path.display()));

        let missing = dir.join("missing.data");
        let err = read_lammps_data(&missing).unwrap_err();
        assert_eq!(err.io_kind(), Some(std::io::ErrorKind::NotFound));
        assert_eq!(err.path(), Some(missing.as_path()));
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
