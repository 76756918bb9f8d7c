//! Numbers for people (issue 41 item 4): times in files are written as the step's time,
//! not as the float that accumulated it; messages carry a handful of digits; every range
//! message is a real range.

use drumdem::dispersion::{Sample, write_csv};
use drumdem::math::time_text;
use drumdem::mixing::{Lacey, MixingLog};
use drumdem::prelude::*;

#[test]
fn times_read_as_the_step_times() {
    assert_eq!(format!("{}", 0.1 + 0.2), "0.30000000000000004", "the float this is about");
    assert_eq!(time_text(0.1 + 0.2), "0.3");
    assert_eq!(time_text(30_000.0 * 1e-5), "0.3");
    assert_eq!(time_text(1_250_001.0 * 1e-5), "12.50001");
    assert_eq!(time_text(7.0 * 2.5e-6), "0.0000175");
    assert_eq!(time_text(0.0), "0");
    assert_eq!(time_text(1e-9), "1e-9");
    // Every multiple of dt up to 10^8 steps reads back as itself (12 digits are the step's
    // resolution), and as the shortest decimal of the step's time.
    for (step, dt) in [(1u64, 1e-5), (99_999_999, 1e-5), (123_457, 2.5e-6), (3, 0.1)] {
        let t = step as f64 * dt;
        let text = time_text(t);
        let back: f64 = text.parse().unwrap();
        assert!((back - t).abs() <= 1e-12 * t.abs(), "{step} x {dt}: {text}");
        assert!(text.len() <= 14, "{step} x {dt}: {text}");
    }
}

#[test]
fn files_write_times_as_people_do() {
    let dir = std::env::temp_dir().join(format!("drumdem-readable-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    drumdem::vtk::write_collection(dir.join("a.pvd"), &[(0.1 + 0.2, "f.vtp".into())]).unwrap();
    let pvd = std::fs::read_to_string(dir.join("a.pvd")).unwrap();
    assert!(pvd.contains("timestep=\"0.3\""), "{pvd}");
    let s = Sample { t: 0.1 + 0.2, mean: 0.0, msd: 1e-6, corrected: 1e-6 };
    write_csv(dir.join("d.csv"), &[s]).unwrap();
    let csv = std::fs::read_to_string(dir.join("d.csv")).unwrap();
    assert!(csv.lines().nth(1).unwrap().starts_with("0.3,"), "{csv}");
    // A simulation's mixing CSV: rows every 100 steps of a dt = 1e-5 s run.
    let mut sim = SimulationBuilder::new()
        .geometry(Drum::periodic(0.02, 0.02, rpm(10.0)))
        .fill(Fill::lattice(60))
        .seed(3)
        .threads(1)
        .build()
        .unwrap();
    assert_eq!(sim.dt(), 1e-5);
    let lacey = Lacey::new(0, Lacey::cell_for(sim.particles(), 10)).unwrap();
    let log = MixingLog::new(lacey, 1, 4, (0.0, 0.02)).unwrap().with_csv(&dir).unwrap();
    sim.attach(100, log).unwrap();
    sim.run_steps(300).unwrap();
    let csv = std::fs::read_to_string(dir.join("mixing.csv")).unwrap();
    let times: Vec<&str> = csv.lines().skip(1).map(|l| l.split(',').next().unwrap()).collect();
    assert_eq!(times, ["0", "0.001", "0.002", "0.003"], "{csv}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn messages_carry_a_handful_of_digits() {
    // A drum turning far too fast: the speed quoted with at most 6 significant digits.
    let err = drumdem::scene::Scene::from_toml("[drum]\nspeed_rpm = 1e6\n").and_then(|s| s.validate());
    let text = err.unwrap_err().to_string();
    println!("{text}");
    assert!(!text.contains("97595") && !text.contains("0000000"), "{text}");
    let long = text.split(|c: char| !(c.is_ascii_digit() || c == '.')).map(str::len).max().unwrap();
    assert!(long <= 8, "a number of {long} characters in: {text}");
    // A computed value in an error is rounded; a typed one keeps its digits.
    let e = drumdem::Error::NotPositive { name: "x", value: -104_719.755_119_659_76 };
    assert_eq!(e.to_string(), "x must be > 0, got -104720");
    let e = drumdem::Error::NotPositive { name: "x", value: -1.0000001 };
    assert_eq!(e.to_string(), "x must be > 0, got -1.0000001");
}

#[test]
fn the_lacey_refusal_of_one_species_states_a_real_range() {
    let sim = SimulationBuilder::new()
        .geometry(Drum::periodic(0.02, 0.02, rpm(10.0)))
        .fill(Fill::lattice(60))
        .threads(1)
        .build()
        .unwrap();
    let lacey = Lacey::new(0, Lacey::cell_for(sim.particles(), 30)).unwrap().min_per_cell(1);
    let err = lacey.index(sim.particles()).unwrap_err();
    let text = err.to_string();
    println!("{text}");
    assert!(text.contains("(0, 1)") && !text.contains("any size"), "{text}");
    assert!(matches!(err, drumdem::Error::OutOfLimit { value, .. } if value == 1.0));
}
