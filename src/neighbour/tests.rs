// The cell list with Verlet skin finds exactly the pairs an O(N²) search finds, with and
// without periodic wrap, and keeps contact history across rebuilds; the engine's touching
// test (`touching_pairs`, scalar and AVX-512 paths) agrees with the definition.

use super::{NeighbourList, brute_force_pairs};
use crate::geometry::{Capped, Drum, FreeSpace, Geometry, Periodic};
use crate::math::{Vec3, vec3};
use proptest::prelude::*;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn random_cloud<G: Geometry>(g: &G, n: usize, seed: u64, radius: f64, length: f64) -> (Vec<Vec3>, Vec<f64>) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut x = Vec::new();
    let mut r = Vec::new();
    while x.len() < n {
        let p =
            vec3(rng.random_range(-radius..radius), rng.random_range(-radius..radius), rng.random_range(0.0..length));
        if g.contains(&p) {
            x.push(p);
            r.push(rng.random_range(1.4e-3..1.6e-3));
        }
    }
    (x, r)
}

fn check<G: Geometry>(g: &G, x: &[Vec3], r: &[f64], skin: f64) {
    let mut nl = NeighbourList::new(skin);
    let mut hist: Vec<()> = Vec::new();
    nl.rebuild(g, x, x, r, &mut hist);
    let mut got: Vec<(u32, u32)> = nl.pairs().collect();
    got.sort();
    let want = brute_force_pairs(g, x, r, skin);
    assert_eq!(got, want, "cell list and brute force disagree");
    assert_eq!(hist.len(), nl.len());
    check_cell_ordered(g, x, r, skin);
}

/// The same cloud after reordering by cell, as the simulation does at each rebuild: the list
/// takes its half-stencil path, and must still match brute force, rows in ascending order.
fn check_cell_ordered<G: Geometry>(g: &G, x: &[Vec3], r: &[f64], skin: f64) {
    let mut nl = NeighbourList::new(skin);
    let order = nl.cell_order(g, x, r);
    let xs: Vec<Vec3> = order.iter().map(|&k| x[k as usize]).collect();
    let rs: Vec<f64> = order.iter().map(|&k| r[k as usize]).collect();
    let mut hist: Vec<()> = Vec::new();
    nl.rebuild(g, &xs, &xs, &rs, &mut hist);
    // Storage order, unsorted: brute force lists (i, j) row by row with j ascending.
    let got: Vec<(u32, u32)> = nl.pairs().collect();
    assert_eq!(got, brute_force_pairs(g, &xs, &rs, skin), "cell-ordered list and brute force disagree");
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(24))]

    #[test]
    fn periodic_drum_matches_brute_force(seed in 0u64..10_000, n in 50usize..800) {
        let g = Drum::periodic(0.02, 0.03, 0.0);
        let (x, r) = random_cloud(&g, n, seed, 0.02, 0.03);
        check(&g, &x, &r, 3e-4);
    }

    #[test]
    fn capped_drum_matches_brute_force(seed in 0u64..10_000, n in 50usize..800) {
        let g = Drum::capped(0.02, 0.03, 0.0);
        let (x, r) = random_cloud(&g, n, seed, 0.02, 0.03);
        check(&g, &x, &r, 3e-4);
    }

    #[test]
    fn free_space_matches_brute_force(seed in 0u64..10_000, n in 2usize..400) {
        let (x, r) = random_cloud(&FreeSpace, n, seed, 0.01, 0.02);
        check(&FreeSpace, &x, &r, 1e-3);
    }

    #[test]
    fn short_periodic_cell_matches_brute_force(seed in 0u64..10_000, n in 10usize..200) {
        // Fewer than three cells along the axis: the stencil must not count a cell twice.
        let g = Drum::periodic(0.01, 0.0075, 0.0);
        let (x, r) = random_cloud(&g, n, seed, 0.01, 0.0075);
        check(&g, &x, &r, 3e-4);
    }
}

#[test]
fn pairs_across_the_seam_are_found() {
    let g: Drum<Periodic> = Drum::periodic(0.02, 0.03, 0.0);
    let x = vec![vec3(0.0, 0.0, 0.0005), vec3(0.0, 0.0, 0.0295)];
    let r = vec![1.5e-3, 1.5e-3];
    let mut nl = NeighbourList::new(3e-4);
    let mut hist: Vec<()> = Vec::new();
    nl.rebuild(&g, &x, &x, &r, &mut hist);
    assert_eq!(nl.pairs().collect::<Vec<_>>(), vec![(0, 1)]);
    let c: Drum<Capped> = Drum::capped(0.02, 0.03, 0.0);
    nl.rebuild(&c, &x, &x, &r, &mut hist);
    assert!(nl.is_empty());
}

#[test]
fn history_survives_rebuild() {
    let g = Drum::periodic(0.02, 0.03, 0.0);
    let (x, r) = random_cloud(&g, 400, 3, 0.02, 0.03);
    let mut nl = NeighbourList::new(3e-4);
    let mut hist: Vec<u64> = Vec::new();
    nl.rebuild(&g, &x, &x, &r, &mut hist);
    // Tag every pair with a value derived from its members.
    let tags: Vec<u64> = nl.pairs().map(|(i, j)| (i as u64) << 32 | j as u64).collect();
    hist.copy_from_slice(&tags);
    // Shift every particle a little (wrapping z) and rebuild: surviving pairs keep their tag.
    let moved: Vec<Vec3> = x
        .iter()
        .map(|p| {
            let mut im = 0;
            let z = g.wrap(p.z + 1e-4, &mut im);
            vec3(p.x * 0.999, p.y, z)
        })
        .collect();
    let before: std::collections::HashSet<(u32, u32)> = nl.pairs().collect();
    nl.rebuild(&g, &moved, &moved, &r, &mut hist);
    // Every pair listed before and after keeps its tag; every new pair starts from zero.
    let (mut kept, mut new) = (0, 0);
    for ((i, j), h) in nl.pairs().zip(&hist) {
        if before.contains(&(i, j)) {
            assert_eq!(*h, (i as u64) << 32 | j as u64, "pair ({i}, {j}) lost its history");
            kept += 1;
        } else {
            assert_eq!(*h, 0, "new pair ({i}, {j}) has a history");
            new += 1;
        }
    }
    // The move keeps most pairs: a history lost in bulk would show above, pair by pair.
    assert!(kept > before.len() / 2, "only {kept} of {} pairs survived the move ({new} new)", before.len());
}

/// The drum, with its minimum image reported as `Custom`: the engine then tests pairs with
/// `min_image` itself, pair by pair.
#[derive(Debug, Clone)]
struct Opaque(Drum<Periodic>);

impl Geometry for Opaque {
    fn period(&self) -> Option<f64> {
        self.0.period()
    }
    fn min_image(&self, d: Vec3) -> Vec3 {
        self.0.min_image(d)
    }
    fn wrap(&self, z: f64, image: &mut i32) -> f64 {
        self.0.wrap(z, image)
    }
    fn wall_contacts(&self, x: &Vec3, r: f64, t: &crate::WallClock, f: impl FnMut(crate::WallContact)) {
        self.0.wall_contacts(x, r, t, f)
    }
    fn bounds(&self) -> Option<crate::geometry::Aabb> {
        self.0.bounds()
    }
    fn validate(&self, r_max: f64, cutoff: f64) -> crate::Result<()> {
        self.0.validate(r_max, cutoff)
    }
    fn contains(&self, x: &Vec3) -> bool {
        self.0.contains(x)
    }
    fn lattice_sites(&self, spacing: f64, r_max: f64, gravity: &Vec3) -> Option<Vec<Vec3>> {
        self.0.lattice_sites(spacing, r_max, gravity)
    }
}

/// `touching_pairs` over the block `lo..hi` of a listed cloud against the definition:
/// every pair whose first member is in the block, kept when it touches or when its second
/// member lies past the block.
fn check_touching_pairs<G: Geometry>(g: &G, x: &[Vec3], r: &[f64], lo: usize, hi: usize) -> usize {
    // A law with a reach: the pairs within it (the AVX-512 path adds it as the scalar one).
    check_pairs_within(g, x, r, lo, hi, 2e-4);
    check_pairs_within(g, x, r, lo, hi, 0.0)
}

/// [`check_touching_pairs`] for a law whose reach is `reach` (> 0) or that has none (0).
fn check_pairs_within<G: Geometry>(g: &G, x: &[Vec3], r: &[f64], lo: usize, hi: usize, reach: f64) -> usize {
    use crate::contact::kernel::within_reach;
    use crate::engine::{touching, touching_pairs};
    let mut nl = NeighbourList::new(6e-4);
    let mut hist: Vec<()> = Vec::new();
    nl.rebuild(g, x, x, r, &mut hist);
    let range = nl.row_start(lo)..nl.row_start(hi);
    let (first, second) = (&nl.first()[range.clone()], &nl.second()[range.clone()]);
    let want: Vec<u32> = (0..first.len())
        .filter(|&q| {
            let (i, j) = (first[q] as usize, second[q] as usize);
            let d = g.min_image(x[i] - x[j]);
            j >= hi || if reach > 0.0 { within_reach(&d, r[i], r[j], reach) } else { touching(&d, r[i], r[j]) }
        })
        .map(|q| (q + 7) as u32)
        .collect();
    // Three values already in the output, which must survive.
    let mut out = vec![u32::MAX; 3 + first.len()];
    out[..3].copy_from_slice(&[1, 2, 3]);
    let may_cross = second.iter().any(|&j| j as usize >= hi);
    let (xb, rb) = (&x[lo..hi], &r[lo..hi]);
    let kept = if reach > 0.0 {
        touching_pairs::<G, true>(g, first, second, lo, xb, rb, reach, may_cross, 7, &mut out, 3)
    } else {
        touching_pairs::<G, false>(g, first, second, lo, xb, rb, f64::NAN, may_cross, 7, &mut out, 3)
    };
    assert_eq!(&out[..3], &[1, 2, 3]);
    assert_eq!(&out[3..kept], &want[..], "touching pairs of block {lo}..{hi}");
    want.len()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(24))]

    #[test]
    fn touching_pairs_match_the_definition(seed in 0u64..10_000, n in 20usize..900, cut in 0.0f64..1.0) {
        // A dense cloud (many touching pairs, many across the seam) in a short periodic
        // drum, a capped one, and the periodic one behind an opaque minimum image (the
        // scalar path); blocks from the whole cloud down to a slice with cross pairs.
        let p = Drum::periodic(0.012, 0.02, 0.0);
        let (x, r) = random_cloud(&p, n, seed, 0.012, 0.02);
        let lo = ((n as f64 * cut * 0.5) as usize).min(n - 1);
        let hi = (lo + 1 + (n as f64 * (1.0 - cut)) as usize).min(n);
        let touching = check_touching_pairs(&p, &x, &r, 0, n);
        prop_assert!(n < 200 || touching > 0);
        check_touching_pairs(&p, &x, &r, lo, hi);
        check_touching_pairs(&Opaque(p), &x, &r, 0, n);
        check_touching_pairs(&Opaque(p), &x, &r, lo, hi);
        let c = Drum::capped(0.012, 0.02, 0.0);
        check_touching_pairs(&c, &x, &r, 0, n);
        check_touching_pairs(&c, &x, &r, lo, hi);
    }
}

/// The pairs of `first`/`second` that `touching_pairs` keeps for the block `lo..lo + x.len()`.
fn kept_pairs<G: Geometry>(g: &G, first: &[u32], second: &[u32], lo: usize, x: &[Vec3], r: &[f64]) -> Vec<u32> {
    let mut out = vec![0; first.len()];
    let kept = crate::engine::touching_pairs::<G, false>(g, first, second, lo, x, r, f64::NAN, true, 0, &mut out, 0);
    out.truncate(kept);
    out
}

/// Hand-built hard cases, through the vectorised path (on a CPU with AVX-512F) and the
/// scalar one (the same drum behind an opaque minimum image), against the definition:
/// exact contact (|d| = r_i + r_j, not touching), NaN positions, separations of exactly
/// ±L/2 along the axis, a separation whose squared length rounds across (r_i + r_j)² in one
/// summation order and not in the other, cross-block pairs, and a run that is not a whole
/// number of 16-pair groups.
#[test]
fn touching_pairs_hard_cases_agree_across_paths() {
    use crate::engine::touching;
    let l = 0.02;
    let drum = Drum::periodic(0.01, l, 0.0);
    let mut x = vec![vec3(0.0, 0.0, 0.0)];
    let mut r = vec![1.0e-3];
    let mut pairs: Vec<(u32, u32)> = Vec::new();
    let mut add = |x: &mut Vec<Vec3>, r: &mut Vec<f64>, a: Vec3, b: Vec3, ra: f64, rb: f64| {
        x.push(a);
        r.push(ra);
        x.push(b);
        r.push(rb);
        let n = x.len() as u32;
        pairs.push((n - 2, n - 1));
    };
    // |d| = r_i + r_j exactly: d = (3, 4, 0) / 1024, radii 2.5 / 1024.
    let u = 1.0 / 1024.0;
    add(&mut x, &mut r, vec3(3.0 * u, 4.0 * u, 0.005), vec3(0.0, 0.0, 0.005), 2.5 * u, 2.5 * u);
    // The same, one ulp closer: touching.
    add(
        &mut x,
        &mut r,
        vec3(3.0 * u, 4.0 * u, 0.005),
        vec3(0.0, 0.0, 0.005),
        2.5 * u,
        f64::from_bits((2.5 * u).to_bits() + 1),
    );
    // NaN positions.
    add(&mut x, &mut r, vec3(f64::NAN, 0.0, 0.005), vec3(0.0, 0.0, 0.005), 1e-3, 1e-3);
    add(&mut x, &mut r, vec3(0.0, 0.0, f64::NAN), vec3(0.0, 0.0, 0.005), 1e-3, 1e-3);
    // Axial separations of exactly +L/2 and -L/2 (no shift; the shifted image would have
    // the same length, so this only checks that nothing else changes), and just past them
    // (shifted).
    for (za, zb) in [(0.5 * l, 0.0), (0.0, 0.5 * l), (0.5 * l + 1e-9, 0.0), (0.0, 0.5 * l + 1e-9)] {
        add(&mut x, &mut r, vec3(0.0, 0.0, za), vec3(0.0, 0.0, zb), 0.25 * l, 0.25 * l);
        add(&mut x, &mut r, vec3(0.0, 0.0, za), vec3(1e-4, 0.0, zb), 0.25 * l, 0.25 * l);
    }
    // A separation for which (x² + y²) + z² and x² + (y² + z²) differ, with (r_i + r_j)²
    // equal to the larger of the two: only the right order decides it.
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let mut found = 0;
    while found < 4 {
        let d = vec3(rng.random_range(1e-4..2e-3), rng.random_range(1e-4..2e-3), rng.random_range(1e-4..2e-3));
        let (a, b) = ((d.x * d.x + d.y * d.y) + d.z * d.z, d.x * d.x + (d.y * d.y + d.z * d.z));
        let s = a.max(b).sqrt();
        if a != b && s * s == a.max(b) {
            add(&mut x, &mut r, d, vec3(0.0, 0.0, 0.0), 0.5 * s, 0.5 * s);
            found += 1;
        }
    }
    // Random pairs among all of the above and a few more, to fill whole and partial groups.
    for _ in 0..40 {
        x.push(vec3(rng.random_range(-2e-3..2e-3), rng.random_range(-2e-3..2e-3), rng.random_range(0.0..l)));
        r.push(rng.random_range(5e-4..2e-3));
    }
    let n = x.len() as u32;
    for _ in 0..45 {
        let i = rng.random_range(0..n - 1);
        pairs.push((i, rng.random_range(i + 1..n)));
    }
    pairs.sort();
    let (first, second): (Vec<u32>, Vec<u32>) = pairs.iter().copied().unzip();
    assert!(first.len() % 16 != 0 && first.len() > 48, "whole groups and a tail");
    if std::arch::is_x86_feature_detected!("avx512f") {
        eprintln!("AVX-512F present: the vectorised path is compared with the scalar one");
    } else {
        eprintln!("no AVX-512F: only the scalar path runs here");
    }
    // The whole set as one block, then a block that leaves the last particles out (their
    // pairs become cross-block pairs and always pass).
    for hi in [x.len(), x.len() - 20] {
        let lo = 0;
        let rows: Vec<usize> = (0..first.len()).filter(|&q| (first[q] as usize) < hi).collect();
        let (f, s2): (Vec<u32>, Vec<u32>) = rows.iter().map(|&q| (first[q], second[q])).unzip();
        let want: Vec<u32> = (0..f.len() as u32)
            .filter(|&q| {
                let (i, j) = (f[q as usize] as usize, s2[q as usize] as usize);
                j >= hi || touching(&drum.min_image(x[i] - x[j]), r[i], r[j])
            })
            .collect();
        let vector = kept_pairs(&drum, &f, &s2, lo, &x[..hi], &r[..hi]);
        let scalar = kept_pairs(&Opaque(drum), &f, &s2, lo, &x[..hi], &r[..hi]);
        assert_eq!(scalar, want, "scalar path, block 0..{hi}");
        assert_eq!(vector, want, "vectorised path, block 0..{hi}");
        let capped = Drum::capped(0.01, l, 0.0);
        let want_capped: Vec<u32> = (0..f.len() as u32)
            .filter(|&q| {
                let (i, j) = (f[q as usize] as usize, s2[q as usize] as usize);
                j >= hi || touching(&capped.min_image(x[i] - x[j]), r[i], r[j])
            })
            .collect();
        assert_eq!(kept_pairs(&capped, &f, &s2, lo, &x[..hi], &r[..hi]), want_capped, "capped drum, block 0..{hi}");
    }
}

/// A second particle before the block is a broken list: both paths refuse it.
#[test]
#[should_panic(expected = "before the block")]
fn touching_pairs_refuse_a_second_particle_before_the_block_vectorised() {
    let drum = Drum::periodic(0.01, 0.02, 0.0);
    let x = vec![vec3(0.0, 0.0, 0.01); 40];
    let r = vec![1e-3; 40];
    // Block 10..50 (x holds its 40 particles); pair 5 names particle 3.
    let first: Vec<u32> = (10..42).collect();
    let mut second: Vec<u32> = (11..43).collect();
    second[5] = 3;
    kept_pairs(&drum, &first, &second, 10, &x, &r);
}

/// As above, through the scalar path.
#[test]
#[should_panic(expected = "before the block")]
fn touching_pairs_refuse_a_second_particle_before_the_block_scalar() {
    let drum = Opaque(Drum::periodic(0.01, 0.02, 0.0));
    let x = vec![vec3(0.0, 0.0, 0.01); 40];
    let r = vec![1e-3; 40];
    let first: Vec<u32> = (10..42).collect();
    let mut second: Vec<u32> = (11..43).collect();
    second[5] = 3;
    second[6] = 60;
    kept_pairs(&drum, &first, &second, 10, &x, &r);
}

#[test]
fn a_huge_container_gets_a_grid_within_the_cell_budget() {
    // 2e4 m across in 3 mm cells: the first tries' cell counts overflow usize (in debug
    // builds a panic, in release a wrap that could pass as a small grid).
    let bounds = crate::geometry::Aabb { min: vec3(-1e4, -1e4, 0.0), max: vec3(1e4, 1e4, 1e4) };
    let g = super::Grid::new(bounds, 3e-3, false, 1000);
    let total = g.dims.iter().try_fold(1usize, |a, &d| a.checked_mul(d));
    assert!(total.is_some_and(|t| (1..=1000).contains(&t)), "{:?}", g.dims);
}

#[test]
fn a_reordered_pair_keeps_its_history_from_its_new_first_particle() {
    // A cloud, its pairs each given a spring s(a, b) = (a, b, 1) from the first particle a's
    // side; the particles reversed in order (the permutation a spatial sort can make) and
    // the list rebuilt: every surviving pair has its first particle's view of the spring,
    // that is −s when the old pair had the particles the other way round.
    let g = Drum::periodic(0.02, 0.03, 0.0);
    let (x, r) = random_cloud(&g, 400, 5, 0.02, 0.03);
    let n = x.len();
    let mut nl = NeighbourList::new(3e-4);
    let mut hist: Vec<Vec3> = Vec::new();
    nl.rebuild(&g, &x, &x, &r, &mut hist);
    let spring = |a: u32, b: u32| vec3(f64::from(a), f64::from(b), 1.0);
    let springs: Vec<Vec3> = nl.pairs().map(|(i, j)| spring(i, j)).collect();
    hist.copy_from_slice(&springs);
    // New index k holds old particle n − 1 − k.
    let previous: Vec<u32> = (0..n as u32).rev().collect();
    let xr: Vec<Vec3> = previous.iter().map(|&o| x[o as usize]).collect();
    let rr: Vec<f64> = previous.iter().map(|&o| r[o as usize]).collect();
    nl.rebuild_reordered(&g, &xr, &xr, &rr, &[], &mut hist, &mut Vec::new(), Some(&previous), |h: Vec3| -h);
    let mut reversed = 0;
    for ((i, j), h) in nl.pairs().zip(&hist) {
        let (pi, pj) = (previous[i as usize], previous[j as usize]);
        // Every pair is reversed by this permutation.
        assert!(pi > pj);
        assert_eq!(*h, -spring(pj, pi), "pair ({i}, {j}), old ({pj}, {pi})");
        reversed += 1;
    }
    assert!(reversed > 100, "{reversed} pairs");
}
