//! The module floors of `docs/architecture.md`: each module of `src/` imports only modules on
//! lower floors, and nothing reaches a module's items through the crate root's re-exports.
//!
//! The floor table is read from the document itself (the table under "## Floors"), so the
//! check and the documentation cannot drift apart. A module's own submodules, comments and
//! `#[cfg(test)]` code (a module's `tests.rs`, or whatever follows `#[cfg(test)]` in a file)
//! are not counted: tests may reach across floors.

use std::collections::BTreeMap;
use std::fs;
use std::path::{Path, PathBuf};

/// Module name → floor, from the "## Floors" table of `docs/architecture.md`: rows
/// `| N | `a`, `b` | ... |`.
fn floors() -> BTreeMap<String, usize> {
    let doc = fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("docs/architecture.md"))
        .expect("docs/architecture.md");
    let section = doc.split("\n## Floors").nth(1).expect("docs/architecture.md has a '## Floors' section");
    let section = section.split("\n## ").next().unwrap_or(section);
    let mut map = BTreeMap::new();
    for line in section.lines() {
        let cells: Vec<&str> = line.split('|').map(str::trim).collect();
        if cells.len() < 3 {
            continue;
        }
        let Ok(floor) = cells[1].parse::<usize>() else { continue };
        for m in cells[2].split(',') {
            let m = m.trim().trim_matches('`');
            if !m.is_empty() {
                assert!(map.insert(m.to_string(), floor).is_none(), "module {m} is on two floors");
            }
        }
    }
    assert!(map.len() > 10, "the floor table lists too few modules: {map:?}");
    map
}

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for e in fs::read_dir(dir).expect("src") {
        let p = e.expect("entry").path();
        if p.is_dir() {
            rust_files(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
}

/// The code of a file without comments, string literals and test code (each item that
/// follows a `#[cfg(test)]`: up to its `;`, or to the brace that closes it).
fn code(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    let mut skipping = false;
    let mut depth = 0i64;
    let mut opened = false;
    for line in text.lines() {
        if line.trim() == "#[cfg(test)]" {
            (skipping, depth, opened) = (true, 0, false);
            continue;
        }
        if skipping {
            for c in line.chars() {
                match c {
                    '{' => (depth, opened) = (depth + 1, true),
                    '}' => depth -= 1,
                    _ => {}
                }
            }
            if (opened && depth <= 0) || (!opened && line.trim_end().ends_with(';')) {
                skipping = false;
            }
            continue;
        }
        let mut s = String::new();
        let mut chars = line.chars().peekable();
        let mut in_str = false;
        while let Some(c) = chars.next() {
            if in_str {
                if c == '\\' {
                    chars.next();
                } else if c == '"' {
                    in_str = false;
                }
                continue;
            }
            if c == '"' {
                in_str = true;
                continue;
            }
            if c == '/' && chars.peek() == Some(&'/') {
                break;
            }
            s.push(c);
        }
        out.push_str(&s);
        out.push('\n');
    }
    out
}

/// The first path segments named after `crate::` (and after `super::` where `super` is the
/// crate root), expanding `crate::{a, b::c}` groups.
fn targets(code: &str, super_is_root: bool) -> Vec<String> {
    let mut found = Vec::new();
    let bytes = code.as_bytes();
    let mut heads = vec!["crate::"];
    if super_is_root {
        heads.push("super::");
    }
    for head in heads {
        let mut from = 0;
        while let Some(at) = code[from..].find(head) {
            let start = from + at;
            from = start + head.len();
            // `$crate::` (a macro's path) and `foo_crate::` are not the crate root of this file.
            if start > 0
                && (bytes[start - 1].is_ascii_alphanumeric() || bytes[start - 1] == b'_' || bytes[start - 1] == b'$')
            {
                continue;
            }
            let rest = &code[from..];
            if let Some(group) = rest.strip_prefix('{') {
                // Top-level names of the group, up to its closing brace.
                let mut depth = 0usize;
                let mut name = String::new();
                let mut expect_name = true;
                for c in group.chars() {
                    match c {
                        '{' => depth += 1,
                        '}' if depth == 0 => break,
                        '}' => depth -= 1,
                        ',' if depth == 0 => {
                            if !name.is_empty() {
                                found.push(std::mem::take(&mut name));
                            }
                            expect_name = true;
                        }
                        c if depth == 0 && expect_name && (c.is_alphanumeric() || c == '_') => name.push(c),
                        _ => {
                            if !name.is_empty() {
                                found.push(std::mem::take(&mut name));
                                expect_name = false;
                            }
                        }
                    }
                }
                if !name.is_empty() {
                    found.push(name);
                }
            } else {
                let name: String = rest.chars().take_while(|c| c.is_alphanumeric() || *c == '_').collect();
                if !name.is_empty() {
                    found.push(name);
                }
            }
        }
    }
    found
}

#[test]
fn every_module_imports_only_lower_floors() {
    let floors = floors();
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut files = Vec::new();
    rust_files(&src, &mut files);
    files.sort();
    let mut errors = Vec::new();
    let mut seen = BTreeMap::new();
    for path in &files {
        let rel = path.strip_prefix(&src).expect("under src");
        let parts: Vec<String> = rel.iter().map(|s| s.to_string_lossy().into_owned()).collect();
        if parts.len() == 1 && parts[0] == "lib.rs" {
            continue;
        }
        if parts.last().is_some_and(|f| f == "tests.rs") || parts.iter().any(|p| p == "tests") {
            continue;
        }
        let module = parts[0].trim_end_matches(".rs").to_string();
        let Some(&floor) = floors.get(&module) else {
            errors.push(format!("{}: module `{module}` is on no floor of docs/architecture.md", rel.display()));
            continue;
        };
        seen.insert(module.clone(), ());
        // `super` is the crate root in src/x.rs and src/x/mod.rs.
        let super_is_root = parts.len() == 1 || (parts.len() == 2 && parts[1] == "mod.rs");
        let text = fs::read_to_string(path).expect("read");
        for target in targets(&code(&text), super_is_root) {
            if target == module {
                continue;
            }
            match floors.get(&target) {
                Some(&f) if f < floor => {}
                Some(&f) => errors.push(format!(
                    "{}: `{module}` (floor {floor}) imports `{target}` (floor {f}): a module imports only lower floors",
                    rel.display()
                )),
                None => errors.push(format!(
                    "{}: `{module}` reaches `crate::{target}` through the crate root; name the module that defines it",
                    rel.display()
                )),
            }
        }
    }
    for m in floors.keys().filter(|m| !seen.contains_key(*m)) {
        errors.push(format!("docs/architecture.md lists `{m}`, which src/ does not have"));
    }
    assert!(errors.is_empty(), "{} floor violations:\n{}", errors.len(), errors.join("\n"));
}

#[test]
fn the_checker_sees_grouped_and_root_paths() {
    let t = code("#[cfg(test)]\nuse crate::x;\n#[cfg(test)]\nmod t {\n    use crate::y;\n}\nuse crate::z;\n");
    assert_eq!(targets(&t, false), ["z"]);
    let c = code(
        "use crate::{a::B, c, d::{e, f}};\n// crate::comment\nlet x = crate::g::h(\"crate::s\");\n$crate::m::n;\n",
    );
    assert_eq!(targets(&c, false), ["a", "c", "d", "g"]);
    assert_eq!(targets("use super::x::Y;", true), ["x"]);
    assert!(targets("use super::x::Y;", false).is_empty());
}
