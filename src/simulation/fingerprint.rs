//! The scene fingerprint a checkpoint carries: the text of the settings it must match, its
//! fields, and the comparison that names each setting that differs (or that may carry over
//! under `restore_state_from`).

use super::Simulation;
use crate::contact::ContactLaw;
use crate::error::{Error, Result};
use crate::geometry::Geometry;
use crate::integrator::Integrator;

impl<L: ContactLaw, G: Geometry, I: Integrator> Simulation<L, G, I> {
    /// The scene a checkpoint belongs to: geometry, laws, integrator, time step, gravity,
    /// skin, overlap guard and particle count, as text. The geometry is written at the speed
    /// it was built with: a speed change since is state, stored beside the shell angle.
    pub(super) fn fingerprint(&self) -> String {
        let built;
        let geometry = if self.model.geometry.angular_velocity() == self.built_speed {
            &self.model.geometry
        } else {
            let mut g = self.model.geometry.clone();
            // It turned at `built_speed` when built, so it takes that speed back.
            let _ = g.set_angular_velocity(self.built_speed);
            built = g;
            &built
        };
        format!(
            "drumdem scene: {:?}; law {:?}; wall law {:?}; integrator {}; dt {:?}; gravity {:?}; skin {:?}; max overlap {:?}; {} particles",
            geometry,
            self.model.law,
            self.model.wall_law,
            self.integrator.name(),
            self.dt,
            [self.model.gravity.x, self.model.gravity.y, self.model.gravity.z],
            self.contacts.neighbours.skin(),
            self.model.max_overlap_fraction,
            self.particles.len()
        )
    }
}

/// The fields of a scene fingerprint (see `Simulation::fingerprint`), in order; `None` when
/// the text is not in that form.
pub(super) fn scene_fields(fp: &str) -> Option<Vec<(&'static str, &str)>> {
    let mut rest = fp.strip_prefix("drumdem scene: ")?;
    let mut out = Vec::with_capacity(9);
    let mut name = "geometry";
    for (sep, next) in [
        ("; law ", "law"),
        ("; wall law ", "wall law"),
        ("; integrator ", "integrator"),
        ("; dt ", "dt"),
        ("; gravity ", "gravity"),
        ("; skin ", "skin"),
        ("; max overlap ", "max overlap"),
    ] {
        let (value, tail) = rest.split_once(sep)?;
        out.push((name, value));
        (name, rest) = (next, tail);
    }
    let (value, count) = rest.rsplit_once("; ")?;
    out.push((name, value));
    out.push(("particle count", count.strip_suffix(" particles")?));
    Some(out)
}

/// A value's shape with every number replaced by `#`: two geometries of the same kind
/// differ only in their numbers.
fn kind_of(value: &str) -> String {
    let mut out = String::with_capacity(value.len());
    let mut in_number = false;
    let mut prev = ' ';
    for ch in value.chars() {
        let starts = ch.is_ascii_digit() || ((ch == '-' || ch == '.') && !prev.is_alphanumeric());
        let continues = in_number && (ch.is_ascii_digit() || matches!(ch, '.' | 'e' | 'E' | '+' | '-'));
        if starts || continues {
            if !in_number {
                out.push('#');
            }
            in_number = true;
        } else {
            in_number = false;
            out.push(ch);
        }
        prev = ch;
    }
    out
}

/// The leaves of a value written by `{:?}` (`Drum { radius: 0.05, ends: Periodic }`), as
/// (path, value): `("radius", "0.05")`, `("ends", "Periodic")`; positional entries by index
/// (`gravity.1`). Quoted text is one value (a wall's name may hold commas).
fn leaves(value: &str) -> Vec<(String, String)> {
    let mut out = Vec::new();
    let mut path: Vec<String> = Vec::new();
    let mut index: Vec<usize> = vec![0];
    let mut cur = String::new();
    let mut quoted = false;
    fn flush(cur: &mut String, path: &[String], index: &mut [usize], out: &mut Vec<(String, String)>) {
        let t = cur.trim();
        if !t.is_empty() {
            let at = index.last_mut().expect("one level at least");
            let (k, v) = match t.split_once(": ") {
                Some((k, v)) => (k.trim().to_string(), v.trim().to_string()),
                None => (at.to_string(), t.to_string()),
            };
            *at += 1;
            let mut full = path.join(".");
            if !full.is_empty() {
                full.push('.');
            }
            full.push_str(&k);
            out.push((full, v));
        }
        cur.clear();
    }
    for ch in value.chars() {
        if quoted {
            cur.push(ch);
            quoted = ch != '"';
            continue;
        }
        match ch {
            '"' => {
                quoted = true;
                cur.push(ch);
            }
            '{' | '[' | '(' => {
                let t = cur.trim().to_string();
                cur.clear();
                let at = index.last_mut().expect("one level at least");
                let name = match t.split_once(':') {
                    Some((k, _)) => k.trim().to_string(),
                    None if path.is_empty() => String::new(),
                    None => at.to_string(),
                };
                *at += 1;
                path.push(name);
                index.push(0);
            }
            '}' | ']' | ')' => {
                flush(&mut cur, &path, &mut index, &mut out);
                path.pop();
                if index.len() > 1 {
                    index.pop();
                }
            }
            ',' => flush(&mut cur, &path, &mut index, &mut out),
            _ => cur.push(ch),
        }
    }
    flush(&mut cur, &path, &mut index, &mut out);
    for (k, _) in &mut out {
        *k = k.trim_start_matches('.').to_string();
    }
    out
}

/// `s` cut to its first `max` characters, with an ellipsis where it was longer.
fn shorten(s: &str, max: usize) -> String {
    if s.chars().count() > max { format!("{}…", s.chars().take(max).collect::<String>()) } else { s.to_string() }
}

/// A value for a message: a number with 6 significant digits where it carries more.
fn shown(v: &str) -> String {
    match v.parse::<f64>() {
        Ok(x) => crate::error::readable(x),
        Err(_) => v.to_string(),
    }
}

/// One line per setting that differs between `a` (the checkpoint's) and `b` (this
/// simulation's) value of `field`: each differing leaf with both values where the two have
/// the same shape, else the two values whole (shortened).
fn differences(field: &str, a: &str, b: &str) -> Vec<String> {
    let shorten = |s: &str| shorten(s, 160);
    let (la, lb) = (leaves(a), leaves(b));
    if la.len() == lb.len() && la.len() > 1 && la.iter().zip(&lb).all(|(x, y)| x.0 == y.0) {
        la.iter()
            .zip(&lb)
            .filter(|(x, y)| x.1 != y.1)
            .map(|(x, y)| format!("{field} {}: {} in the checkpoint, {} here", x.0, shown(&x.1), shown(&y.1)))
            .collect()
    } else {
        vec![format!("{field}: {} in the checkpoint, {} here", shorten(&shown(a)), shorten(&shown(b)))]
    }
}

/// Compares the scene a checkpoint was written for with this simulation's (they differ as
/// text). A plain restore (`continuing` false) refuses, naming the first field that
/// differs; a continuation refuses only what cannot carry over. Returns the checkpoint's
/// time step, s.
pub(super) fn compare_scenes(written: &str, ours: &str, continuing: bool) -> Result<f64> {
    let shorten = |s: &str| shorten(s, 200);
    let (Some(theirs), Some(mine)) = (scene_fields(written), scene_fields(ours)) else {
        return Err(Error::CheckpointMismatch {
            field: "scene",
            checkpoint: shorten(written),
            current: shorten(ours),
            carries_over: false,
            differences: vec![format!("scene: {} in the checkpoint, {} here", shorten(written), shorten(ours))],
        });
    };
    // Every field that refuses, each differing setting on a line of its own; the error's
    // `field`, `checkpoint` and `current` are the first one's.
    let mut first: Option<(&'static str, &str, &str, bool)> = None;
    let mut lines = Vec::new();
    let mut all_carry = true;
    for ((field, a), (_, b)) in theirs.iter().zip(&mine) {
        if a == b {
            continue;
        }
        let carries_over = match *field {
            "particle count" | "integrator" | "skin" => false,
            "geometry" => kind_of(a) == kind_of(b),
            _ => true,
        };
        if !continuing || !carries_over {
            first.get_or_insert((field, a, b, carries_over));
            all_carry &= carries_over;
            lines.extend(differences(field, a, b));
        }
    }
    if let Some((field, a, b, _)) = first {
        return Err(Error::CheckpointMismatch {
            field,
            checkpoint: a.to_string(),
            current: b.to_string(),
            carries_over: all_carry && !continuing,
            differences: lines,
        });
    }
    let dt = theirs.iter().find(|(f, _)| *f == "dt").and_then(|(_, v)| v.parse::<f64>().ok());
    match dt {
        Some(dt) if dt.is_finite() && dt > 0.0 => Ok(dt),
        _ => Err(Error::CheckpointMismatch {
            field: "dt",
            checkpoint: theirs[4].1.to_string(),
            current: mine[4].1.to_string(),
            carries_over: false,
            differences: vec![format!("dt: {} in the checkpoint (not a time step), {} here", theirs[4].1, mine[4].1)],
        }),
    }
}
