//! Reading and writing the formats DEM users already have.
//!
//! [`read_lammps_data`] reads a LAMMPS / LIGGGHTS data file of spheres (`atom_style sphere`
//! or `granular`: `id type diameter density x y z` in the Atoms section, `id vx vy vz ωx ωy
//! ωz` in the Velocities section), so a state prepared with those codes (for example the
//! spun-up drums of `shared/peers/data/`) can be continued here.

use std::collections::BTreeMap;
use std::path::Path;

use crate::math::vec3;
use crate::particles::ParticleInit;

/// One sphere read from a data file.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DataAtom {
    /// The file's atom id.
    pub id: u64,
    /// Atom type.
    pub kind: u32,
    /// Density, kg/m³.
    pub density: f64,
    /// Initial state (radius = diameter / 2).
    pub init: ParticleInit,
}

/// Errors reading a data file, with the line number.
#[derive(Debug, thiserror::Error)]
pub enum DataError {
    /// The file could not be read.
    #[error("cannot read {path}: {source}")]
    Io {
        /// The path.
        path: String,
        /// The cause.
        source: std::io::Error,
    },
    /// A line could not be parsed.
    #[error("line {line}: {what}")]
    Parse {
        /// 1-based line number.
        line: usize,
        /// What was wrong.
        what: String,
    },
}

/// Reads the spheres of a LAMMPS / LIGGGHTS data file, sorted by atom id. Units are the
/// file's; this crate expects SI.
pub fn read_lammps_data(path: impl AsRef<Path>) -> Result<Vec<DataAtom>, DataError> {
    let path = path.as_ref();
    let text =
        std::fs::read_to_string(path).map_err(|source| DataError::Io { path: path.display().to_string(), source })?;
    parse_lammps_data(&text)
}

/// Parses the text of a data file (see [`read_lammps_data`]).
pub fn parse_lammps_data(text: &str) -> Result<Vec<DataAtom>, DataError> {
    #[derive(PartialEq)]
    enum Section {
        Header,
        Atoms,
        Velocities,
        Other,
    }
    let mut section = Section::Header;
    let mut atoms: BTreeMap<u64, DataAtom> = BTreeMap::new();
    let mut expected = None;
    let num = |tok: Option<&str>, line: usize, what: &str| -> Result<f64, DataError> {
        let t = tok.ok_or_else(|| DataError::Parse { line, what: format!("missing {what}") })?;
        let v: f64 = t.parse().map_err(|_| DataError::Parse { line, what: format!("bad {what} {t:?}") })?;
        if v.is_finite() { Ok(v) } else { Err(DataError::Parse { line, what: format!("non-finite {what}") }) }
    };
    // Ids, types and counts are non-negative integers (no sign, no fraction).
    let int = |tok: Option<&str>, line: usize, what: &str| -> Result<u64, DataError> {
        let t = tok.ok_or_else(|| DataError::Parse { line, what: format!("missing {what}") })?;
        let bad = || DataError::Parse { line, what: format!("bad {what} {t:?} (a non-negative integer)") };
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
                    expected = Some(int(it.next(), line, "atom count")? as usize);
                }
            }
            Section::Atoms => {
                let id = int(it.next(), line, "atom id")?;
                let kind = u32::try_from(int(it.next(), line, "atom type")?)
                    .map_err(|_| DataError::Parse { line, what: "atom type too large".into() })?;
                if kind == 0 {
                    return Err(DataError::Parse { line, what: "atom type 0 (types start at 1)".into() });
                }
                let diameter = num(it.next(), line, "diameter")?;
                let density = num(it.next(), line, "density")?;
                let x = num(it.next(), line, "x")?;
                let y = num(it.next(), line, "y")?;
                let z = num(it.next(), line, "z")?;
                let init = ParticleInit::at_rest(vec3(x, y, z), 0.5 * diameter);
                if atoms.insert(id, DataAtom { id, kind, density, init }).is_some() {
                    return Err(DataError::Parse { line, what: format!("atom id {id} appears twice") });
                }
            }
            Section::Velocities => {
                let id = int(it.next(), line, "atom id")?;
                if !with_velocity.insert(id) {
                    return Err(DataError::Parse { line, what: format!("velocity of atom {id} given twice") });
                }
                let mut v = [0.0; 6];
                for (c, name) in v.iter_mut().zip(["vx", "vy", "vz", "wx", "wy", "wz"]) {
                    *c = num(it.next(), line, name)?;
                }
                let a = atoms
                    .get_mut(&id)
                    .ok_or_else(|| DataError::Parse { line, what: format!("velocity for unknown atom {id}") })?;
                a.init.velocity = vec3(v[0], v[1], v[2]);
                a.init.angular_velocity = vec3(v[3], v[4], v[5]);
            }
            Section::Other => {}
        }
    }
    if let Some(n) = expected
        && n != atoms.len()
    {
        return Err(DataError::Parse { line: 0, what: format!("header says {n} atoms, found {}", atoms.len()) });
    }
    Ok(atoms.into_values().collect())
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
    }
}
