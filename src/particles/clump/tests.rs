//! Clump templates against closed forms: a lone sphere exact, the dimer's and trimer's union
//! against an exact 1-D integral of disks along the axis, the touching tetrahedron exact and
//! the overlapping one isotropic; the principal frame; refusals; invariance under a rigid
//! motion of the input.

use super::quadrature::{CELLS_PER_RADIUS, member_integrals};
use super::*;
use proptest::prelude::*;

fn sphere_volume(r: f64) -> f64 {
    4.0 / 3.0 * PI * r.powi(3)
}

fn rel(a: f64, b: f64) -> f64 {
    ((a - b) / b).abs()
}

/// Volume, axial and transverse moments (per unit density, about the centre) of the union
/// of equal spheres of radius `r` with centres on the z axis at `centres`, ascending.
///
/// The union is axisymmetric: its cut at height z is a disk of radius a(z), a(z)² = the
/// largest r² − (z − c_k)² (nested disks on one axis: the union is the largest). A disk of
/// radius a and thickness dz has volume π a² dz, moment about the axis π a⁴/2 dz, and about
/// a transverse axis through the origin π (a⁴/4 + a² z²) dz (its own a⁴/4 plus the parallel
/// axis term), so V = ∫ π a² dz, I_axis = ∫ π a⁴/2 dz, I_perp = ∫ π (a⁴/4 + a² z²) dz, with
/// the centre of mass at 0 when `centres` is symmetric. Between the kinks (midpoints of
/// neighbour centres) a² is a polynomial of degree 2 and the integrands of degree 4, so
/// composite Simpson with 2 × 4096 panels per piece is exact to round-off (its error term
/// is h⁴ × the fourth derivative, a constant: about 1e-16 relative here).
fn axisymmetric_union(r: f64, centres: &[f64]) -> (f64, f64, f64) {
    let a2 = |z: f64| centres.iter().map(|c| r * r - (z - c) * (z - c)).fold(0.0, f64::max);
    let mut edges = vec![centres[0] - r];
    edges.extend(centres.windows(2).map(|w| (w[0] + w[1]) / 2.0));
    edges.push(centres[centres.len() - 1] + r);
    let (mut v, mut ia, mut ip) = (0.0, 0.0, 0.0);
    for w in edges.windows(2) {
        let n = 8192;
        let h = (w[1] - w[0]) / n as f64;
        for k in 0..=n {
            let z = w[0] + k as f64 * h;
            let c = if k == 0 || k == n {
                1.0
            } else if k % 2 == 1 {
                4.0
            } else {
                2.0
            } * h
                / 3.0;
            let a = a2(z);
            v += c * PI * a;
            ia += c * PI * a * a / 2.0;
            ip += c * PI * (a * a / 4.0 + a * z * z);
        }
    }
    (v, ia, ip)
}

#[test]
fn a_lone_sphere_is_exact() {
    let r = 1.3e-3;
    let t = ClumpTemplate::sphere(r).unwrap();
    assert!(rel(t.volume(), sphere_volume(r)) < 1e-15);
    let m = t.mass(2500.0);
    for k in 0..3 {
        assert!(rel(t.principal_moments(2500.0)[k], 0.4 * m * r * r) < 1e-15);
    }
    assert_eq!(t.relative_error(), ERROR_FLOOR);
    assert_eq!(t.spheres()[0].offset, Vec3::zeros());
    assert_eq!((t.bounding_radius(), t.min_radius(), t.max_radius()), (r, r, r));
    assert!(rel(t.equivalent_radius(), r) < 1e-15);
    assert_eq!(t.input_rotation(), Quat::identity());
}

/// The grid alone (no members' closed forms) on a lone sphere: its error, printed, is what
/// the correction removes; it is no better than the bound at this resolution.
#[test]
fn the_bare_grid_on_a_sphere_measures_the_quadrature() {
    let r = 1.0;
    let s = [ClumpSphere::new(Vec3::zeros(), r)];
    for n in [64usize, 192, 512] {
        let (v, c, i) = grid_integrals(&s, n, n, false).central();
        let ev = rel(v, sphere_volume(r));
        let ei = (0..3).map(|k| rel(i[(k, k)], 0.4 * sphere_volume(r) * r * r)).fold(0.0, f64::max);
        eprintln!(
            "bare grid {n}x{n} on a sphere: volume error {ev:.2e}, moment error {ei:.2e}, |com| {:.1e}",
            c.norm()
        );
        assert!(ev < 20.0 / (n as f64).powf(1.5) && ei < 20.0 / (n as f64).powf(1.5));
    }
}

/// The constant the stated error rests on: the bare grid (no closed forms) at 128 to 130
/// cells per radius on two unit spheres, one at the box's corner and one at 160 places
/// against the grid (fractions of a cell): the largest relative error of the volume and of
/// the diagonal of the inertia tensor is below `GRID_ERROR`.
#[test]
fn the_bare_grid_error_bounds_the_correction() {
    let mut worst = 0.0f64;
    for k in 0..160 {
        let f = |a: f64| (k as f64 * a) % 1.0;
        let h = 1.0 / (CELLS_PER_RADIUS + 2.0 * f(0.569840));
        let far = vec3(2.5 + f(0.618034) * h, 2.5 + f(0.754878) * h, 0.3);
        let s = [ClumpSphere::new(Vec3::zeros(), 1.0), ClumpSphere::new(far, 1.0)];
        let (nx, ny) = (((far.x + 2.0) / h).round() as usize, ((far.y + 2.0) / h).round() as usize);
        let (vg, _, ig) = grid_integrals(&s, nx, ny, false).central();
        let (ve, _, ie) = member_integrals(&s).central();
        worst = worst.max(rel(vg, ve));
        for a in 0..3 {
            worst = worst.max(rel(ig[(a, a)], ie[(a, a)]));
        }
    }
    eprintln!(
        "bare grid at 128 to 130 cells per radius, 160 placements: worst relative error {worst:.2e} (bound {GRID_ERROR:e})"
    );
    assert!(worst <= GRID_ERROR);
}

#[test]
fn dimers_match_the_lens_formula_and_the_exact_disk_integral() {
    let r = 1e-3;
    for d_over_r in [0.0, 0.2, 0.5, 1.0, 1.5, 1.9, 2.0] {
        let d = d_over_r * r;
        let t = ClumpTemplate::dimer(r, d).unwrap();
        let lens = PI * (4.0 * r + d) * (2.0 * r - d).powi(2) / 12.0;
        let (v, ia, ip) = axisymmetric_union(r, &[-d / 2.0, d / 2.0]);
        assert!(rel(v, 2.0 * sphere_volume(r) - lens) < 1e-13, "the disk integral agrees with the lens formula");
        let m = t.principal_moments(1.0);
        let err = [rel(t.volume(), v), rel(m.x, ia), rel(m.y, ip), rel(m.z, ip)];
        let worst = err.iter().copied().fold(0.0, f64::max);
        eprintln!(
            "dimer d/r = {d_over_r}: errors {:?}, stated {:.2e}",
            err.map(|e| format!("{e:.2e}")),
            t.relative_error()
        );
        assert!(worst <= t.relative_error(), "d/r = {d_over_r}: {worst:e} > {:e}", t.relative_error());
        assert!(t.relative_error() <= GRID_ERROR);
        if d_over_r > 0.0 {
            assert!(m.x < m.y);
        }
    }
}

#[test]
fn trimers_match_the_exact_disk_integral() {
    let r = 2e-3;
    for d_over_r in [0.6, 1.2, 1.8] {
        let d = d_over_r * r;
        let t = ClumpTemplate::trimer(r, d).unwrap();
        let (v, ia, ip) = axisymmetric_union(r, &[-d, 0.0, d]);
        let m = t.principal_moments(1.0);
        let worst = [rel(t.volume(), v), rel(m.x, ia), rel(m.y, ip), rel(m.z, ip)].into_iter().fold(0.0, f64::max);
        eprintln!("trimer d/r = {d_over_r}: worst error {worst:.2e}, stated {:.2e}", t.relative_error());
        assert!(worst <= t.relative_error() && t.relative_error() <= GRID_ERROR);
    }
}

#[test]
fn a_tetrahedron_of_touching_spheres_is_exact_and_any_tetrahedron_is_isotropic() {
    let r = 1e-3;
    let edge = 2.0 * r;
    let t = ClumpTemplate::tetrahedron(r, edge).unwrap();
    // Four whole spheres; the corners lie R = edge √6 / 4 from the centre, and for the
    // tetrahedron Σ c cᵀ = (4R²/3) 𝟙, so about any axis n the members add 4 R² − 4R²/3.
    let m = sphere_volume(r);
    let big_r = edge * 6f64.sqrt() / 4.0;
    let exact = 4.0 * 0.4 * m * r * r + m * 8.0 * big_r * big_r / 3.0;
    assert!(rel(t.volume(), 4.0 * m) < 1e-14);
    for k in 0..3 {
        assert!(rel(t.principal_moments(1.0)[k], exact) < 1e-13, "{k}: {:?} against {exact}", t.principal_moments(1.0));
    }
    assert!(rel(t.bounding_radius(), big_r + r) < 1e-13);
    for edge_over_r in [0.5, 1.0, 1.5] {
        let t = ClumpTemplate::tetrahedron(r, edge_over_r * r).unwrap();
        let i = t.principal_moments(1.0);
        eprintln!(
            "tetrahedron edge/r = {edge_over_r}: moment spread {:.2e}, stated {:.2e}",
            rel(i.z, i.x),
            t.relative_error()
        );
        assert!(rel(i.z, i.x) <= 2.0 * t.relative_error());
        assert!(t.volume() < 4.0 * m);
    }
}

#[test]
fn the_principal_frame_has_the_centre_at_zero_and_no_products_of_inertia() {
    let given = ClumpTemplate::rock(1.0).unwrap();
    // The template's own spheres integrated again: centre 0 and a diagonal tensor, within the
    // error (a second quadrature, on a grid turned against the first).
    let s = given.spheres();
    let (nx, ny, _) = grid_size(s);
    let (v, c, i) = grid_integrals(s, nx, ny, true).central();
    let tol = 2.0 * given.relative_error();
    assert!(rel(v, given.volume()) <= tol);
    assert!(c.norm() <= tol * given.bounding_radius(), "{c}");
    let top = given.principal_moments(1.0).z;
    for (a, b) in [(0, 1), (0, 2), (1, 2)] {
        assert!(i[(a, b)].abs() <= tol * top, "I_{a}{b} = {}", i[(a, b)]);
    }
    for k in 0..3 {
        assert!(rel(i[(k, k)], given.principal_moments(1.0)[k]) <= tol);
    }
    let m = given.principal_moments(1.0);
    assert!(m.x < m.y && m.y < m.z);
    // The given spheres come back through the stored frame.
    let frame = given.input_rotation().to_rotation_matrix();
    assert!((frame.matrix().determinant() - 1.0).abs() < 1e-14, "right-handed");
    let raw = ClumpTemplate::rock(1.0).unwrap();
    assert_eq!(raw, given, "bitwise deterministic");
    let first = given.input_centre() + given.input_rotation() * s[0].offset;
    assert!(first.norm() < 1e-14, "the rock's first sphere was given at the origin: {first}");
}

#[test]
fn degenerate_moments_keep_the_given_frame() {
    // A sphere away from the origin: centred, frame unchanged.
    let t = ClumpTemplate::new("off", &[ClumpSphere::new(vec3(1.0, 2.0, 3.0), 0.5)]).unwrap();
    assert_eq!(t.spheres()[0].offset, Vec3::zeros());
    assert_eq!(t.input_centre(), vec3(1.0, 2.0, 3.0));
    // A dimer given along z (the grid's exact direction) or y: its axis becomes x, and its
    // other axes follow the given ones.
    for axis in [Vec3::y(), Vec3::z()] {
        let s = [ClumpSphere::new(-axis * 0.6e-3, 1e-3), ClumpSphere::new(axis * 0.6e-3, 1e-3)];
        let t = ClumpTemplate::new("d", &s).unwrap();
        let o = t.spheres()[1].offset;
        assert!((o.x - 0.6e-3).abs() < 1e-15 && o.y.abs() < 1e-15 && o.z.abs() < 1e-15, "{o}");
        assert_eq!(t, ClumpTemplate::new("d", &s).unwrap());
    }
    let t = ClumpTemplate::dimer(1e-3, 1e-3).unwrap();
    assert_eq!(t.input_rotation(), Quat::identity());
}

#[test]
fn scaling_and_equal_volumes() {
    let t = ClumpTemplate::trimer(1e-3, 1.5e-3).unwrap();
    let s = t.scaled(3.0).unwrap();
    assert!(rel(s.volume(), 27.0 * t.volume()) < 1e-15);
    assert!(rel(s.principal_moments(1.0).z, 243.0 * t.principal_moments(1.0).z) < 1e-15);
    assert!(rel(s.bounding_radius(), 3.0 * t.bounding_radius()) < 1e-15);
    let v = sphere_volume(2e-3);
    for shape in [t.clone(), ClumpTemplate::rock(1.0).unwrap(), ClumpTemplate::tetrahedron(1.0, 1.0).unwrap()] {
        let e = shape.with_volume(v).unwrap();
        assert!(rel(e.volume(), v) < 1e-14 && rel(e.equivalent_radius(), 2e-3) < 1e-14);
    }
    for bad in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        assert!(matches!(t.scaled(bad), Err(Error::InvalidClump { .. })));
        assert!(matches!(t.with_volume(bad), Err(Error::InvalidClump { .. })));
    }
    assert!(t.scaled(1e300).is_err(), "moments overflow");
}

#[test]
fn refusals_name_the_template_and_what_is_wrong() {
    let one = |o: Vec3, r: f64| ClumpSphere::new(o, r);
    let msg = |spheres: &[ClumpSphere]| ClumpTemplate::new("t", spheres).unwrap_err().to_string();
    assert!(msg(&[]).contains("no spheres"), "{}", msg(&[]));
    let m = msg(&[one(Vec3::zeros(), 1.0), one(vec3(f64::NAN, 0.0, 0.0), 1.0)]);
    assert!(m.starts_with("clump template `t`: sphere 1: offset") && m.contains("not finite"), "{m}");
    for r in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        assert!(msg(&[one(Vec3::zeros(), r)]).contains("radius"), "{r}");
    }
    let m = msg(&[one(Vec3::zeros(), 1.0), one(vec3(1.5, 0.0, 0.0), 1.0), one(vec3(5.0, 0.0, 0.0), 1.0)]);
    assert!(m.contains("sphere 2 neither touches nor overlaps"), "{m}");
    let line: Vec<ClumpSphere> = (0..65).map(|k| one(vec3(k as f64, 0.0, 0.0), 1.0)).collect();
    assert!(msg(&line).contains("65 spheres"), "{}", msg(&line));
    assert!(ClumpTemplate::new("t", &line[..64]).is_ok());
    assert!(ClumpTemplate::dimer(1.0, 2.1).is_err() && ClumpTemplate::dimer(1.0, 2.0).is_ok());
    assert!(ClumpTemplate::new("huge", &[one(Vec3::zeros(), 1e70)]).is_err(), "r⁵ overflows");
    assert!(ClumpTemplate::new("tiny", &[one(Vec3::zeros(), 1e-70)]).is_err(), "r⁵ underflows");
    // Text: the line is named, comments and blank lines are skipped.
    let err = |text: &str| ClumpTemplate::parse("p", text).unwrap_err().to_string();
    assert!(err("# c\n\n0 0 0 1\n0 0 1\n").contains("line 4: expected 4 numbers"), "{}", err("0 0 0 1\n0 0 1\n"));
    assert!(err("0 0 0 1\n\n1 x 0 1\n").contains("line 3: `x` is not a number"));
    assert!(err("0 0 0 -1\n").contains("line 1: sphere 0: radius"));
    assert!(
        err("0 0 0 1 # a\n9 0 0 1\n").contains("line 2: sphere 1 neither touches"),
        "{}",
        err("0 0 0 1\n9 0 0 1\n")
    );
    assert!(err("# nothing\n\n").contains("no spheres"));
    let many: String = (0..65).map(|k| format!("{} 0 0 1\n", k)).collect();
    assert!(err(&many).contains("line 65: more than 64 spheres"));
    let ok = ClumpTemplate::parse("p", "  -1 0 0 1  # left\n\t1 0 0 1\n").unwrap();
    let mut dimer = ClumpTemplate::dimer(1.0, 2.0).unwrap();
    dimer.name = "p".into();
    assert_eq!(ok, dimer);
}

#[test]
fn files_name_the_file_and_the_line() {
    let dir = std::env::temp_dir().join(format!("drumdem-clump-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let good = dir.join("peanut.txt");
    std::fs::write(&good, "0 0 0 1e-3\n1e-3 0 0 1e-3\n").unwrap();
    let t = ClumpTemplate::read(&good).unwrap();
    assert_eq!(t.name(), "peanut");
    let bad = dir.join("bad.txt");
    std::fs::write(&bad, "0 0 0 1e-3\n\n0 0 nan 1e-3\n").unwrap();
    let m = ClumpTemplate::read(&bad).unwrap_err().to_string();
    assert!(m.contains("bad.txt") && m.contains("line 3: sphere 1: offset"), "{m}");
    let missing = ClumpTemplate::read(&dir.join("none.txt")).unwrap_err();
    assert!(matches!(missing, Error::Io { .. }) && missing.to_string().contains("none.txt"));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn making_a_template_is_fast() {
    let start = std::time::Instant::now();
    let t = ClumpTemplate::rock(1e-3).unwrap();
    let rock = start.elapsed();
    let line: Vec<ClumpSphere> =
        (0..64).map(|k| ClumpSphere::new(vec3(k as f64 * 1.5e-3, (k % 3) as f64 * 1e-4, 0.0), 1e-3)).collect();
    let start = std::time::Instant::now();
    let long = ClumpTemplate::new("line", &line).unwrap();
    let sixty_four = start.elapsed();
    eprintln!(
        "rock: {rock:?} (stated error {:.1e}); 64 spheres in a line: {sixty_four:?} (stated error {:.1e})",
        t.relative_error(),
        long.relative_error()
    );
    assert!(rock.as_secs_f64() < 0.5 && sixty_four.as_secs_f64() < 2.0);
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(12))]
    /// A rigid motion of the given spheres changes neither the volume nor the moments
    /// (beyond the two templates' error bounds), and gives the same principal-frame shape.
    #[test]
    fn a_moved_template_has_the_same_mass_properties(
        axis in (-1.0f64..1.0, -1.0f64..1.0, -1.0f64..1.0), angle in 0.0f64..6.3,
        shift in (-1.0f64..1.0, -1.0f64..1.0, -1.0f64..1.0), shape in 0usize..3,
    ) {
        let base = match shape {
            0 => ClumpTemplate::rock(1e-3).unwrap(),
            1 => ClumpTemplate::trimer(1e-3, 1.4e-3).unwrap(),
            _ => ClumpTemplate::tetrahedron(1e-3, 1.2e-3).unwrap(),
        };
        let axis = vec3(axis.0, axis.1, axis.2);
        prop_assume!(axis.norm() > 0.1);
        let turn = Quat::from_axis_angle(&nalgebra::Unit::new_normalize(axis), angle);
        let moved: Vec<ClumpSphere> = base
            .spheres()
            .iter()
            .map(|s| ClumpSphere::new(turn * s.offset + vec3(shift.0, shift.1, shift.2), s.radius))
            .collect();
        let t = ClumpTemplate::new("moved", &moved).unwrap();
        let tol = base.relative_error() + t.relative_error() + 1e-12;
        prop_assert!(rel(t.volume(), base.volume()) <= tol);
        for k in 0..3 {
            prop_assert!(rel(t.principal_moments(1.0)[k], base.principal_moments(1.0)[k]) <= tol);
        }
        prop_assert!(rel(t.bounding_radius(), base.bounding_radius()) < 1e-4);
    }
}
