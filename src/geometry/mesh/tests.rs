use super::index::{Feature, Index};
use super::*;
use crate::geometry::{Capped, Drum, FreeSpace, Geometry, Periodic, WallClock, WallContact};
use crate::math::{Vec3, vec3};
use proptest::prelude::*;

fn contacts<G: Geometry>(g: &G, x: Vec3, r: f64, angle: f64) -> Vec<WallContact> {
    let mut out = Vec::new();
    g.wall_contacts(&x, r, &WallClock::new(0.0, angle), |c| out.push(c));
    out
}

/// A flat square mesh in the plane y = 0 over [-h, h]², `n` × `n` squares, two triangles each
/// (the diagonals alternating, so vertices are shared by 4, 6 or 8 triangles).
fn flat(n: usize, h: f64) -> TriangleMesh {
    let p = |i: usize, k: usize| vec3(-h + 2.0 * h * i as f64 / n as f64, 0.0, -h + 2.0 * h * k as f64 / n as f64);
    let mut t = Vec::new();
    for i in 0..n {
        for k in 0..n {
            let (a, b, c, d) = (p(i, k), p(i + 1, k), p(i + 1, k + 1), p(i, k + 1));
            if (i + k) % 2 == 0 {
                t.extend([[a, c, b], [a, d, c]]);
            } else {
                t.extend([[a, d, b], [b, d, c]]);
            }
        }
    }
    TriangleMesh::from_triangles("flat", &t).unwrap()
}

fn fixed(mesh: TriangleMesh) -> Meshed<FreeSpace> {
    Meshed::new(FreeSpace, MeshWall::new(mesh).unwrap().attached(Attachment::Fixed)).unwrap()
}

#[test]
fn a_triangle_meets_a_sphere_at_its_face_edge_and_vertex_as_the_closed_forms_say() {
    // The triangle (0,0,0), (1,0,0), (0,1,0) in the plane z = 0, normal +z.
    let (a, b, c) = (vec3(0.0, 0.0, 0.0), vec3(1.0, 0.0, 0.0), vec3(0.0, 1.0, 0.0));
    let g = fixed(TriangleMesh::from_triangles("one", &[[a, b, c]]).unwrap());
    let r = 0.1;
    // Face: above the interior, under it too (the wall is two-sided).
    for (x, n) in [(vec3(0.2, 0.3, 0.06), 1.0), (vec3(0.2, 0.3, -0.06), -1.0)] {
        let k = contacts(&g, x, r, 0.0);
        assert_eq!(k.len(), 1);
        assert!((k[0].overlap - (r - 0.06)).abs() < 1e-15);
        assert_eq!(k[0].normal, vec3(0.0, 0.0, n));
    }
    // Edge y = 0: the centre beside it at distance sqrt(0.05² + 0.04²).
    let x = vec3(0.5, -0.05, 0.04);
    let k = contacts(&g, x, r, 0.0);
    let d = (0.05f64 * 0.05 + 0.04 * 0.04).sqrt();
    assert_eq!(k.len(), 1);
    assert!((k[0].overlap - (r - d)).abs() < 1e-15);
    assert!((k[0].normal - vec3(0.0, -0.05, 0.04) / d).norm() < 1e-15);
    // Hypotenuse x + y = 1: distance from (0.55, 0.55, 0) is 0.1/√2.
    let k = contacts(&g, vec3(0.55, 0.55, 0.0), r, 0.0);
    assert_eq!(k.len(), 1);
    assert!((k[0].overlap - (r - 0.1 / 2f64.sqrt())).abs() < 1e-15);
    // Vertex (1, 0, 0).
    let x = vec3(1.05, -0.03, 0.02);
    let k = contacts(&g, x, r, 0.0);
    assert_eq!(k.len(), 1);
    assert!((k[0].overlap - (r - (x - b).norm())).abs() < 1e-15);
    assert!((k[0].normal - (x - b).normalize()).norm() < 1e-15);
    // Out of reach: none.
    assert!(contacts(&g, vec3(1.2, 0.0, 0.0), r, 0.0).is_empty());
    assert!(contacts(&g, vec3(0.2, 0.2, 0.1), r, 0.0).is_empty());
}

#[test]
fn a_sphere_over_a_flat_mesh_meets_it_once_as_it_would_a_flat_wall() {
    // Positions over face interiors, edges (grid lines and diagonals) and vertices.
    let g = fixed(flat(10, 0.05));
    let r = 0.004;
    let mut seen = [0usize; 3];
    let idx = Index::new(g.mesh().mesh(), 0.0, vec![0; g.mesh().mesh().triangles().len()]);
    for i in 0..=200 {
        for &(y, z) in &[(0.003, 0.0), (0.0021, 0.01), (0.0035, -0.0123)] {
            let x = vec3(-0.045 + 0.09 * i as f64 / 200.0, y, z + 0.0002 * i as f64);
            let k = contacts(&g, x, r, 0.0);
            assert_eq!(k.len(), 1, "{} contacts at {x:?}", k.len());
            assert!((k[0].overlap - (r - y)).abs() <= 1e-18, "overlap {} at {x:?}", k[0].overlap);
            assert!((k[0].normal - vec3(0.0, 1.0, 0.0)).norm() <= 1e-15, "normal {:?}", k[0].normal);
            let h = idx.query_all(&x, r);
            match h[0].feature {
                Feature::Face => seen[0] += 1,
                Feature::Edge(..) => seen[1] += 1,
                Feature::Vertex(_) => seen[2] += 1,
            }
        }
    }
    // Exactly over a vertex (4, 6 or 8 triangles share it) and over an edge.
    for x in [vec3(0.0, 0.002, 0.0), vec3(0.01, 0.002, 0.02), vec3(0.01, 0.002, 0.015), vec3(0.005, 0.002, 0.005)] {
        let k = contacts(&g, x, r, 0.0);
        assert_eq!(k.len(), 1, "{} contacts at {x:?}", k.len());
        assert!((k[0].overlap - (r - 0.002)).abs() <= 1e-18);
    }
    assert!(seen[0] > 0, "the path crosses faces: {seen:?}");
}

#[test]
fn a_sphere_in_a_concave_corner_meets_both_faces_and_over_a_convex_ridge_one() {
    // Floor y = 0 (x in [-1, 1]) and a wall x = 0 rising from it (y in [0, 1]): an L.
    let t = |p: [Vec3; 4]| [[p[0], p[1], p[2]], [p[0], p[2], p[3]]];
    let floor_left = t([vec3(-1.0, 0.0, -1.0), vec3(0.0, 0.0, -1.0), vec3(0.0, 0.0, 1.0), vec3(-1.0, 0.0, 1.0)]);
    let floor_right = t([vec3(0.0, 0.0, -1.0), vec3(1.0, 0.0, -1.0), vec3(1.0, 0.0, 1.0), vec3(0.0, 0.0, 1.0)]);
    let wall = t([vec3(0.0, 0.0, -1.0), vec3(0.0, 1.0, -1.0), vec3(0.0, 1.0, 1.0), vec3(0.0, 0.0, 1.0)]);
    let corner: Vec<_> = floor_left.iter().chain(&floor_right).chain(&wall).copied().collect();
    let g = fixed(TriangleMesh::from_triangles("corner", &corner).unwrap());
    assert_eq!(g.mesh().patches(), 2, "floor and wall");
    let r = 0.1;
    // In the corner on the right of the wall: the floor and the wall.
    let k = contacts(&g, vec3(0.08, 0.09, 0.0), r, 0.0);
    assert_eq!(k.len(), 2);
    let mut o: Vec<f64> = k.iter().map(|c| c.overlap).collect();
    o.sort_by(f64::total_cmp);
    assert!((o[0] - 0.01).abs() < 1e-15 && (o[1] - 0.02).abs() < 1e-15, "{o:?}");
    // Over the wall's top edge (a convex ridge: the wall is a fin): one contact, at the edge.
    let x = vec3(0.03, 1.04, 0.0);
    let k = contacts(&g, x, r, 0.0);
    assert_eq!(k.len(), 1);
    assert!((k[0].overlap - (r - 0.05)).abs() < 1e-15);
    // Beside the fin's face near the top: the face only.
    let k = contacts(&g, vec3(0.05, 0.95, 0.3), r, 0.0);
    assert_eq!(k.len(), 1);
    assert!((k[0].overlap - 0.05).abs() < 1e-15);
}

#[test]
fn the_grid_finds_what_a_search_of_every_triangle_finds() {
    let mesh = TriangleMesh::cylinder(0.05, 0.03, 64, 7).unwrap();
    // Without a pad (cells of a triangle's size), and padded for spheres up to 3 mm (smaller
    // spheres need one cell, larger ones several).
    let one = vec![0u16; mesh.triangles().len()];
    for idx in [Index::new(&mesh, 0.0, one.clone()), Index::new(&mesh, 0.003, one.clone())] {
        proptest!(ProptestConfig::with_cases(2000), |(rho in 0.040f64..0.052, th in 0.0f64..6.3, z in -0.002f64..0.032, r in 0.0005f64..0.006)| {
            let x = vec3(rho * th.cos(), rho * th.sin(), z);
            let mut grid = Vec::new();
            idx.query(&x, r, |h| grid.push(*h));
            prop_assert_eq!(grid, idx.query_all(&x, r));
        });
    }
}

#[test]
fn a_meshed_cylinder_meets_a_sphere_once_at_the_facets_closed_form_and_turns_with_the_shell() {
    let (big_r, n) = (0.05, 96u32);
    let drum = Drum::periodic(big_r, 0.03, 1.0);
    let g =
        Meshed::new(DrumEnds::new(drum), MeshWall::new(TriangleMesh::cylinder(big_r, 0.03, n, 5).unwrap()).unwrap())
            .unwrap();
    let apothem = big_r * (std::f64::consts::PI / f64::from(n)).cos();
    let r = 0.0015;
    for angle in [0.0, 0.3, 2.0] {
        // A facet's midline, turned with the shell: distance from the centre to the plane.
        let phi = angle + std::f64::consts::PI / f64::from(n);
        for z in [0.0, 1e-9, 0.0031, 0.015, 0.03 - 1e-9] {
            let x = vec3((apothem - 0.001) * phi.cos(), (apothem - 0.001) * phi.sin(), z);
            let k = contacts(&g, x, r, angle);
            assert_eq!(k.len(), 1, "{} contacts at z = {z}, angle {angle}", k.len());
            assert!((k[0].overlap - (r - 0.001)).abs() < 1e-12, "overlap {}", k[0].overlap);
            assert!((k[0].normal + vec3(phi.cos(), phi.sin(), 0.0)).norm() < 1e-12);
            // The wall moves with the shell (Ω = 1 rad/s): Ω ẑ × the contact point.
            let p = x - k[0].normal * 0.001;
            assert!((k[0].wall_velocity - vec3(-p.y, p.x, 0.0)).norm() < 1e-12);
        }
    }
}

#[test]
fn stl_round_trips_and_bad_files_are_refused_naming_the_triangle() {
    let dir = std::env::temp_dir().join(format!("drumdem-mesh-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let mesh = TriangleMesh::cylinder(0.05, 0.03, 12, 2).unwrap();
    mesh.write_stl_ascii(dir.join("a.stl")).unwrap();
    let back = TriangleMesh::read_stl(dir.join("a.stl")).unwrap();
    assert_eq!(back.triangles().len(), mesh.triangles().len());
    for t in 0..mesh.triangles().len() {
        assert_eq!(back.corners(t), mesh.corners(t));
    }
    mesh.write_stl(dir.join("b.stl")).unwrap();
    let bin = TriangleMesh::read_stl(dir.join("b.stl")).unwrap();
    for t in 0..mesh.triangles().len() {
        assert_eq!(bin.corners(t), mesh.corners(t).map(|q| q.map(|c| f64::from(c as f32))));
    }
    let refused = |text: &str| TriangleMesh::parse_stl("t.stl", text.as_bytes()).unwrap_err().to_string();
    let facet = |v: &str| format!("facet normal 0 0 1\nouter loop\n{v}\nendloop\nendfacet\n");
    let good = facet("vertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0");
    assert!(refused("solid empty\nendsolid empty\n").contains("no triangles"));
    let e = refused(&format!("solid x\n{good}{}endsolid\n", facet("vertex 0 0 0\nvertex 1 0 0\nvertex 2 0 0")));
    assert!(e.contains("triangle 1") && e.contains("degenerate"), "{e}");
    let e = refused(&format!("solid x\n{}endsolid\n", facet("vertex 0 0 0\nvertex NaN 0 0\nvertex 0 1 0")));
    assert!(e.contains("triangle 0") && e.contains("not finite"), "{e}");
    let e = refused(&format!("solid x\n{}endsolid\n", facet("vertex 0 0 0\nvertex 1 0\nvertex 0 1 0")));
    assert!(e.contains("three coordinates") && e.contains("line 5"), "{e}");
    assert!(refused("solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\n").contains("ends inside a facet"));
    assert!(refused("not an stl").contains("not an STL file"));
    let e = TriangleMesh::read_stl(dir.join("missing.stl")).unwrap_err();
    assert_eq!(e.io_kind(), Some(std::io::ErrorKind::NotFound));
    assert!(mesh.clone().scaled(-1.0).is_err() && mesh.clone().scaled(f64::NAN).is_err());
    assert!(TriangleMesh::cylinder(0.05, 0.03, 2, 1).is_err());
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_mesh_outside_the_drum_or_with_too_many_patches_is_refused() {
    let drum = DrumEnds::new(Drum::capped(0.05, 0.03, 1.0));
    let big = MeshWall::new(TriangleMesh::cylinder(0.06, 0.03, 12, 1).unwrap()).unwrap();
    let e = Meshed::new(drum, big).unwrap().validate(0.001, 0.003).unwrap_err().to_string();
    assert!(e.contains("outside the container") && e.contains("triangle"), "{e}");
    let long = MeshWall::new(TriangleMesh::cylinder(0.05, 0.04, 12, 1).unwrap()).unwrap();
    assert!(Meshed::new(drum, long).unwrap().validate(0.001, 0.003).is_err());
    let fits = MeshWall::new(TriangleMesh::cylinder(0.05, 0.03, 12, 1).unwrap()).unwrap();
    Meshed::new(drum, fits).unwrap().validate(0.001, 0.003).unwrap();
    // A 12-facet cylinder at a feature angle of 20° (its facets turn by 30°): 12 patches;
    // 70 facets at 1°: more than the 64 history slots.
    assert_eq!(
        MeshWall::with_feature_angle(TriangleMesh::cylinder(0.05, 0.03, 12, 1).unwrap(), 20.0).unwrap().patches(),
        12
    );
    let many = MeshWall::with_feature_angle(TriangleMesh::cylinder(0.05, 0.03, 70, 1).unwrap(), 1.0).unwrap();
    assert!(Meshed::new(drum, many).unwrap_err().to_string().contains("raise the feature angle"));
    assert!(MeshWall::with_feature_angle(TriangleMesh::cylinder(0.05, 0.03, 12, 1).unwrap(), 0.0).is_err());
    let _ = Capped;
    let _ = Periodic;
}
