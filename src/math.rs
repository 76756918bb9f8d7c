//! The crate's one place for linear-algebra types.
//!
//! Every module uses these aliases, so a change of math crate stays in this file.
//! All quantities are SI: metres, seconds, kilograms, newtons.

/// A 3-vector of `f64` (positions in m, velocities in m/s, forces in N, …).
pub type Vec3 = nalgebra::Vector3<f64>;

/// A unit quaternion of `f64`: the orientation of a rigid body, rotating body-frame vectors
/// into the space frame (`q * v_body = v_space`).
pub type Quat = nalgebra::UnitQuaternion<f64>;

/// A quaternion of `f64` not necessarily of unit length (a product before it is
/// renormalised).
pub(crate) type Quaternion = nalgebra::Quaternion<f64>;

/// A 3×3 matrix of `f64` (inertia tensors in kg m², rotation matrices).
pub type Mat3 = nalgebra::Matrix3<f64>;

/// Shorthand for `Vec3::new(x, y, z)`.
#[inline(always)]
pub fn vec3(x: f64, y: f64, z: f64) -> Vec3 {
    Vec3::new(x, y, z)
}

/// A time (s) as people write it: rounded to 12 significant digits, the resolution of any
/// step count below 10¹¹ (so `0.1 + 0.2` reads `0.3`, and `30 000 × 1e-5 s` reads `0.3`),
/// then in the shortest form that gives that number back (`0.3`, `12.50001`, `1e-9`).
pub fn time_text(t: f64) -> String {
    if !t.is_finite() {
        return format!("{t}");
    }
    let rounded: f64 = format!("{t:.11e}").parse().unwrap_or(t);
    let a = rounded.abs();
    if rounded != 0.0 && !(1e-6..1e15).contains(&a) { format!("{rounded:e}") } else { format!("{rounded}") }
}

/// True when every component of `v` is finite (no NaN, no infinity).
#[inline(always)]
pub fn is_finite(v: &Vec3) -> bool {
    v.x.is_finite() && v.y.is_finite() && v.z.is_finite()
}

/// Reorders `v` so that `v_new[k] = v_old[order[k]]` (in parallel; the result does not
/// depend on the thread count).
pub(crate) fn permute_vec<T: Copy + Send + Sync>(v: &mut [T], order: &[u32]) {
    permute_chunks(v, order, 1);
}

/// Reorders `v`, `chunk` values per particle, so that chunk `k` becomes the old chunk
/// `order[k]` (`order` a permutation of `0..v.len() / chunk`).
///
/// In place, following the permutation's cycles, with a bitmap of the chunks done: a spatial
/// sort at every neighbour rebuild reorders every column, and a new vector per column each
/// time leaves the allocator's heap fragmented, so that the resident memory grew to about
/// twice what the simulation holds (1195 B against 629 B per particle at 179 520
/// particles, `examples/throughput --scale 16`).
pub(crate) fn permute_chunks<T: Copy>(v: &mut [T], order: &[u32], chunk: usize) {
    let n = order.len();
    debug_assert_eq!(v.len(), n * chunk);
    let mut done = vec![0u64; n.div_ceil(64)];
    let mut held: Vec<T> = Vec::with_capacity(chunk);
    for start in 0..n {
        if done[start / 64] & (1 << (start % 64)) != 0 {
            continue;
        }
        // new[j] = old[order[j]] along the cycle through `start`; old[start] is held aside.
        held.clear();
        held.extend_from_slice(&v[start * chunk..(start + 1) * chunk]);
        let mut j = start;
        loop {
            done[j / 64] |= 1 << (j % 64);
            let from = order[j] as usize;
            if from == start {
                v[j * chunk..(j + 1) * chunk].copy_from_slice(&held);
                break;
            }
            v.copy_within(from * chunk..(from + 1) * chunk, j * chunk);
            j = from;
        }
    }
}

/// Eigenvalues and eigenvectors (the columns) of a symmetric 3×3 matrix, in the order
/// nalgebra's `SymmetricEigen` returns them (deterministic for given bits).
pub(crate) fn symmetric_eigen(m: &Mat3) -> (Vec3, Mat3) {
    let e = nalgebra::SymmetricEigen::new(*m);
    (e.eigenvalues, e.eigenvectors)
}

/// The rotation whose matrix has the columns of `axes` (a right-handed orthonormal frame), as
/// a unit quaternion.
pub(crate) fn quat_from_axes(axes: &Mat3) -> Quat {
    Quat::from_rotation_matrix(&nalgebra::Rotation3::from_matrix_unchecked(*axes))
}
