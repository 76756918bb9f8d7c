//! The checkpoint framing, for tests that edit a checkpoint's payload and frame it again:
//! magic and version (12 bytes), the payload's length, the payload, its FNV-1a hash (see
//! the top of `src/checkpoint.rs`).

/// FNV-1a, 64 bit: the checkpoint framing hash.
pub fn fnv1a(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in bytes {
        h ^= b as u64;
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

/// Frames `payload` with the magic and version of `original`.
pub fn frame(original: &[u8], payload: &[u8]) -> Vec<u8> {
    let mut out = original[..12].to_vec();
    out.extend_from_slice(&(payload.len() as u64).to_le_bytes());
    out.extend_from_slice(payload);
    out.extend_from_slice(&fnv1a(payload).to_le_bytes());
    out
}
