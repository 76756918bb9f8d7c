//! The scene module's unit tests.

use super::*;

#[test]
fn defaults_are_table1() {
    let s = Scene::from_toml("").unwrap();
    assert_eq!(s, Scene::default());
    assert_eq!(s.law(), LinearSpringDashpot::table1());
}

#[test]
fn bad_files_name_the_key() {
    let cases = [
        ("[drum]\nradus_m = 0.05\n", "radus_m"),
        ("[drum]\nradius_m = -0.05\n", "drum.radius_m"),
        ("[contact]\ndamping_ratio_normal = 1.5\n", "contact.damping_ratio_normal"),
        ("[particles]\ncount = 0\n", "particles.count"),
        ("[run]\ndt_s = 0\n", "run.dt_s"),
        ("[drum]\nends = \"open\"\n", "ends"),
        ("[colour]\nred = 1\n", "colour"),
    ];
    for (text, key) in cases {
        let err = Scene::from_toml(text).unwrap_err().to_string();
        assert!(err.contains(key), "{text:?}: {err}");
    }
}

/// The key of every malformed value is its full path, never a fragment of the message.
#[test]
fn malformed_values_name_the_full_key_path() {
    let cases = [
        ("[drum]\nradius_m = \"big\"\n", "drum.radius_m"),
        ("[drum]\nradius_m = 0.05\nlength_m = [1, 2]\n", "drum.length_m"),
        ("[drum]\nradus_m = 0.05\n", "drum.radus_m"),
        ("[particles]\ncount = -3\n", "particles.count"),
        ("[particles]\ncount = 1.5\n", "particles.count"),
        ("[run]\nthreads = \"all\"\n", "run.threads"),
        ("[ run ]\n\"dt_s\" = true\n", "run.dt_s"),
        ("drum = { radius_m = 0.05, length_m = \"x\" }\n", "drum.length_m"),
        ("drum.speed_rpm = \"fast\"\n", "drum.speed_rpm"),
        ("[drum]\nends = \"open\"\n", "drum.ends"),
        ("[colour]\nred = 1\n", "colour"),
        ("[drum]\nradius_m = \n", "drum.radius_m"),
    ];
    for (text, key) in cases {
        match Scene::from_toml(text).unwrap_err() {
            Error::SceneFile { key: k, reason, file: None } => assert_eq!(k, key, "{text:?}: {reason}"),
            e => panic!("{text:?}: {e:?}"),
        }
    }
}

#[test]
fn absurd_values_are_refused_with_the_range() {
    for (text, key, range) in [
        ("[particles]\ninitial_speed_m_s = 1e15\n", "particles.initial_speed_m_s", "[0, 28.5] m/s"),
        ("[particles]\ninitial_speed_m_s = 30\n", "particles.initial_speed_m_s", "[0, 28.5] m/s"),
        ("[drum]\nspeed_rpm = 1e9\n", "drum.speed_rpm", "rpm"),
        ("[drum]\nspeed_rpm = -1e9\n", "drum.speed_rpm", "rpm"),
        ("[particles]\ndensity_kg_m3 = 1e300\n", "particles.density_kg_m3", "[0, 1000000] kg/m³"),
        ("[run]\ngravity_m_s2 = 1e20\n", "run.gravity_m_s2", "[-10000, 10000] m/s²"),
    ] {
        match Scene::from_toml(text).unwrap_err() {
            Error::SceneFile { key: k, reason, .. } => {
                assert_eq!(k, key, "{text:?}");
                assert!(reason.contains(range), "{text:?}: {reason}");
            }
            e => panic!("{text:?}: {e:?}"),
        }
    }
    // Just inside the limits.
    Scene::from_toml("[particles]\ninitial_speed_m_s = 28\n[drum]\nspeed_rpm = -5000\n").unwrap();
}

#[test]
fn file_errors_name_the_file() {
    let dir = std::env::temp_dir().join(format!("drumdem-scene-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("bad.toml");
    std::fs::write(&path, "[drum]\nradius_m = -1\n").unwrap();
    let err = Scene::from_file(&path).unwrap_err();
    assert_eq!(err.path(), Some(path.as_path()));
    assert!(err.to_string().starts_with(&format!("{}: `drum.radius_m`", path.display())), "{err}");
    std::fs::write(&path, b"[drum]\nradius_m = 0.05 # \xff\n").unwrap();
    let err = Scene::from_file(&path).unwrap_err();
    assert!(matches!(&err, Error::SceneFile { key, .. } if key == "line 2"), "{err:?}");
    assert_eq!(err.path(), Some(path.as_path()));
    let err = Scene::from_file(dir.join("missing.toml")).unwrap_err();
    assert_eq!(err.io_kind(), Some(std::io::ErrorKind::NotFound));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn species_tables_build_a_mixture() {
    let text = "[drum]\nends = \"capped\"\nradius_m = 0.04\nlength_m = 0.04\n[particles]\ncount = 300\n\
                [run]\nthreads = 1\ndt_s = 5e-6\n\
                [[species]]\nname = \"small\"\ndiameter_min_m = 2e-3\ndiameter_max_m = 2e-3\nvolume_fraction = 0.5\n\
                [[species]]\nname = \"large\"\ndiameter_min_m = 4e-3\ndiameter_max_m = 4e-3\n\
                density_kg_m3 = 7800.0\nvolume_fraction = 0.5\n";
    let scene = Scene::from_toml(text).unwrap();
    assert_eq!(scene.species.len(), 2);
    let sim = scene.build().unwrap();
    let p = sim.particles();
    assert!(p.species().contains(&0) && p.species().contains(&1));
    let i = p.species().iter().position(|&s| s == 1).unwrap();
    let m = 7800.0 * 4.0 / 3.0 * std::f64::consts::PI * 2e-3f64.powi(3);
    assert!((p.masses()[i] / m - 1.0).abs() < 1e-14);
    // One-species keys beside species, and bad species values, name the key.
    let err = Scene::from_toml(&text.replace("[run]", "density_kg_m3 = 2000.0\n[run]")).unwrap_err().to_string();
    assert!(err.contains("particles.density_kg_m3") && err.contains("species"), "{err}");
    let err =
        Scene::from_toml(&text.replace("density_kg_m3 = 7800.0", "density_kg_m3 = -1.0")).unwrap_err().to_string();
    assert!(err.contains("species[1].density_kg_m3"), "{err}");
    let err =
        Scene::from_toml(&text.replace("diameter_max_m = 4e-3", "diameter_max_m = 1e-3")).unwrap_err().to_string();
    assert!(err.contains("species[1].diameter_max_m") && err.contains("0.004"), "{err}");
    // The rim speed is bounded by the species' smallest diameter, not by [particles]'
    // default 2.85 mm: 0.1 × 2 mm per 5 µs is 40 m/s, 9 549 rpm at R = 0.04 m.
    let fast = text.replace("radius_m = 0.04", "radius_m = 0.04\nspeed_rpm = 9000.0");
    assert!(Scene::from_toml(&fast).is_ok());
    let too_fast = text.replace("radius_m = 0.04", "radius_m = 0.04\nspeed_rpm = 10000.0");
    let err = Scene::from_toml(&too_fast).unwrap_err().to_string();
    assert!(err.contains("drum.speed_rpm") && err.contains("smallest species diameter"), "{err}");
    let err = Scene::from_toml(
        &text
            .replace("diameter_min_m = 2e-3\ndiameter_max_m = 2e-3", "diameter_min_m = 2e-4\ndiameter_max_m = 2e-3")
            .replace("radius_m = 0.04", "radius_m = 0.04\nspeed_rpm = 2000.0"),
    )
    .unwrap_err()
    .to_string();
    assert!(err.contains("drum.speed_rpm"), "{err}");
}

/// Cohesion from a scene file: both models build and run, and every bad value or misplaced
/// key is refused naming the key (never a panic or a NaN).
#[test]
fn cohesion_keys_build_and_bad_values_name_the_key() {
    let base = "[drum]\nradius_m = 0.02\nlength_m = 0.01\n[particles]\ncount = 60\n[run]\nthreads = 1\ndt_s = 5e-6\n";
    let sjkr = "[contact]\ncohesion = \"sjkr\"\ncohesion_energy_density_j_m3 = 3e5\n";
    let wet = "[contact]\ncohesion = \"liquid-bridge\"\nliquid_bridge_volume_m3 = 1e-12\nsurface_tension_n_m = 0.072\n\
               contact_angle_rad = 0.3\n";
    for contact in [sjkr, wet] {
        let mut sim = Scene::from_toml(&format!("{base}{contact}")).unwrap().build().unwrap();
        sim.run_steps(200).unwrap();
        assert!(sim.particles().positions().iter().all(|x| x.iter().all(|c| c.is_finite())));
    }
    let hertz = "[drum]\nradius_m = 0.02\nlength_m = 0.01\n[particles]\ncount = 60\nmaterial = \"glass\"\n\
                 [run]\nthreads = 1\ndt_s = 5e-6\n[[materials]]\nname = \"glass\"\nyoungs_modulus_pa = 5e6\n\
                 poisson_ratio = 0.3\nrestitution = 0.6\nfriction = 0.5\n";
    let mut sim =
        Scene::from_toml(&format!("{hertz}{}", wet.replace("[contact]\n", "[contact]\nnormal = \"hertz\"\n")))
            .unwrap()
            .build()
            .unwrap();
    sim.run_steps(100).unwrap();
    let bad = [
        (sjkr.replace("3e5", "-1.0"), "contact.cohesion_energy_density_j_m3"),
        (sjkr.replace("3e5", "nan"), "contact.cohesion_energy_density_j_m3"),
        (sjkr.replace("3e5", "inf"), "contact.cohesion_energy_density_j_m3"),
        ("[contact]\ncohesion = \"sjkr\"\n".to_string(), "contact.cohesion_energy_density_j_m3"),
        (wet.replace("1e-12", "0.0"), "contact.liquid_bridge_volume_m3"),
        (wet.replace("1e-12", "-1e-12"), "contact.liquid_bridge_volume_m3"),
        (wet.replace("surface_tension_n_m = 0.072", "surface_tension_n_m = -0.072"), "contact.surface_tension_n_m"),
        (wet.replace("0.072", "nan"), "contact.surface_tension_n_m"),
        (wet.replace("0.3", "1.6"), "contact.contact_angle_rad"),
        (wet.replace("0.3", "-0.1"), "contact.contact_angle_rad"),
        (wet.replace("0.3", "nan"), "contact.contact_angle_rad"),
        (wet.replace("liquid_bridge_volume_m3 = 1e-12\n", ""), "contact.liquid_bridge_volume_m3"),
        (wet.replace("1e-12", "1e-10"), "run.skin_m"),
        (sjkr.replace("\"sjkr\"", "\"glue\""), "contact.cohesion"),
        (
            wet.replace("\"liquid-bridge\"", "\"sjkr\"\ncohesion_energy_density_j_m3 = 1.0"),
            "contact.liquid_bridge_volume_m3",
        ),
        (
            wet.replace("[contact]\n", "[contact]\ncohesion_energy_density_j_m3 = 3e5\n"),
            "contact.cohesion_energy_density_j_m3",
        ),
        ("[contact]\ncontact_angle_rad = 0.2\n".to_string(), "contact.contact_angle_rad"),
    ];
    for (contact, key) in bad {
        let err = Scene::from_toml(&format!("{base}{contact}")).unwrap_err().to_string();
        assert!(err.contains(key), "{contact:?}: {err}");
    }
    // Rolling resistance with cohesion is refused at build, naming the key.
    let rolling = format!("{base}{sjkr}rolling = \"epsd2\"\nrolling_friction = 0.1\n");
    let Err(err) = Scene::from_toml(&rolling).unwrap().build() else { panic!("rolling with cohesion built") };
    let err = err.to_string();
    assert!(err.contains("contact.rolling") && err.contains("cohesion"), "{err}");
}
