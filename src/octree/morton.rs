//! Morton (Z-order) keys: three 21-bit integer coordinates interleaved into
//! one `u64`, x in bit 0, y in bit 1, z in bit 2 of every triple. An
//! axis-aligned cube of edge `2^k` anchored at a multiple of `2^k` covers a
//! contiguous key range of length `8^k`, which is what makes a sorted list
//! of leaf keys a complete description of a linear octree.

/// Largest number of bits per coordinate.
pub const MAX_BITS: u32 = 21;

#[inline]
fn spread(v: u32) -> u64 {
    let mut x = (v as u64) & 0x1f_ffff;
    x = (x | (x << 32)) & 0x1f00000000ffff;
    x = (x | (x << 16)) & 0x1f0000ff0000ff;
    x = (x | (x << 8)) & 0x100f00f00f00f00f;
    x = (x | (x << 4)) & 0x10c30c30c30c30c3;
    x = (x | (x << 2)) & 0x1249249249249249;
    x
}

#[inline]
fn compact(v: u64) -> u32 {
    let mut x = v & 0x1249249249249249;
    x = (x | (x >> 2)) & 0x10c30c30c30c30c3;
    x = (x | (x >> 4)) & 0x100f00f00f00f00f;
    x = (x | (x >> 8)) & 0x1f0000ff0000ff;
    x = (x | (x >> 16)) & 0x1f00000000ffff;
    x = (x | (x >> 32)) & 0x1f_ffff;
    x as u32
}

/// Key of the integer point `p` (each coordinate below `2^21`).
#[inline]
pub fn encode(p: [u32; 3]) -> u64 {
    spread(p[0]) | (spread(p[1]) << 1) | (spread(p[2]) << 2)
}

/// Inverse of [`encode`].
#[inline]
pub fn decode(k: u64) -> [u32; 3] {
    [compact(k), compact(k >> 1), compact(k >> 2)]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_and_order() {
        for p in [
            [0, 0, 0],
            [1, 2, 3],
            [0x1f_ffff, 7, 0x10_0000],
            [123456, 654321, 99],
        ] {
            assert_eq!(decode(encode(p)), p);
        }
        assert_eq!(encode([1, 0, 0]), 1);
        assert_eq!(encode([0, 1, 0]), 2);
        assert_eq!(encode([0, 0, 1]), 4);
        assert_eq!(encode([2, 0, 0]), 8);
    }
}
