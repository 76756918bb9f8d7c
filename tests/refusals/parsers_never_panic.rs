//! Bounded, deterministic fuzzing of the three parsers of user data: scene TOML, LAMMPS /
//! LIGGGHTS data files and checkpoints. Each input must give a typed `Err` or a valid `Ok`,
//! never a panic. A few thousand inputs each, fixed seeds.

use super::framing::frame;
use std::panic::{AssertUnwindSafe, catch_unwind};

use drumdem::io::parse_lammps_data;
use drumdem::prelude::*;
use drumdem::scene::Scene;

/// xorshift64*: small, deterministic, good enough to pick mutations.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_f491_4f6c_dd1d)
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }
    fn pick<'a, T>(&mut self, v: &'a [T]) -> &'a T {
        &v[self.below(v.len())]
    }
}

const TOKENS: &[&str] = &[
    "0",
    "-1",
    "1e308",
    "-1e308",
    "1e400",
    "nan",
    "inf",
    "-inf",
    "+inf",
    "1e-320",
    "-0.0",
    "18446744073709551616",
    "9223372036854775807",
    "4294967296",
    "1e15",
    "\"x\"",
    "true",
    "[",
    "]",
    "[[",
    "{",
    "}",
    "=",
    ",",
    "#",
    "\n",
    " ",
    ".",
    "\"",
    "'",
    "\\",
    "é",
    "\u{0}",
    "Atoms",
    "Velocities",
    "atoms",
    "3 atoms",
    "1e-5",
    "2500",
];

/// One text mutation: replace a byte range by a token, insert a token, delete a range, or
/// duplicate a line.
fn mutate_text(rng: &mut Rng, text: &str) -> String {
    let mut s = text.to_string();
    for _ in 0..1 + rng.below(3) {
        let bounds: Vec<usize> = (0..=s.len()).filter(|&i| s.is_char_boundary(i)).collect();
        let a = *rng.pick(&bounds);
        let b = bounds[(bounds.iter().position(|&x| x == a).unwrap() + rng.below(8)).min(bounds.len() - 1)];
        let tok = *rng.pick(TOKENS);
        match rng.below(4) {
            0 => s.replace_range(a..b, tok),
            1 => s.insert_str(a, tok),
            2 => s.replace_range(a..b, ""),
            _ => {
                let lines: Vec<&str> = s.lines().collect();
                if !lines.is_empty() {
                    let l = lines[rng.below(lines.len())].to_string();
                    s.insert_str(a, &format!("\n{l}\n"));
                }
            }
        }
    }
    s
}

#[test]
fn scene_toml_never_panics() {
    let base = include_str!("../../examples/table1.toml");
    let seeds = [
        base,
        "[drum]\nradius_m = 0.02\nlength_m = 0.02\nends = \"capped\"\n[particles]\ncount = 50\n",
        "drum = { radius_m = 0.05, speed_rpm = 5 }\nparticles.count = 10\n",
        "",
    ];
    let mut rng = Rng(0x5ce_e5ce_e5ce);
    let (mut ok, mut err) = (0, 0);
    for i in 0..3000 {
        let text = mutate_text(&mut rng, seeds[i % seeds.len()]);
        let r = catch_unwind(|| Scene::from_toml(&text));
        match r {
            Err(_) => panic!("Scene::from_toml panicked on {text:?}"),
            Ok(Ok(s)) => {
                // A valid result is a scene that passes its own checks.
                s.validate().unwrap_or_else(|e| panic!("accepted but invalid: {e}: {text:?}"));
                ok += 1;
            }
            Ok(Err(e)) => {
                assert!(matches!(e, Error::SceneFile { .. }), "{e:?}");
                if let Error::SceneFile { key, .. } = &e {
                    assert!(!key.is_empty() && key != "?" && key != "]", "{key:?} for {text:?}");
                }
                err += 1;
            }
        }
    }
    println!("scene: {ok} accepted, {err} refused");
    assert!(ok > 100 && err > 100, "the mutations reach both outcomes: {ok} / {err}");
}

#[test]
fn data_files_never_panic() {
    let base = "LIGGGHTS data\n\n3 atoms\n1 atom types\n\n-0.05 0.05 xlo xhi\n\nAtoms # granular\n\n\
                1 1 3e-3 2500 0.01 0.0 0.02\n2 1 2.9e-3 2500 -0.01 0.0 0.03\n3 1 3.1e-3 2500 0.0 0.01 0.04\n\n\
                Velocities\n\n1 0.1 0 0 0 0 0\n2 0 0.2 0 0 0 1\n3 0 0 0.3 0 0 0\n";
    let mut rng = Rng(0xda7a_f11e);
    let (mut ok, mut err) = (0, 0);
    for _ in 0..3000 {
        let text = mutate_text(&mut rng, base);
        match catch_unwind(|| parse_lammps_data(&text)) {
            Err(_) => panic!("parse_lammps_data panicked on {text:?}"),
            Ok(Ok(atoms)) => {
                for a in &atoms {
                    let p = &a.init;
                    assert!(p.radius.is_finite() && p.radius > 0.0, "radius {} from {text:?}", p.radius);
                    assert!(a.density.is_finite() && a.density > 0.0, "density {} from {text:?}", a.density);
                    for v in [p.position, p.velocity, p.angular_velocity] {
                        assert!(v.iter().all(|c| c.is_finite()), "{v:?} from {text:?}");
                    }
                }
                assert!(atoms.windows(2).all(|w| w[0].id < w[1].id), "sorted, unique ids");
                ok += 1;
            }
            Ok(Err(e)) => {
                assert!(matches!(e, Error::DataFile { .. }), "{e:?}");
                assert!(e.to_string().starts_with("<text>: "), "{e}");
                err += 1;
            }
        }
    }
    println!("data: {ok} accepted, {err} refused");
    assert!(ok > 100 && err > 100, "the mutations reach both outcomes: {ok} / {err}");
}

fn scene() -> Simulation<LinearSpringDashpot, Drum<Periodic>> {
    SimulationBuilder::new()
        .geometry(Drum::periodic(0.02, 0.02, rpm(10.0)))
        .fill(Fill::lattice(40))
        .seed(11)
        .threads(1)
        .build()
        .unwrap()
}

/// What a restore that returned `Ok` should never have accepted.
fn invalid_state(sim: &Simulation<LinearSpringDashpot, Drum<Periodic>>) -> Option<String> {
    let p = sim.particles();
    let mut ids = p.ids().to_vec();
    ids.sort_unstable();
    if ids.windows(2).any(|w| w[0] == w[1]) {
        return Some("duplicate ids".into());
    }
    if !p.radii().iter().all(|r| r.is_finite() && *r > 0.0) {
        return Some("radius not finite and > 0".into());
    }
    if !p.masses().iter().all(|m| m.is_finite() && *m > 0.0) {
        return Some("mass not finite and > 0".into());
    }
    for (what, v) in
        [("position", p.positions()), ("velocity", p.velocities()), ("angular velocity", p.angular_velocities())]
    {
        if !v.iter().all(|x| x.iter().all(|c| c.is_finite())) {
            return Some(format!("non-finite {what}"));
        }
    }
    if !sim.time().is_finite() {
        return Some("non-finite time".into());
    }
    None
}

#[test]
fn checkpoints_never_panic() {
    let mut source = scene();
    source.run_steps(60).unwrap();
    let pristine = source.checkpoint_bytes();
    let payload = &pristine[20..pristine.len() - 8];
    // Mutations after the scene fingerprint reach the value parsing.
    let fp_len = u64::from_le_bytes(payload[..8].try_into().unwrap()) as usize;
    let body = 8 + fp_len;
    let specials: [u64; 10] = [
        f64::NAN.to_bits(),
        f64::INFINITY.to_bits(),
        (-1.0f64).to_bits(),
        0,
        u64::MAX,
        1 << 40,
        (1e300f64).to_bits(),
        (-0.0f64).to_bits(),
        1,
        (f64::MIN_POSITIVE / 2.0).to_bits(),
    ];
    let mut target = scene();
    let mut rng = Rng(0xc4ec_6b01);
    let (mut ok, mut err) = (0, 0);
    let mut accepted_invalid: Vec<String> = Vec::new();
    let mut panicked_later: Vec<String> = Vec::new();
    for i in 0..3000 {
        let mut m = payload.to_vec();
        let at = body + rng.below(m.len() - body);
        let what = match rng.below(5) {
            0 => {
                m[at] ^= 1 << rng.below(8);
                format!("bit flip at {at}")
            }
            1 | 2 => {
                // An aligned 8-byte word (most fields are f64 or u64) set to a special value.
                let w = body + ((at - body) / 8) * 8;
                let v = *rng.pick(&specials);
                let end = (w + 8).min(m.len());
                m[w..end].copy_from_slice(&v.to_le_bytes()[..end - w]);
                format!("word at {w} = {v:#x}")
            }
            3 => {
                m.truncate(at);
                format!("truncated at {at}")
            }
            _ => {
                let n = 1 + rng.below(16);
                m.splice(at..at, (0..n).map(|_| rng.next() as u8));
                format!("{n} bytes inserted at {at}")
            }
        };
        let file = frame(&pristine, &m);
        match catch_unwind(AssertUnwindSafe(|| target.restore_bytes(&file))) {
            Err(_) => panic!("input {i} ({what}): restore_bytes panicked"),
            Ok(Err(e)) => {
                assert!(
                    matches!(
                        e,
                        Error::Checkpoint { .. } | Error::CheckpointValue { .. } | Error::CheckpointMismatch { .. }
                    ),
                    "input {i} ({what}): {e:?}"
                );
                err += 1;
            }
            Ok(Ok(())) => {
                ok += 1;
                if let Some(problem) = invalid_state(&target) {
                    accepted_invalid.push(format!("input {i} ({what}): {problem}"));
                }
                // A state that was accepted must also step without a panic (an `Err` is fine).
                if catch_unwind(AssertUnwindSafe(|| target.run_steps(2))).is_err() {
                    panicked_later.push(format!("input {i} ({what})"));
                }
                target.restore_bytes(&pristine).unwrap();
            }
        }
    }
    println!("checkpoint: {ok} accepted, {err} refused");
    let mut kinds = std::collections::BTreeMap::<&str, usize>::new();
    for a in &accepted_invalid {
        *kinds.entry(a.rsplit(": ").next().unwrap()).or_default() += 1;
    }
    println!("accepted although invalid: {} {kinds:?} (first: {:?})", accepted_invalid.len(), accepted_invalid.first());
    println!("panicked on the steps after: {} (first: {:?})", panicked_later.len(), panicked_later.first());
    assert!(err > 100 && ok > 10, "the mutations reach both outcomes: {ok} / {err}");
    // Every accepted restore is a valid state, and it steps without a panic (issue 18).
    assert!(accepted_invalid.is_empty(), "{accepted_invalid:#?}");
    assert!(panicked_later.is_empty(), "{panicked_later:#?}");
}
