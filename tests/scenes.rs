//! The shipped scene files (`examples/scenes/`) against the same scenes built in Rust: the
//! registry's dispatch, the stages (settle, rotate, change speed) and the checkpoint's
//! resume give the same bits as `SimulationBuilder` and the `Simulation` calls a Rust
//! program makes. And the contract of the file format: unknown model names are refused
//! naming the key and listing the registry's names, bad values name the key, value, unit
//! and range, unknown keys are refused, and every key the parser accepts is documented in
//! `docs/scene-reference.md`.

use std::path::PathBuf;

use drumdem::Error;
use drumdem::prelude::*;
use drumdem::scene::{INTEGRATORS, NORMAL_MODELS, ROLLING_MODELS, SHELLS, Scene, SceneRun, TANGENTIAL_MODELS};

fn shipped(name: &str) -> Scene {
    let path = format!("{}/examples/scenes/{name}.toml", env!("CARGO_MANIFEST_DIR"));
    Scene::from_file(&path).unwrap_or_else(|e| panic!("{path}: {e}"))
}

/// A fresh output directory, so that no checkpoint of an earlier run is resumed.
fn out_dir(tag: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("drumdem-scenes-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

/// The scene run for `steps` steps through `SceneRun` (stages, outputs), with its outputs in
/// a temporary directory.
fn scene_hash(mut scene: Scene, tag: &str, steps: u64) -> u64 {
    let dir = out_dir(tag);
    scene.output.dir = dir.display().to_string();
    scene.run.threads = 2;
    let dt = scene.run.dt_s;
    let mut run = SceneRun::new(&scene).unwrap().until(steps as f64 * dt).unwrap();
    run.run().unwrap();
    assert_eq!(run.simulation().steps(), steps, "{tag}");
    let h = run.simulation().state_hash();
    let _ = std::fs::remove_dir_all(&dir); // (none without outputs)
    h
}

/// Enough steps for the lattice to fall into contact (a gap of 5 % of a diameter): the laws
/// act, so a wrong parameter changes the bits.
const STEPS: u64 = 2000;

#[test]
fn the_paper_scenes_give_the_bits_of_table1_built_in_rust() {
    let law = LinearSpringDashpot::table1_explicit();
    let mut p = SimulationBuilder::table1(Drum::<Periodic>::table1()).law(law).seed(1).threads(2).build().unwrap();
    p.run_steps(STEPS).unwrap();
    assert!(!p.contacts().is_empty());
    assert_eq!(scene_hash(shipped("third2010_periodic"), "periodic", STEPS), p.state_hash());
    let mut c = SimulationBuilder::table1(Drum::<Capped>::table1()).law(law).seed(1).threads(2).build().unwrap();
    c.run_steps(STEPS).unwrap();
    assert_eq!(scene_hash(shipped("third2010_capped"), "capped", STEPS), c.state_hash());
    assert_ne!(p.state_hash(), c.state_hash());
}

#[test]
fn the_lifter_scene_gives_the_bits_of_the_lifter_drum_built_in_rust() {
    let drum = LifterDrum::new(Drum::periodic(0.05, 0.152, rpm(10.0)), Lifters::new(6, 0.010, 0.005));
    let mut sim = SimulationBuilder::new().geometry(drum).fill(Fill::table1()).seed(1).threads(2).build().unwrap();
    sim.run_steps(STEPS).unwrap();
    assert!(!sim.contacts().is_empty());
    assert_eq!(scene_hash(shipped("lifters"), "lifters", STEPS), sim.state_hash());
}

#[test]
fn the_segregation_scene_settles_and_rotates_as_the_rust_study_does() {
    // Shortened: 4000 steps of settling (checks at 1000, 2000, 3000: still falling), then
    // 400 of rotation.
    let mut scene = shipped("segregation");
    scene.stages[0].seconds = 4000.0 * 5e-6;
    scene.stages[1].seconds = 400.0 * 5e-6;
    let mut sim = SimulationBuilder::new()
        .geometry(Drum::periodic(0.05, 0.03, rpm(10.0)))
        .species(Species::new("small 2 mm", 2500.0, SizeDistribution::monodisperse(2e-3)).volume_fraction(0.5))
        .species(Species::new("large 4 mm", 2500.0, SizeDistribution::monodisperse(4e-3)).volume_fraction(0.5))
        .fill(Fill::poured(4204))
        .dt(5e-6)
        .seed(1)
        .threads(2)
        .build()
        .unwrap();
    sim.set_drum_speed(0.0).unwrap();
    let settling = sim.settle(4000.0 * 5e-6, 1e-5).unwrap();
    assert!(!settling.settled);
    sim.set_drum_speed(rpm(10.0)).unwrap();
    sim.run_steps(400).unwrap();
    assert!(!sim.contacts().is_empty());
    assert_eq!(scene_hash(scene, "segregation", 4400), sim.state_hash());
}

#[test]
fn the_hertz_rolling_scene_gives_the_bits_of_its_rust_twin() {
    // Shortened: a settle stage of 4100 steps (5 ms checks at 1000, 2000, 3000, 4000, then
    // the limit), then 200 steps at 10 rpm and 200 at 20 rpm.
    let mut scene = shipped("hertz_rolling");
    let dt = 5e-6;
    scene.stages[0].seconds = 4100.0 * dt;
    scene.stages[1].seconds = 200.0 * dt;
    scene.stages[2].seconds = 200.0 * dt;
    let glass = Material::new("glass", 5e6, 0.45, 0.9, 0.5);
    let steel = Material::new("steel", 2e8, 0.3, 0.8, 0.4);
    let law = ElasticPlasticRolling::epsd2(HertzMindlin::mixed(&glass, &glass).unwrap(), 0.1);
    let wall = ElasticPlasticRolling::epsd2(HertzMindlin::mixed(&glass, &steel).unwrap(), 0.1);
    let mut sim = SimulationBuilder::new()
        .geometry(Drum::capped(0.05, 0.05, rpm(10.0)))
        .law(law)
        .wall_law(wall)
        .fill(Fill::lattice(3000))
        .dt(dt)
        .seed(1)
        .threads(2)
        .build()
        .unwrap();
    sim.set_drum_speed(0.0).unwrap();
    sim.settle(4100.0 * dt, 1e-4).unwrap();
    sim.set_drum_speed(rpm(10.0)).unwrap();
    sim.run_steps(200).unwrap();
    sim.set_drum_speed(rpm(20.0)).unwrap();
    sim.run_steps(200).unwrap();
    assert!(!sim.contacts().is_empty());
    assert_eq!(scene_hash(scene, "hertz", sim.steps()), sim.state_hash());
    assert_eq!(sim.steps(), 4500, "the bed did not settle at a check");
}

/// A small scene with every stage kind and a checkpoint: stopped half-way (inside the
/// settle stage) and resumed, it ends with the bits of an uninterrupted run.
#[test]
fn a_scene_resumes_from_its_checkpoint_with_the_same_bits() {
    let text = |dir: &str| {
        format!(
            "[drum]\nradius_m = 0.02\nlength_m = 0.02\nends = \"capped\"\n[particles]\ncount = 200\n\
             [run]\nthreads = 1\n[[stages]]\nkind = \"settle\"\nseconds = 0.012\n\
             [[stages]]\nseconds = 0.004\nspeed_rpm = 30.0\n[[stages]]\nseconds = 0.004\n\
             [output]\ndir = \"{dir}\"\n[output.checkpoint]\nevery_s = 0.003\n"
        )
    };
    let whole = out_dir("resume-whole");
    let scene = Scene::from_toml(&text(&whole.display().to_string())).unwrap();
    let mut run = SceneRun::new(&scene).unwrap();
    assert!(!run.resumed());
    run.run().unwrap();
    let expected = run.simulation().state_hash();
    assert_eq!(run.simulation().steps(), 2000);
    let parts = out_dir("resume-parts");
    let scene = Scene::from_toml(&text(&parts.display().to_string())).unwrap();
    for (until, resumed) in [(0.0071, false), (0.0142, true), (1.0, true)] {
        let mut run = SceneRun::new(&scene).unwrap().until(until).unwrap();
        assert_eq!(run.resumed(), resumed);
        run.run().unwrap();
    }
    let run = SceneRun::new(&scene).unwrap();
    assert!(run.resumed() && run.progress().done);
    assert_eq!(run.simulation().state_hash(), expected);
    std::fs::remove_dir_all(&whole).unwrap();
    std::fs::remove_dir_all(&parts).unwrap();
}

#[test]
fn unknown_model_names_are_refused_naming_the_key_and_the_registry() {
    for (table, key, known) in [
        ("contact", "normal", NORMAL_MODELS),
        ("contact", "tangential", TANGENTIAL_MODELS),
        ("contact", "rolling", ROLLING_MODELS),
        ("drum", "shell", SHELLS),
        ("run", "integrator", INTEGRATORS),
    ] {
        let err = Scene::from_toml(&format!("[{table}]\n{key} = \"hooke\"\n")).unwrap_err();
        let Error::SceneFile { key: k, reason, .. } = &err else { panic!("{err:?}") };
        assert_eq!(k, &format!("{table}.{key}"));
        assert!(reason.contains("\"hooke\""), "{reason}");
        for name in known {
            assert!(reason.contains(name), "{reason} lacks {name}");
        }
    }
    assert_eq!(NORMAL_MODELS, ["linear", "hertz"]);
    assert_eq!(ROLLING_MODELS, ["none", "cdt", "epsd", "epsd2", "epsd3"]);
}

#[test]
fn bad_values_name_the_key_the_value_the_unit_and_the_range() {
    for (text, key, says) in [
        ("[contact]\nrolling = \"epsd\"\nrolling_friction = 1.5\n", "contact.rolling_friction", ["1.5", "[0, 1"]),
        ("[drum]\nshell = \"lifters\"\n[drum.lifters]\nheight_m = 0.2\n", "drum.lifters.height_m", ["0.2", "m"]),
        ("[[stages]]\nseconds = -1.0\n", "stages[0].seconds", ["-1", "seconds"]),
        ("[[stages]]\nspeed_rpm = 1e9\n", "stages[0].speed_rpm", ["got 1e9", "rpm"]),
        ("[output.vtk]\nevery_s = 0.0\n", "output.vtk.every_s", ["0", "> 0"]),
        ("[particles]\nfill = \"poured\"\nspacing_m = 0.004\n", "particles.spacing_m", ["poured", "lattice"]),
        ("[contact]\nnormal = \"hertz\"\n", "particles.material", ["materials", "hertz"]),
        (
            "[contact]\nnormal = \"hertz\"\n[particles]\nmaterial = \"g\"\n[[materials]]\nname = \"g\"\n\
             youngs_modulus_pa = 5e6\npoisson_ratio = 0.7\nrestitution = 0.9\nfriction = 0.5\n",
            "materials[0].poisson_ratio",
            ["0.7", "(-1, 0.5)"],
        ),
        (
            "[contact]\nnormal = \"hertz\"\nkn_n_per_m = 1000.0\n[particles]\nmaterial = \"g\"\n[[materials]]\n\
             name = \"g\"\nyoungs_modulus_pa = 5e6\npoisson_ratio = 0.4\nrestitution = 0.9\nfriction = 0.5\n",
            "contact.kn_n_per_m",
            ["linear", "materials"],
        ),
        ("[contact]\nrolling_friction = 0.1\n", "contact.rolling_friction", ["none", "epsd2"]),
        (
            "[run]\nintegrator = \"velocity-verlet\"\n[contact]\ntangential_update = \"midpoint\"\n",
            "contact.tangential_update",
            ["explicit", "velocity-verlet"],
        ),
        ("[[pairs]]\nbetween = [\"particles\", \"sand\"]\nfriction = 0.3\n", "pairs[0].between", ["particles", "wall"]),
        ("[output.dispersion]\ntracked = \"pulse\"\n", "output.dispersion.pulse_m", ["pulse", "needed"]),
    ] {
        match Scene::from_toml(text) {
            Err(Error::SceneFile { key: k, reason, .. }) => {
                assert_eq!(k, key, "{text:?}: {reason}");
                for s in says {
                    assert!(reason.contains(s), "{text:?}: {reason} lacks {s:?}");
                }
            }
            other => panic!("{text:?}: {other:?}"),
        }
    }
}

#[test]
fn unknown_keys_are_refused_naming_the_key() {
    for (text, key) in [
        ("[output.vtk]\ncolour = 1\n", "output.vtk.colour"),
        ("[drum.lifters]\nangle_deg = 3\n", "drum.lifters.angle_deg"),
        ("[[stages]]\nduration_s = 1\n", "stages.duration_s"),
        ("[contact]\nyoung_pa = 1\n", "contact.young_pa"),
        ("[outputs]\ndir = \"x\"\n", "outputs"),
    ] {
        match Scene::from_toml(text) {
            Err(Error::SceneFile { key: k, reason, .. }) => assert_eq!(k, key, "{text:?}: {reason}"),
            other => panic!("{text:?}: {other:?}"),
        }
    }
}

/// A combination outside the compiled set is refused with the key and the way out, not a
/// panic (the default build; `scene-all` compiles it).
#[cfg(not(feature = "scene-all"))]
#[test]
fn combinations_not_compiled_are_refused_with_the_way_out() {
    let text = "[drum]\nradius_m = 0.03\nlength_m = 0.03\nends = \"capped\"\n[particles]\ncount = 100\n\
                [[species]]\nname = \"a\"\n[[species]]\nname = \"b\"\n[[pairs]]\nbetween = [\"a\", \"b\"]\n\
                friction = 0.3\n[contact]\nrolling = \"cdt\"\nrolling_friction = 0.1\n";
    let err = Scene::from_toml(text).unwrap().build().map(|_| ()).unwrap_err();
    let Error::SceneFile { key, reason, .. } = &err else { panic!("{err:?}") };
    assert_eq!(key, "contact.rolling");
    assert!(reason.contains("scene-all") && reason.contains("scene-reference.md"), "{reason}");
    let lifters = "[drum]\nshell = \"lifters\"\n[contact]\nrolling = \"epsd\"\nrolling_friction = 0.1\n";
    let err = Scene::from_toml(lifters).unwrap().build().map(|_| ()).unwrap_err();
    assert!(matches!(&err, Error::SceneFile { key, .. } if key == "drum.shell"), "{err:?}");
    let verlet = "[drum]\nends = \"capped\"\n[run]\nintegrator = \"velocity-verlet\"\n";
    let err = Scene::from_toml(verlet).unwrap().build().map(|_| ()).unwrap_err();
    let Error::SceneFile { key, reason, .. } = &err else { panic!("{err:?}") };
    assert_eq!(key, "run.integrator");
    assert!(reason.contains("scene-all"), "{reason}");
}

/// Every key the parser accepts, read from the parser's own refusal of an unknown key
/// (serde lists the expected fields), appears in the reference page.
#[test]
fn every_key_the_parser_accepts_is_in_the_reference_page() {
    let page = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/docs/scene-reference.md")).unwrap();
    let fields = |header: &str| -> Vec<String> {
        let err = Scene::from_toml(&format!("{header}\nzz_probe = 1\n")).unwrap_err().to_string();
        let list = err
            .split("expected one of ")
            .nth(1)
            .or_else(|| err.split("expected ").nth(1))
            .unwrap_or_else(|| panic!("{err}"));
        let list = list.split(" (line").next().unwrap_or(list);
        list.split(',').map(|f| f.split('`').nth(1).unwrap_or_else(|| panic!("{err}")).to_string()).collect()
    };
    let tables = [
        ("", ""),
        ("[drum]", "drum."),
        ("[drum.lifters]", "drum.lifters."),
        ("[drum.mesh]", "drum.mesh."),
        ("[particles]", "particles."),
        ("[contact]", "contact."),
        ("[run]", "run."),
        ("[[species]]", "species[]."),
        ("[[materials]]", "materials[]."),
        ("[[pairs]]", "pairs[]."),
        ("[[stages]]", "stages[]."),
        ("[output]", "output."),
        ("[output.vtk]", "output.vtk."),
        ("[output.checkpoint]", "output.checkpoint."),
        ("[output.mixing]", "output.mixing."),
        ("[output.dispersion]", "output.dispersion."),
    ];
    let mut count = 0;
    for (header, prefix) in tables {
        for f in fields(header) {
            let key = format!("`{prefix}{f}`");
            assert!(page.contains(&key), "docs/scene-reference.md does not document {key}");
            count += 1;
        }
    }
    assert!(count > 80, "{count} keys");
}

/// Laws that go through the dispatch's table of laws (rolling resistance around the linear
/// law, explicit `[[pairs]]`) keep the bits of the plain Rust types.
#[test]
fn pair_tables_and_rolling_wrappers_keep_the_bits_of_the_rust_types() {
    let base = "[drum]\nradius_m = 0.03\nlength_m = 0.03\nends = \"capped\"\n[particles]\ncount = 300\nseed = 3\n";
    let drum = || Drum::capped(0.03, 0.03, rpm(10.0));
    // The linear law with epsd rolling resistance.
    let scene = Scene::from_toml(&format!("{base}[contact]\nrolling = \"epsd\"\nrolling_friction = 0.2\n")).unwrap();
    let law = ElasticPlasticRolling::new(LinearSpringDashpot::table1(), 0.2);
    let mut sim =
        SimulationBuilder::new().geometry(drum()).law(law).fill(Fill::lattice(300)).seed(3).threads(2).build().unwrap();
    sim.run_steps(3000).unwrap();
    assert!(!sim.contacts().is_empty());
    assert_eq!(scene_hash(scene, "epsd", 3000), sim.state_hash());
    // Two species, the unlike pair and one species' wall contacts with laws of their own.
    let text = format!(
        "{base}[[species]]\nname = \"a\"\nvolume_fraction = 0.5\n[[species]]\nname = \"b\"\nvolume_fraction = 0.5\n\
         [[pairs]]\nbetween = [\"a\", \"b\"]\nfriction = 0.3\n[[pairs]]\nbetween = [\"b\", \"wall\"]\nfriction = 0.2\n\
         kn_n_per_m = 1500.0\n"
    );
    let t1 = LinearSpringDashpot::table1();
    let table = PairTable::new(2, t1)
        .pair(0, 1, LinearSpringDashpot { mu: 0.3, ..t1 })
        .wall(1, LinearSpringDashpot { mu: 0.2, kn: 1500.0, ..t1 });
    let sizes = SizeDistribution { min_diameter: 2.85e-3, max_diameter: 3.15e-3 };
    let mut sim = SimulationBuilder::new()
        .geometry(drum())
        .law(table)
        .species(Species::new("a", 2500.0, sizes).volume_fraction(0.5))
        .species(Species::new("b", 2500.0, sizes).volume_fraction(0.5))
        .fill(Fill::lattice(300))
        .seed(3)
        .threads(2)
        .build()
        .unwrap();
    sim.run_steps(3000).unwrap();
    assert!(!sim.contacts().is_empty());
    assert_eq!(scene_hash(Scene::from_toml(&text).unwrap(), "pairs", 3000), sim.state_hash());
}
