//! Tests of `restart`.

use crate::geometry::{Drum, rpm};
use crate::particles::Fill;
use crate::simulation::SimulationBuilder;

/// A version-5 file of `n` particles as version 4: without the clumps' section (a count of
/// 0, last) and the particles' clump column (after the species column).
fn as_v4(v5: &[u8], n: usize) -> Vec<u8> {
    let payload = crate::checkpoint::payload(v5);
    let fp_len = u64::from_le_bytes(payload[..8].try_into().unwrap()) as usize;
    let at = 8 + fp_len + 24 + 12 * 8 + 160 * n + 4 * n;
    assert_eq!(u64::from_le_bytes(payload[at..at + 8].try_into().unwrap()), n as u64);
    assert_eq!(u64::from_le_bytes(payload[payload.len() - 8..].try_into().unwrap()), 0);
    let v4 = [&payload[..at], &payload[at + 8 + 4 * n..payload.len() - 8]].concat();
    crate::checkpoint::writer_from(&v4).finish_as(4)
}

/// The payload of a version-4 file without its last field, the drum speed: a version-3
/// payload.
fn without_speed(v4: &[u8]) -> &[u8] {
    let payload = crate::checkpoint::payload(v4);
    &payload[..payload.len() - 8]
}

/// The payload of a version-4 file of `n` particles without its drum speed and its
/// species column (the last particle column): a version-2 payload.
fn without_species(v4: &[u8], n: usize) -> Vec<u8> {
    let payload = without_speed(v4);
    let fp_len = u64::from_le_bytes(payload[..8].try_into().unwrap()) as usize;
    // Header (fingerprint, step, time, angle), then 11 length-prefixed columns of 160 bytes
    // per particle before the species.
    let at = 8 + fp_len + 24 + 11 * 8 + 160 * n;
    assert_eq!(u64::from_le_bytes(payload[at..at + 8].try_into().unwrap()), n as u64);
    [&payload[..at], &payload[at + 8 + 4 * n..]].concat()
}

#[test]
fn a_saved_checkpoint_is_streamed_with_the_bytes_of_checkpoint_bytes() {
    // 3 000 particles: a file of about 1.5 MB, more than one spill piece (1 MiB).
    let fresh = || {
        let mut s = SimulationBuilder::new()
            .geometry(Drum::periodic(0.04, 0.03, rpm(10.0)))
            .fill(Fill::lattice(3000))
            .seed(5)
            .threads(1)
            .build()
            .unwrap();
        s.attach(10, crate::dispersion::AxialSampler::new(crate::dispersion::Tracked::All, 3, 4)).unwrap();
        s
    };
    let mut sim = fresh();
    sim.run_steps(120).unwrap();
    let path = std::env::temp_dir().join(format!("drumdem-stream-{}.ckpt", std::process::id()));
    sim.save_checkpoint(&path).unwrap();
    let file = std::fs::read(&path).unwrap();
    let bytes = sim.checkpoint_bytes();
    assert!(bytes.len() > 1 << 20, "{} bytes", bytes.len());
    assert!(file == bytes, "the saved file differs from checkpoint_bytes");
    // Restored from the file (streamed) and from the bytes: the same run.
    let (mut a, mut b) = (fresh(), fresh());
    a.restore_checkpoint(&path).unwrap();
    std::fs::remove_file(&path).unwrap();
    b.restore_bytes(&bytes).unwrap();
    assert_eq!(a.checkpoint_bytes(), bytes);
    for s in [&mut a, &mut b, &mut sim] {
        s.run_steps(50).unwrap();
    }
    assert_eq!(a.state_hash(), sim.state_hash());
    assert_eq!(b.state_hash(), sim.state_hash());
}

#[test]
fn format_version_1_checkpoints_still_load() {
    // Version 1 had no shell angle after (step, time): strip it from a version-2 file,
    // frame it as version 1, and restore: the angle is then taken as Ω t.
    let b = || {
        SimulationBuilder::new()
            .geometry(Drum::periodic(0.02, 0.03, rpm(10.0)))
            .fill(Fill::lattice(100))
            .seed(3)
            .threads(1)
    };
    let mut a = b().build().unwrap();
    a.run_steps(200).unwrap();
    let v4 = as_v4(&a.checkpoint_bytes(), a.particles().len());
    let v2 = crate::checkpoint::writer_from(&without_species(&v4, a.particles().len())).finish_as(2);
    let payload = crate::checkpoint::payload(&v2);
    let fp_len = u64::from_le_bytes(payload[..8].try_into().unwrap()) as usize;
    let at = 8 + fp_len + 16;
    let v1_payload = [&payload[..at], &payload[at + 8..]].concat();
    let v1 = crate::checkpoint::writer_from(&v1_payload).finish_as(1);
    let mut c = b().build().unwrap();
    c.restore_bytes(&v1).unwrap();
    assert_eq!(c.steps(), 200);
    assert!((c.phase() - rpm(10.0) * c.time()).abs() < 1e-12);
    assert_eq!(c.particles().positions(), a.particles().positions());
    // And the version-2 file restores the integrated angle exactly.
    let mut d = b().build().unwrap();
    d.restore_bytes(&v2).unwrap();
    assert_eq!(d.phase(), a.phase());
}

#[test]
fn format_version_2_checkpoints_load_with_species_0() {
    // Version 2 had no species column (the last particle column): cut it out of a
    // version-4 file (and the speed after it), frame it as version 2, and restore (the campaign's checkpoints are
    // version 2).
    let b = || {
        SimulationBuilder::new()
            .geometry(Drum::periodic(0.02, 0.03, rpm(10.0)))
            .fill(Fill::lattice(100))
            .seed(5)
            .threads(1)
    };
    let mut a = b().build().unwrap();
    a.run_steps(150).unwrap();
    let v4 = as_v4(&a.checkpoint_bytes(), a.particles().len());
    let v2 = crate::checkpoint::writer_from(&without_species(&v4, a.particles().len())).finish_as(2);
    let mut c = b().build().unwrap();
    c.restore_bytes(&v2).unwrap();
    assert_eq!(c.state_hash(), a.state_hash());
    assert!(c.particles().species().iter().all(|&s| s == 0));
    c.run_steps(50).unwrap();
    a.run_steps(50).unwrap();
    assert_eq!(c.state_hash(), a.state_hash());
}
#[test]
fn format_version_3_checkpoints_keep_the_built_speed() {
    let b = || {
        SimulationBuilder::new()
            .geometry(Drum::periodic(0.02, 0.03, rpm(10.0)))
            .fill(Fill::lattice(100))
            .seed(6)
            .threads(1)
    };
    let mut a = b().build().unwrap();
    a.run_steps(150).unwrap();
    let v4 = as_v4(&a.checkpoint_bytes(), a.particles().len());
    let v3 = crate::checkpoint::writer_from(without_speed(&v4)).finish_as(3);
    let mut c = b().build().unwrap();
    c.restore_bytes(&v3).unwrap();
    assert_eq!(c.state_hash(), a.state_hash());
    assert_eq!(crate::geometry::Geometry::angular_velocity(&c.model.geometry), rpm(10.0));
}

#[test]
fn a_saved_speed_beyond_the_rim_rule_or_not_finite_is_refused() {
    let b = || {
        SimulationBuilder::new().geometry(Drum::periodic(0.02, 0.03, 0.0)).fill(Fill::lattice(100)).seed(6).threads(1)
    };
    let mut a = b().build().unwrap();
    a.run_steps(50).unwrap();
    let bytes = a.checkpoint_bytes();
    let payload = crate::checkpoint::payload(&bytes);
    for (omega, says) in [(1e6, "speeds set_drum_speed accepts"), (f64::NAN, "finite numbers")] {
        let mut edited = payload.to_vec();
        // The speed, then the clumps' count (0).
        let at = edited.len() - 16;
        edited[at..at + 8].copy_from_slice(&omega.to_le_bytes());
        let file = crate::checkpoint::writer_from(&edited).finish();
        let mut c = b().build().unwrap();
        let e = c.restore_bytes(&file).unwrap_err().to_string();
        assert!(e.contains("drum angular velocity") && e.contains(says), "{e}");
        assert_eq!(c.steps(), 0, "nothing installed");
        assert_eq!(crate::geometry::Geometry::angular_velocity(&c.model.geometry), 0.0);
    }
}

#[test]
fn format_version_4_checkpoints_restore_spheres_in_no_clump() {
    // Version 4 had no clump column: its spheres must read as in no clump (a default of 0
    // put every sphere in clump 0, and the pair list, which never lists two spheres of one
    // clump, dropped every pair: a resumed drum lost its contacts and its bed went flat).
    let b = || {
        SimulationBuilder::new()
            .geometry(Drum::periodic(0.02, 0.03, rpm(10.0)))
            .fill(Fill::lattice(100))
            .seed(7)
            .threads(1)
    };
    let mut a = b().build().unwrap();
    a.run_steps(8000).unwrap();
    let v4 = as_v4(&a.checkpoint_bytes(), a.particles().len());
    let mut c = b().build().unwrap();
    c.restore_bytes(&v4).unwrap();
    assert!(c.particles().bodies().iter().all(|&k| k == crate::neighbour::NO_BODY));
    assert_eq!(c.state_hash(), a.state_hash());
    c.run_steps(500).unwrap();
    a.run_steps(500).unwrap();
    assert!(a.contacts().len() > 50, "the test needs a bed in contact");
    assert_eq!(c.state_hash(), a.state_hash());
}
