//! All SIMD intrinsics of the crate, each beside the safe dispatch that chooses it at run
//! time. Every vector path here has a scalar twin in [`crate::engine::batch`] that gives the
//! same bits (no fused multiply-add, the same order of operations); the tests in
//! `engine/batch/tests.rs` hold each pair equal.
//!
//! | vector path | scalar twin |
//! |---|---|
//! | [`contact_batch_avx2`] (portable builds on AVX2 CPUs) | `batch::contact_batch_lanes` |
//! | [`wall_batch_avx2`] (portable builds on AVX2 CPUs) | `batch::wall_batch_lanes` |
//! | [`touching_pairs_avx512`] (CPUs with AVX-512F) | `batch::touching_pairs_scalar` |

#[cfg(all(target_arch = "x86_64", not(target_feature = "avx2")))]
use crate::contact::ContactLaw;
#[cfg(target_arch = "x86_64")]
use crate::engine::batch::touching_pairs_scalar;
#[cfg(all(target_arch = "x86_64", not(target_feature = "avx2")))]
use crate::engine::batch::{BatchForces, ContactBatch, LANES, Lanes, WallBatch, contact_batch_lanes, wall_batch_lanes};
#[cfg(target_arch = "x86_64")]
use crate::geometry::{Geometry, MinImage};
#[cfg(target_arch = "x86_64")]
use crate::math::Vec3;

/// A full contact batch as AVX2 code, when the CPU has AVX2 (checked here); returns false,
/// doing nothing, otherwise. Compiled only where the build does not target AVX2 already.
#[cfg(all(target_arch = "x86_64", not(target_feature = "avx2")))]
#[inline(always)]
pub(crate) fn contact_batch_avx2<L: ContactLaw>(
    law: &L,
    c: &ContactBatch,
    history: &mut [L::History; LANES],
    dt: f64,
    out: &mut BatchForces,
) -> bool {
    if !std::arch::is_x86_feature_detected!("avx2") {
        return false;
    }
    // SAFETY: the CPU supports AVX2, checked just above.
    unsafe { contact_batch_avx2_impl(law, c, history, dt, out) };
    true
}

/// A full wall batch as AVX2 code, when the CPU has AVX2; false otherwise (see
/// [`contact_batch_avx2`]).
#[cfg(all(target_arch = "x86_64", not(target_feature = "avx2")))]
#[inline(always)]
pub(crate) fn wall_batch_avx2<L: ContactLaw>(
    law: &L,
    c: &WallBatch,
    history: &mut [L::History; LANES],
    dt: f64,
    force: &mut [Lanes; 3],
    torque: &mut [Lanes; 3],
) -> bool {
    if !std::arch::is_x86_feature_detected!("avx2") {
        return false;
    }
    // SAFETY: the CPU supports AVX2, checked just above.
    unsafe { wall_batch_avx2_impl(law, c, history, dt, force, torque) };
    true
}

/// [`contact_batch_lanes`] compiled for AVX2.
#[cfg(all(target_arch = "x86_64", not(target_feature = "avx2")))]
#[target_feature(enable = "avx2")]
fn contact_batch_avx2_impl<L: ContactLaw>(
    law: &L,
    c: &ContactBatch,
    history: &mut [L::History; LANES],
    dt: f64,
    out: &mut BatchForces,
) {
    contact_batch_lanes(law, c, history, dt, out)
}

/// [`wall_batch_lanes`] compiled for AVX2.
#[cfg(all(target_arch = "x86_64", not(target_feature = "avx2")))]
#[target_feature(enable = "avx2")]
fn wall_batch_avx2_impl<L: ContactLaw>(
    law: &L,
    c: &WallBatch,
    history: &mut [L::History; LANES],
    dt: f64,
    force: &mut [Lanes; 3],
    torque: &mut [Lanes; 3],
) {
    wall_batch_lanes(law, c, history, dt, force, torque)
}

/// `batch::touching_pairs` with AVX-512F, 16 pairs at a time, when it applies: a CPU with
/// AVX-512F, a geometry whose minimum image is the identity or a finite positive axial
/// period, and indices that fit the 32-bit lanes. Returns `None` (doing nothing) otherwise.
/// The caller has checked the lengths (`r.len() == x.len()`, `first.len() ==
/// second.len()`, room for every pair in `out[kept..]`).
#[cfg(target_arch = "x86_64")]
#[allow(clippy::too_many_arguments)]
#[inline]
pub(crate) fn touching_pairs_avx512<G: Geometry, const REACH: bool>(
    geometry: &G,
    first: &[u32],
    second: &[u32],
    lo: usize,
    x: &[Vec3],
    r: &[f64],
    reach: f64,
    q0: usize,
    out: &mut [u32],
    kept: usize,
) -> Option<usize> {
    let n_b = x.len();
    let image = geometry.min_image_kind();
    let known = match image {
        MinImage::Identity => true,
        MinImage::AxialPeriod(l) => l > 0.0 && l.is_finite(),
        MinImage::Custom => false,
    };
    // Indices, and three times the block length, fit the 32-bit lanes.
    let fits = lo.checked_add(n_b).is_some_and(|e| e <= i32::MAX as usize)
        && n_b <= (i32::MAX as usize - 2) / 3
        && q0.checked_add(first.len()).is_some_and(|e| e <= u32::MAX as usize);
    let avx512 = cfg!(target_feature = "avx512f") || std::arch::is_x86_feature_detected!("avx512f");
    if !(known && fits && avx512) {
        return None;
    }
    assert!(r.len() == n_b && first.len() == second.len(), "one radius per particle, one second per first");
    assert!(kept <= out.len() && first.len() <= out.len() - kept, "room for every pair");
    // SAFETY: the CPU supports AVX-512F, and the lengths and index ranges are as the
    // kernel requires (all checked above); the kernel checks every index before it gathers.
    Some(unsafe {
        touching_pairs_avx512_impl::<G, REACH>(geometry, image, first, second, lo, x, r, reach, q0, out, kept)
    })
}

/// [`touching_pairs`] for AVX-512F: 16 pairs per iteration, the rest pair by pair.
///
/// # Safety
/// The CPU must support AVX-512F; `r.len() == x.len()`, `first.len() == second.len()`,
/// `kept + first.len() <= out.len()`, `lo + x.len() <= i32::MAX`,
/// `3 x.len() + 2 <= i32::MAX` and `q0 + first.len() <= u32::MAX`; `image` must be
/// `geometry`'s [`Geometry::min_image_kind`], an axial period finite and
/// positive.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
#[allow(clippy::too_many_arguments)]
unsafe fn touching_pairs_avx512_impl<G: Geometry, const REACH: bool>(
    geometry: &G,
    image: MinImage,
    first: &[u32],
    second: &[u32],
    lo: usize,
    x: &[Vec3],
    r: &[f64],
    reach: f64,
    q0: usize,
    out: &mut [u32],
    mut kept: usize,
) -> usize {
    use std::arch::x86_64::*;
    let n_b = x.len();
    let m = first.len();
    let kept_at_entry = kept;
    let (period, periodic) = match image {
        MinImage::AxialPeriod(l) => (l, true),
        _ => (0.0, false),
    };
    let xp = x.as_ptr() as *const f64;
    let rp = r.as_ptr();
    let lo_v = _mm512_set1_epi32(lo as i32);
    let nb_v = _mm512_set1_epi32(n_b as i32);
    let iota = _mm512_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15);
    let (l_v, half_v, neg_half_v) =
        (_mm512_set1_pd(period), _mm512_set1_pd(0.5 * period), _mm512_set1_pd(-0.5 * period));
    let reach_v = _mm512_set1_pd(reach);
    let mut q = 0;
    while q + 16 <= m {
        // SAFETY: q + 16 <= m = first.len() = second.len().
        let (fi, se) = unsafe {
            (
                _mm512_loadu_si512(first.as_ptr().add(q) as *const __m512i),
                _mm512_loadu_si512(second.as_ptr().add(q) as *const __m512i),
            )
        };
        // Unsigned: an index below `lo` wraps to a large value.
        let il = _mm512_sub_epi32(fi, lo_v);
        let jl = _mm512_sub_epi32(se, lo_v);
        assert!(_mm512_cmpge_epu32_mask(il, nb_v) == 0, "first particle of a pair outside the block");
        assert!(_mm512_cmplt_epu32_mask(se, lo_v) == 0, "second particle of a pair before the block");
        let cross = _mm512_cmpge_epu32_mask(jl, nb_v);
        let jj = _mm512_mask_blend_epi32(cross, jl, il);
        // 3 i fits an i32 lane: i < n_b <= (i32::MAX - 2) / 3.
        let i3 = _mm512_add_epi32(il, _mm512_add_epi32(il, il));
        let j3 = _mm512_add_epi32(jj, _mm512_add_epi32(jj, jj));
        let mut touch: u16 = 0;
        for h in 0..2 {
            let (ii, ij, ri, rj) = if h == 0 {
                (
                    _mm512_castsi512_si256(i3),
                    _mm512_castsi512_si256(j3),
                    _mm512_castsi512_si256(il),
                    _mm512_castsi512_si256(jj),
                )
            } else {
                (
                    _mm512_extracti64x4_epi64::<1>(i3),
                    _mm512_extracti64x4_epi64::<1>(j3),
                    _mm512_extracti64x4_epi64::<1>(il),
                    _mm512_extracti64x4_epi64::<1>(jj),
                )
            };
            // SAFETY: every index is below n_b (checked above; cross pairs use i twice),
            // so 3 i + 2 < 3 n_b = the f64s of `x`, and i < n_b = `r.len()`.
            let (dx, dy, mut dz, sum) = unsafe {
                let dx = _mm512_sub_pd(_mm512_i32gather_pd::<8>(ii, xp), _mm512_i32gather_pd::<8>(ij, xp));
                let dy =
                    _mm512_sub_pd(_mm512_i32gather_pd::<8>(ii, xp.add(1)), _mm512_i32gather_pd::<8>(ij, xp.add(1)));
                let dz =
                    _mm512_sub_pd(_mm512_i32gather_pd::<8>(ii, xp.add(2)), _mm512_i32gather_pd::<8>(ij, xp.add(2)));
                let sum = _mm512_add_pd(_mm512_i32gather_pd::<8>(ri, rp), _mm512_i32gather_pd::<8>(rj, rp));
                // (r_i + r_j) + reach, as `within_reach` adds.
                let sum = if REACH { _mm512_add_pd(sum, reach_v) } else { sum };
                (dx, dy, dz, sum)
            };
            if periodic {
                // As `Drum::min_image`: d.z − L above L/2, else d.z + L below −L/2 (for
                // L > 0 at most one of the two holds).
                let above = _mm512_cmp_pd_mask::<_CMP_GT_OQ>(dz, half_v);
                let below = _mm512_cmp_pd_mask::<_CMP_LT_OQ>(dz, neg_half_v);
                dz = _mm512_mask_sub_pd(dz, above, dz, l_v);
                dz = _mm512_mask_add_pd(dz, below, dz, l_v);
            }
            // |d|² as nalgebra sums it: (x² + y²) + z²; `<` is false for NaN, as in Rust.
            let d2 = _mm512_add_pd(_mm512_add_pd(_mm512_mul_pd(dx, dx), _mm512_mul_pd(dy, dy)), _mm512_mul_pd(dz, dz));
            let t = _mm512_cmp_pd_mask::<_CMP_LT_OQ>(d2, _mm512_mul_pd(sum, sum));
            touch |= (t as u16) << (8 * h);
        }
        let keep = touch | cross;
        // q0 + q + 15 <= u32::MAX: the 32-bit lanes wrap to the same bits.
        let qv = _mm512_add_epi32(iota, _mm512_set1_epi32((q0 + q) as i32));
        // SAFETY: at most one value is kept per pair, so kept <= kept_at_entry + q, and the
        // 16 values land in out[kept..kept + 16], inside out[..kept_at_entry + m].
        debug_assert!(kept + 16 <= kept_at_entry + m);
        unsafe {
            _mm512_storeu_si512(out.as_mut_ptr().add(kept) as *mut __m512i, _mm512_maskz_compress_epi32(keep, qv))
        };
        kept += keep.count_ones() as usize;
        q += 16;
    }
    // The rest, pair by pair (kept <= kept_at_entry + q, so out has room for them).
    touching_pairs_scalar::<G, true, REACH>(geometry, &first[q..], &second[q..], lo, x, r, reach, q0 + q, out, kept)
}
