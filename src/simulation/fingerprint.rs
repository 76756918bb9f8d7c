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
    /// skin, overlap guard and particle count, as text.
    pub(super) fn fingerprint(&self) -> String {
        format!(
            "drumdem scene: {:?}; law {:?}; wall law {:?}; integrator {}; dt {:?}; gravity {:?}; skin {:?}; max overlap {:?}; {} particles",
            self.model.geometry,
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

/// Compares the scene a checkpoint was written for with this simulation's (they differ as
/// text). A plain restore (`continuing` false) refuses, naming the first field that
/// differs; a continuation refuses only what cannot carry over. Returns the checkpoint's
/// time step, s.
pub(super) fn compare_scenes(written: &str, ours: &str, continuing: bool) -> Result<f64> {
    let shorten = |s: &str| {
        if s.chars().count() > 200 { format!("{}…", s.chars().take(200).collect::<String>()) } else { s.to_string() }
    };
    let (Some(theirs), Some(mine)) = (scene_fields(written), scene_fields(ours)) else {
        return Err(Error::CheckpointMismatch {
            field: "scene",
            checkpoint: shorten(written),
            current: shorten(ours),
            carries_over: false,
        });
    };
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
            return Err(Error::CheckpointMismatch {
                field,
                checkpoint: a.to_string(),
                current: b.to_string(),
                carries_over: carries_over && !continuing,
            });
        }
    }
    let dt = theirs.iter().find(|(f, _)| *f == "dt").and_then(|(_, v)| v.parse::<f64>().ok());
    match dt {
        Some(dt) if dt.is_finite() && dt > 0.0 => Ok(dt),
        _ => Err(Error::CheckpointMismatch {
            field: "dt",
            checkpoint: theirs[4].1.to_string(),
            current: mine[4].1.to_string(),
            carries_over: false,
        }),
    }
}
