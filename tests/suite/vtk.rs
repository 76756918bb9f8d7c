//! ParaView output read back: every field of a particle frame, the drum surface and the
//! collection, decoded from the files and compared with the simulation state.

use std::collections::HashMap;

use drumdem::prelude::*;
use drumdem::vtk::{VtkOutput, write_drum};

/// A decoded DataArray: type and raw little-endian bytes.
struct Array {
    kind: String,
    components: usize,
    bytes: Vec<u8>,
}

fn attr(tag: &str, name: &str) -> Option<String> {
    let key = format!("{name}=\"");
    let at = tag.find(&key)? + key.len();
    Some(tag[at..at + tag[at..].find('"')?].to_string())
}

/// Minimal reader of VTK XML files with raw appended data and UInt64 headers.
fn read_vtp(path: &std::path::Path) -> (String, HashMap<String, Array>) {
    let data = std::fs::read(path).unwrap();
    let marker = b"<AppendedData encoding=\"raw\">";
    let start = data.windows(marker.len()).position(|w| w == marker).expect("appended data");
    let header = String::from_utf8(data[..start].to_vec()).unwrap();
    let blob_at = start + marker.len() + data[start + marker.len()..].iter().position(|&b| b == b'_').unwrap() + 1;
    let blob = &data[blob_at..];
    let mut arrays = HashMap::new();
    for tag in header.split("<DataArray").skip(1) {
        let tag = &tag[..tag.find("/>").unwrap()];
        let name = attr(tag, "Name").unwrap();
        let offset: usize = attr(tag, "offset").unwrap().parse().unwrap();
        let len = u64::from_le_bytes(blob[offset..offset + 8].try_into().unwrap()) as usize;
        arrays.insert(
            name,
            Array {
                kind: attr(tag, "type").unwrap(),
                components: attr(tag, "NumberOfComponents").map_or(1, |c| c.parse().unwrap()),
                bytes: blob[offset + 8..offset + 8 + len].to_vec(),
            },
        );
    }
    (header, arrays)
}

fn f64s(a: &Array) -> Vec<f64> {
    assert_eq!(a.kind, "Float64");
    a.bytes.chunks(8).map(|c| f64::from_le_bytes(c.try_into().unwrap())).collect()
}

#[test]
fn particle_frames_round_trip_every_field() {
    let dir = std::env::temp_dir().join(format!("drumdem-vtk-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let mut sim = SimulationBuilder::new()
        .geometry(Drum::periodic(0.02, 0.02, rpm(10.0)))
        .fill(Fill::lattice(150))
        .seed(3)
        .threads(1)
        .build()
        .unwrap();
    let id = sim.attach(200, VtkOutput::new(&dir).unwrap()).unwrap();
    sim.run_steps(600).unwrap();
    let out = sim.observer::<VtkOutput>(id).unwrap();
    assert_eq!(out.error(), None);
    assert_eq!(out.frames().len(), 4, "frames at steps 0, 200, 400, 600");

    // The last frame matches the state now.
    let (last_time, last_file) = out.frames().last().unwrap().clone();
    assert_eq!(last_time, sim.time());
    let (header, a) = read_vtp(&dir.join(&last_file));
    let p = sim.particles();
    let n = p.len();
    assert!(header.contains(&format!("NumberOfPoints=\"{n}\"")));
    assert!(header.contains(&format!("NumberOfVerts=\"{n}\"")));
    let ids: Vec<u32> = a["id"].bytes.chunks(4).map(|c| u32::from_le_bytes(c.try_into().unwrap())).collect();
    assert_eq!(ids, p.ids());
    assert_eq!(f64s(&a["radius"]), p.radii());
    assert_eq!(a["velocity"].components, 3);
    let flat = |v: &[Vec3]| v.iter().flat_map(|x| [x.x, x.y, x.z]).collect::<Vec<f64>>();
    assert_eq!(f64s(&a["Points"]), flat(p.positions()));
    assert_eq!(f64s(&a["velocity"]), flat(p.velocities()));
    assert_eq!(f64s(&a["angular_velocity"]), flat(p.angular_velocities()));
    // Species, mass, force and torque (the ParaView arrays of the materials issue).
    let species: Vec<u32> = a["species"].bytes.chunks(4).map(|c| u32::from_le_bytes(c.try_into().unwrap())).collect();
    assert_eq!(species, p.species().iter().map(|&s| u32::from(s)).collect::<Vec<_>>());
    assert_eq!(f64s(&a["mass"]), p.masses());
    assert_eq!(f64s(&a["force"]), flat(p.forces()));
    assert_eq!(f64s(&a["torque"]), flat(p.torques()));
    assert!(p.forces().iter().any(|f| f.norm() > 0.0));
    let uz: Vec<f64> = (0..n).map(|i| p.unwrapped_z(i)).collect();
    assert_eq!(f64s(&a["unwrapped_z"]), uz);
    assert_eq!(f64s(&a["TimeValue"]), vec![sim.time()]);
    let conn: Vec<i64> = a["connectivity"].bytes.chunks(8).map(|c| i64::from_le_bytes(c.try_into().unwrap())).collect();
    assert_eq!(conn, (0..n as i64).collect::<Vec<_>>());

    // The collection lists every frame with its time.
    let pvd = std::fs::read_to_string(dir.join("particles.pvd")).unwrap();
    for (t, f) in out.frames() {
        assert!(
            pvd.contains(&format!("timestep=\"{}\" part=\"0\" file=\"{f}\"", drumdem::math::time_text(*t))),
            "{pvd}"
        );
    }

    // The drum surface: shell quads plus two end plates for a capped drum.
    let drum = Drum::capped(0.02, 0.03, 2.0);
    write_drum(dir.join("drum.vtp"), &drum, 0.5).unwrap();
    let (header, a) = read_vtp(&dir.join("drum.vtp"));
    assert!(header.contains("NumberOfPolys=\"1538\""), "96 x 16 quads + 2 plates");
    let pts = f64s(&a["Points"]);
    let vel = f64s(&a["surface_velocity"]);
    for (x, v) in pts.chunks(3).zip(vel.chunks(3)) {
        assert!(((x[0] * x[0] + x[1] * x[1]).sqrt() - 0.02).abs() < 1e-12);
        assert!((v[0] + 2.0 * x[1]).abs() < 1e-12 && (v[1] - 2.0 * x[0]).abs() < 1e-12);
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn frames_carry_the_turning_lifters_and_the_force_chains() {
    use drumdem::geometry::{LifterDrum, Lifters};
    let dir = std::env::temp_dir().join(format!("drumdem-vtk-chains-{}", std::process::id()));
    let geometry = LifterDrum::new(Drum::periodic(0.03, 0.012, rpm(30.0)), Lifters::new(4, 0.006, 0.003));
    let mut sim = SimulationBuilder::new().geometry(geometry).fill(Fill::lattice(200)).threads(1).build().unwrap();
    let law = *sim.law();
    let out = drumdem::vtk::VtkOutput::new(&dir).unwrap().with_surface(geometry).with_contacts(law, geometry);
    let id = sim.attach(2000, out).unwrap();
    sim.run_steps(4000).unwrap();
    assert!(sim.observer::<drumdem::vtk::VtkOutput>(id).unwrap().error().is_none());
    for pvd in ["particles.pvd", "surface.pvd", "contacts.pvd"] {
        let s = std::fs::read_to_string(dir.join(pvd)).unwrap();
        assert_eq!(s.matches("<DataSet").count(), 3, "{pvd}: {s}");
    }
    // The lifters have turned between the first surface frame and the last.
    let first = std::fs::read(dir.join("surface_00000000.vtp")).unwrap();
    let last = std::fs::read(dir.join("surface_00004000.vtp")).unwrap();
    assert_ne!(first, last);
    // The settled bed's frame has lines, as many as the network has contacts.
    let net = drumdem::network::contact_network(sim.particles(), &law, &geometry);
    let text = String::from_utf8_lossy(&std::fs::read(dir.join("contacts_00004000.vtp")).unwrap()).into_owned();
    assert!(!net.is_empty() && text.contains(&format!("NumberOfLines=\"{}\"", net.len())), "{}", net.len());
    assert!(text.contains("<CellData>") && text.contains("Name=\"normal_force\""));
    std::fs::remove_dir_all(&dir).unwrap();
}
