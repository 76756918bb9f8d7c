//! LAMMPS / LIGGGHTS text dumps (`dump custom`) of spheres: one snapshot read into particle
//! states, for the measures of `drumdem::measure`, `drumdem::mixing` and
//! `drumdem::dispersion` on data that did not come from a simulation.

use std::path::Path;

use super::TEXT_SOURCE;
use crate::error::{Error, Result};
use crate::math::{Vec3, vec3};
use crate::particles::ParticleInit;

/// One sphere of a dump snapshot.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub struct DumpAtom {
    /// The dump's atom id.
    pub id: u64,
    /// Atom type (1-based, as LAMMPS writes it).
    pub kind: u32,
    /// Position, velocity (zero when the dump has none), radius (half the diameter when
    /// the dump gives a diameter) and species = type − 1, in the dump's units.
    pub init: ParticleInit,
}

/// The first snapshot of a dump: its timestep and atoms, sorted by id.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct DumpSnapshot {
    /// The `ITEM: TIMESTEP` value.
    pub timestep: u64,
    /// The atoms, sorted by id.
    pub atoms: Vec<DumpAtom>,
}

/// Reads the first snapshot of a `dump custom` text file with the columns `id`, `type`, `x`,
/// `y`, `z` and `radius` (or `diameter`), and optionally `vx vy vz` and `omegax omegay
/// omegaz`, in any order among others (scaled `xs ys zs` and unwrapped `xu yu zu` positions
/// are read too). Units are the dump's; this crate expects SI.
///
/// Errors name the file and line ([`Error::DataFile`]): a missing column (listing the
/// columns found), a line with too few fields, a malformed or non-finite number, a radius
/// that is not > 0, a duplicate id, an atom count other than the header's.
pub fn read_dump(path: impl AsRef<Path>) -> Result<DumpSnapshot> {
    let path = path.as_ref();
    let bytes = std::fs::read(path).map_err(|e| Error::io(path, e))?;
    let text = String::from_utf8(bytes).map_err(|_| err(path, 0, "not UTF-8 text".into()))?;
    parse(&text, path)
}

/// [`read_dump`] of text in memory (errors name the file `<text>`).
///
/// ```
/// let text = "ITEM: TIMESTEP\n200\nITEM: NUMBER OF ATOMS\n2\nITEM: BOX BOUNDS ff ff pp\n\
///             -0.05 0.05\n-0.05 0.05\n0 0.152\nITEM: ATOMS id type radius x y z\n\
///             2 1 1.5e-3 0.0 -0.04 0.06\n1 2 1.5e-3 0.0 -0.04 0.05\n";
/// let s = drumdem::io::parse_dump(text)?;
/// assert_eq!(s.timestep, 200);
/// assert_eq!(s.atoms[0].id, 1);
/// assert_eq!(s.atoms[0].init.species, 1);
/// # Ok::<(), drumdem::Error>(())
/// ```
pub fn parse_dump(text: &str) -> Result<DumpSnapshot> {
    parse(text, Path::new(TEXT_SOURCE))
}

fn err(path: &Path, line: usize, message: String) -> Error {
    Error::DataFile { path: path.to_path_buf(), line, message }
}

fn parse(text: &str, path: &Path) -> Result<DumpSnapshot> {
    let lines: Vec<&str> = text.lines().collect();
    let item = |name: &str| lines.iter().position(|l| l.trim_start().starts_with(&format!("ITEM: {name}")));
    let value_after = |at: Option<usize>, what: &str| -> Result<u64> {
        let at = at.ok_or_else(|| err(path, 0, format!("no `ITEM: {what}` line")))?;
        let l = lines.get(at + 1).ok_or_else(|| err(path, at + 1, format!("nothing after `ITEM: {what}`")))?;
        l.trim()
            .parse::<u64>()
            .map_err(|_| err(path, at + 2, format!("{what}: expected a whole number, got `{}`", l.trim())))
    };
    let timestep = value_after(item("TIMESTEP"), "TIMESTEP")?;
    let count = value_after(item("NUMBER OF ATOMS"), "NUMBER OF ATOMS")?;
    let at = item("ATOMS").ok_or_else(|| err(path, 0, "no `ITEM: ATOMS` line".into()))?;
    let header: Vec<&str> = lines[at].trim_start()["ITEM: ATOMS".len()..].split_whitespace().collect();
    let col = |names: &[&str]| names.iter().find_map(|n| header.iter().position(|h| h == n));
    let need = |names: &[&str]| {
        col(names).ok_or_else(|| {
            err(path, at + 1, format!("no `{}` column (the columns are: {})", names.join("` or `"), header.join(" ")))
        })
    };
    let id = need(&["id"])?;
    let kind = need(&["type"])?;
    let pos = [need(&["x", "xu", "xs"])?, need(&["y", "yu", "ys"])?, need(&["z", "zu", "zs"])?];
    let scaled = header[pos[0]] == "xs";
    let (size, is_diameter) = match (col(&["radius"]), col(&["diameter"])) {
        (Some(r), _) => (r, false),
        (None, Some(d)) => (d, true),
        (None, None) => return Err(need(&["radius", "diameter"]).unwrap_err()),
    };
    let vel = [col(&["vx"]), col(&["vy"]), col(&["vz"])];
    let omega = [col(&["omegax"]), col(&["omegay"]), col(&["omegaz"])];
    // Box bounds, for scaled coordinates: the three lines after `ITEM: BOX BOUNDS`.
    let bounds = if scaled {
        let b = item("BOX BOUNDS").ok_or_else(|| err(path, 0, "scaled positions but no `ITEM: BOX BOUNDS`".into()))?;
        let mut lo_hi = [(0.0, 1.0); 3];
        for (a, lh) in lo_hi.iter_mut().enumerate() {
            let l = lines.get(b + 1 + a).ok_or_else(|| err(path, b + 2 + a, "box bounds cut short".into()))?;
            let v: Vec<f64> = l.split_whitespace().take(2).filter_map(|x| x.parse().ok()).collect();
            if v.len() < 2 {
                return Err(err(path, b + 2 + a, format!("box bounds: expected two numbers, got `{l}`")));
            }
            *lh = (v[0], v[1]);
        }
        Some(lo_hi)
    } else {
        None
    };
    let mut atoms = Vec::with_capacity(count.min(1 << 24) as usize);
    for (k, line) in lines.iter().enumerate().skip(at + 1) {
        if line.trim_start().starts_with("ITEM:") {
            break; // the next snapshot
        }
        if line.trim().is_empty() {
            continue;
        }
        let f: Vec<&str> = line.split_whitespace().collect();
        if f.len() < header.len() {
            return Err(err(path, k + 1, format!("{} fields, the header names {}", f.len(), header.len())));
        }
        let num = |c: usize| -> Result<f64> {
            let v: f64 =
                f[c].parse().map_err(|_| err(path, k + 1, format!("`{}`: `{}` is not a number", header[c], f[c])))?;
            if v.is_finite() { Ok(v) } else { Err(err(path, k + 1, format!("`{}` = {v} is not finite", header[c]))) }
        };
        let whole = |c: usize| -> Result<u64> {
            f[c].parse().map_err(|_| err(path, k + 1, format!("`{}`: `{}` is not a whole number", header[c], f[c])))
        };
        let mut x = vec3(num(pos[0])?, num(pos[1])?, num(pos[2])?);
        if let Some(b) = bounds {
            x = vec3(
                b[0].0 + x.x * (b[0].1 - b[0].0),
                b[1].0 + x.y * (b[1].1 - b[1].0),
                b[2].0 + x.z * (b[2].1 - b[2].0),
            );
        }
        let mut r = num(size)?;
        if is_diameter {
            r *= 0.5;
        }
        if r <= 0.0 {
            return Err(err(path, k + 1, format!("radius {r}: must be > 0")));
        }
        let three = |c: [Option<usize>; 3]| -> Result<Vec3> {
            let mut v = Vec3::zeros();
            for (a, c) in c.iter().enumerate() {
                if let Some(c) = *c {
                    v[a] = num(c)?;
                }
            }
            Ok(v)
        };
        let t = whole(kind)?;
        let species = u16::try_from(t.saturating_sub(1))
            .ok()
            .filter(|&s| t >= 1 && s < u16::MAX)
            .ok_or_else(|| err(path, k + 1, format!("type {t}: expected 1 to 65535")))?;
        let init = ParticleInit::at_rest(x, r)
            .with_species(species)
            .with_velocity(three(vel)?)
            .with_angular_velocity(three(omega)?);
        atoms.push((k + 1, DumpAtom { id: whole(id)?, kind: t as u32, init }));
    }
    if atoms.len() as u64 != count {
        return Err(err(path, at + 1, format!("{} atoms listed, the header says {count}", atoms.len())));
    }
    atoms.sort_by_key(|(_, a)| a.id);
    if let Some(w) = atoms.windows(2).find(|w| w[0].1.id == w[1].1.id) {
        return Err(err(path, w[1].0, format!("atom id {} appears twice", w[1].1.id)));
    }
    Ok(DumpSnapshot { timestep, atoms: atoms.into_iter().map(|(_, a)| a).collect() })
}
