//! Reading a scene: TOML text to [`Scene`], every error an [`Error::SceneFile`] that names
//! the full key path, and the keys that the chosen models would leave unread refused.

use std::path::{Path, PathBuf};

use super::{Scene, key_err};
use crate::error::{Error, Result};

/// The full key path of the TOML construct at byte `offset` of `text`: the last table
/// header before it, then the keys of the line (inline tables included) up to `offset`.
/// `line N` when no key can be identified.
pub(crate) fn key_path_at(text: &str, offset: usize) -> String {
    let offset = offset.min(text.len());
    let offset = (0..=offset).rev().find(|&i| text.is_char_boundary(i)).unwrap_or(0);
    let line_start = text[..offset].rfind('\n').map_or(0, |i| i + 1);
    let line_no = text[..line_start].matches('\n').count() + 1;
    // A key path of bare-key characters, or nothing (then the caller falls back).
    let clean = |k: &str| -> String {
        let parts: Vec<&str> = k.split('.').map(|p| p.trim().trim_matches(|c| c == '"' || c == '\'')).collect();
        let bare = |p: &&str| !p.is_empty() && p.chars().all(|c| c.is_alphanumeric() || c == '_' || c == '-');
        if parts.iter().all(bare) { parts.join(".") } else { String::new() }
    };
    // The table: the last header at or before this line.
    let mut header = String::new();
    for l in text[..line_start].lines().chain(text[line_start..].lines().take(1)) {
        let t = l.trim_start();
        if t.starts_with('[') {
            let name = t.trim_start_matches('[');
            let name = name.split(']').next().unwrap_or(name).split('#').next().unwrap_or("");
            header = clean(name);
        }
    }
    let line = &text[line_start..];
    let line = &line[..line.find('\n').unwrap_or(line.len())];
    if line.trim_start().starts_with('[') {
        return if header.is_empty() { format!("line {line_no}") } else { header };
    }
    // Keys on this line up to the offset: `a = { b = 1, c = "x" }` at "x" gives a.c.
    let upto = &line[..(offset - line_start).min(line.len())];
    let (mut stack, mut current, mut token) = (Vec::<String>::new(), None::<String>, String::new());
    let mut quote = None;
    for c in upto.chars() {
        match (quote, c) {
            (Some(q), c) if c == q => quote = None,
            (Some(_), c) if current.is_none() => token.push(c),
            (Some(_), _) => {}
            (None, '"' | '\'') => quote = Some(c),
            (None, '=') if current.is_none() => current = Some(clean(&std::mem::take(&mut token))),
            (None, '{') => {
                stack.extend(current.take());
                token.clear();
            }
            (None, '}') => {
                stack.pop();
                current = None;
                token.clear();
            }
            (None, ',') => {
                current = None;
                token.clear();
            }
            (None, c) if current.is_none() => token.push(c),
            _ => {}
        }
    }
    // A span that starts at a key (an unknown field) has the key after the offset.
    if current.is_none() {
        let rest = &line[upto.len()..];
        let key = rest.split(['=', ',', '}']).next().unwrap_or("");
        token.push_str(key);
        let t = clean(&token);
        current = (!t.is_empty()).then_some(t);
    }
    let parts: Vec<String> = std::iter::once(header).chain(stack).chain(current).filter(|p| !p.is_empty()).collect();
    if parts.is_empty() { format!("line {line_no}") } else { parts.join(".") }
}

/// Keys that the scene's choices would leave unread: refused, naming the key and the choice.
fn unread_keys(scene: &Scene, table: &toml::Table) -> Result<()> {
    let sub = |name: &str| table.get(name).and_then(|t| t.as_table());
    // With species, the one-species keys of [particles] would be silently unused.
    if !scene.species.is_empty()
        && let Some(p) = sub("particles")
    {
        for key in ["diameter_min_m", "diameter_max_m", "density_kg_m3"] {
            if p.contains_key(key) {
                return Err(key_err(
                    &format!("particles.{key}"),
                    "is given with [[species]], where each species has its own: move it into the species".into(),
                ));
            }
        }
    }
    let Some(c) = sub("contact") else { return Ok(()) };
    let refuse = |key: &str, why: String| -> Result<()> {
        if c.contains_key(key) { Err(key_err(&format!("contact.{key}"), why)) } else { Ok(()) }
    };
    if scene.contact.normal != "linear" {
        for key in
            ["kn_n_per_m", "kt_n_per_m", "damping_ratio_normal", "damping_ratio_tangential", "friction", "coulomb_cap"]
        {
            let why = format!(
                "is read by contact.normal = \"linear\" only; \"{}\" takes its parameters from [[materials]] (and [[pairs]])",
                scene.contact.normal
            );
            refuse(key, why)?;
        }
    }
    let rolling = scene.contact.rolling.as_str();
    let unread =
        |models: &[&str]| format!("is not read by contact.rolling = \"{rolling}\" (only by {})", models.join(", "));
    if rolling == "none" {
        refuse("rolling_friction", unread(&["cdt", "epsd", "epsd2", "epsd3"]))?;
    }
    if !matches!(rolling, "epsd" | "epsd3") {
        refuse("rolling_damping_ratio", unread(&["epsd", "epsd3"]))?;
    }
    if rolling != "epsd3" {
        refuse("rolling_stiffness_coefficient", unread(&["epsd3"]))?;
    }
    let cohesion = scene.contact.cohesion.as_str();
    let unread = |model: &str| format!("is not read by contact.cohesion = \"{cohesion}\" (only by \"{model}\")");
    if cohesion != "sjkr" {
        refuse("cohesion_energy_density_j_m3", unread("sjkr"))?;
    }
    if cohesion != "liquid-bridge" {
        for key in ["liquid_bridge_volume_m3", "surface_tension_n_m", "contact_angle_rad"] {
            refuse(key, unread("liquid-bridge"))?;
        }
    }
    Ok(())
}

impl Scene {
    /// Parses and checks a scene from TOML text.
    pub fn from_toml(text: &str) -> Result<Scene> {
        let scene: Scene = toml::from_str(text).map_err(|e| {
            let span = e.span().unwrap_or(0..0);
            let key = key_path_at(text, span.start);
            let line_start = text[..span.start.min(text.len())].rfind('\n').map_or(0, |i| i + 1);
            let line = text[..line_start].matches('\n').count() + 1;
            let column = text[line_start..span.start.min(text.len()).max(line_start)].chars().count() + 1;
            key_err(&key, format!("{} (line {line}, column {column})", e.message().trim()))
        })?;
        scene.validate()?;
        if let Ok(table) = text.parse::<toml::Table>() {
            unread_keys(&scene, &table)?;
        }
        Ok(scene)
    }

    /// Reads a scene file. An unreadable file is [`Error::Io`]; every other error is
    /// [`Error::SceneFile`] naming the file.
    pub fn from_file(path: impl AsRef<Path>) -> Result<Scene> {
        let path = path.as_ref();
        let bytes = std::fs::read(path).map_err(|e| Error::io(path, e))?;
        let with_file = |e: Error| match e {
            Error::SceneFile { key, reason, .. } => Error::SceneFile { file: Some(PathBuf::from(path)), key, reason },
            e => e,
        };
        let text = std::str::from_utf8(&bytes).map_err(|e| {
            let line = 1 + bytes[..e.valid_up_to()].iter().filter(|&&b| b == b'\n').count();
            with_file(key_err(
                &format!("line {line}"),
                format!("not UTF-8 text (invalid byte at offset {})", e.valid_up_to()),
            ))
        })?;
        Self::from_toml(text).map_err(with_file)
    }
}
