//! Issue 36, item 6: every example answers `--help` (exit status 0) with its usage and one
//! line per flag it accepts, and each flag that takes a value states its default.

use std::path::{Path, PathBuf};

/// The examples built beside this test (cargo builds them for `cargo test`).
fn examples_dir() -> PathBuf {
    let exe = std::env::current_exe().unwrap();
    exe.parent().and_then(Path::parent).unwrap().join("examples")
}

/// The flags an example's source matches on (`"--name" =>`).
fn flags_in_source(src: &str) -> Vec<String> {
    let mut out = Vec::new();
    for (k, _) in src.match_indices("\"--") {
        let rest = &src[k + 1..];
        let end = rest.find('"').unwrap();
        let flag = &rest[..end];
        let after = rest[end + 1..].trim_start();
        if (after.starts_with("=>") || after.starts_with('|'))
            && flag.bytes().skip(2).all(|b| b.is_ascii_lowercase() || b == b'-')
        {
            out.push(flag.to_string());
        }
    }
    out.sort();
    out.dedup();
    out.retain(|f| f != "--help");
    out
}

#[test]
fn every_example_lists_its_flags_with_defaults_on_help() {
    let dir = examples_dir();
    let mut checked = 0;
    for entry in std::fs::read_dir("examples").unwrap() {
        let path = entry.unwrap().path();
        if path.extension().and_then(|e| e.to_str()) != Some("rs") {
            continue;
        }
        let name = path.file_stem().unwrap().to_str().unwrap().to_string();
        let exe = dir.join(format!("{name}{}", std::env::consts::EXE_SUFFIX));
        if (name == "mpi_halo" || name == "gpu_bench") && !exe.exists() {
            println!("{name}: not built (feature mpi or gpu)");
            continue;
        }
        assert!(exe.exists(), "{} is built with the tests", exe.display());
        let out = std::process::Command::new(&exe).arg("--help").output().unwrap();
        let text = String::from_utf8_lossy(&out.stdout).into_owned();
        assert_eq!(out.status.code(), Some(0), "{name} --help: {}", String::from_utf8_lossy(&out.stderr));
        assert!(text.contains("usage:"), "{name}: {text}");
        let src = std::fs::read_to_string(&path).unwrap();
        for flag in flags_in_source(&src) {
            let line = text.lines().find(|l| l.trim_start().starts_with(&format!("{flag} ")) || l.trim() == flag);
            let line = line.unwrap_or_else(|| panic!("{name} --help does not list {flag}:\n{text}"));
            // A flag with a value (an upper-case placeholder or a choice) names its default.
            let value = line.split_whitespace().nth(1).unwrap_or("");
            let takes_value = value.chars().next().is_some_and(|c| c.is_ascii_uppercase()) || value.contains('|');
            if takes_value {
                assert!(line.contains("default"), "{name}: {flag} takes a value but states no default: {line}");
            }
        }
        checked += 1;
        println!("{name}: --help lists {} flags", flags_in_source(&src).len());
    }
    assert!(checked >= 9, "{checked} examples checked");
}
