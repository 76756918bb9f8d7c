//! Unit tests of the domain's slab arithmetic.

use super::wire::split;

#[test]
fn split_balances_and_keeps_a_layer_each() {
    assert_eq!(split(&[10, 10, 10, 10], 2), vec![(0, 2), (2, 4)]);
    // All in the last layer: the first ranks still get a layer each.
    assert_eq!(split(&[0, 0, 0, 40], 3), vec![(0, 2), (2, 3), (3, 4)]);
    assert_eq!(split(&[5; 7], 1), vec![(0, 7)]);
    // 31 particles in thirds: the running count first reaches 31/3 at layer 5 (14) and
    // 62/3 at layer 6 (23), by hand.
    assert_eq!(split(&[3, 1, 4, 1, 5, 9, 2, 6], 3), vec![(0, 5), (5, 6), (6, 8)]);
}
