//! Unit tests of the particle storage and the fills.

use crate::math::permute_chunks;
use rand::SeedableRng;
use rand::seq::SliceRandom;

/// The in-place permutation equals the gather `new[k] = old[order[k]]`, for single
/// values and for chunks, on random permutations (and the identity, and one cycle).
#[test]
fn in_place_permutation_is_the_gather() {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
    for n in [0usize, 1, 2, 3, 64, 65, 1000] {
        for chunk in [1usize, 3] {
            let mut orders: Vec<Vec<u32>> =
                vec![(0..n as u32).collect(), (0..n as u32).map(|k| (k + 1) % n.max(1) as u32).collect()];
            let mut r: Vec<u32> = (0..n as u32).collect();
            r.shuffle(&mut rng);
            orders.push(r);
            for order in orders {
                let old: Vec<u64> = (0..(n * chunk) as u64).map(|x| x * 7 + 1).collect();
                let want: Vec<u64> =
                    order.iter().flat_map(|&o| old[o as usize * chunk..(o as usize + 1) * chunk].to_vec()).collect();
                let mut v = old.clone();
                permute_chunks(&mut v, &order, chunk);
                assert_eq!(v, want, "n {n}, chunk {chunk}");
            }
        }
    }
}
