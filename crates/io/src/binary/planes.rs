//! Byte planes (version 2): an array of W-byte words is stored as W planes, plane b holding
//! byte b (b = 0 least significant) of every word in word order, each plane either as it is
//! or as a raw deflate stream (RFC 1951, no zlib header). Sign, exponent and the high
//! mantissa bytes of similar floats sit together in the high planes and compress; the low
//! mantissa bytes are close to random and are usually stored as they are.

use miniz_oxide::inflate::core::{decompress, inflate_flags, DecompressorOxide};
use miniz_oxide::inflate::TINFLStatus;

/// Plane codec byte: the plane's bytes as they are (length = words).
pub const PLANE_STORED: u8 = 0;
/// Plane codec byte: a raw deflate stream that inflates to exactly `words` bytes.
pub const PLANE_DEFLATE: u8 = 1;
/// Plane codec byte: every byte of the plane is zero (length 0, nothing follows). Not allowed
/// for plane 0 of the first integer array of each table, so that every row count is vouched
/// for by bytes in the file.
pub const PLANE_ZERO: u8 = 2;
/// Plane codec byte: at most 16 distinct byte values, packed. Payload: u8 K (2..=16), the K
/// values, then ⌈n·B/8⌉ bytes of B-bit indices into them (B = 1 for K = 2, 2 for K ≤ 4, 4
/// for K ≤ 16), least significant bits first: index of row k at bit (k mod 8/B)·B of byte
/// ⌊k·B/8⌋. Decodes by table, an order of magnitude faster than inflating.
pub const PLANE_PACKED: u8 = 3;
/// Bytes of a plane descriptor: codec (u8), stored length (u32).
pub const PLANE_DESCRIPTOR_LEN: usize = 5;
/// Deflate cannot expand more than 1032:1 (a 258-byte match in at least 2 bits); a plane
/// that claims more output from its stream is corrupt, which bounds every allocation by the
/// bytes actually present.
pub const MAX_INFLATE_RATIO: u64 = 1032;
/// A deflated plane is kept only when it is at least 1/this smaller than the plane.
const DEFLATE_MIN_GAIN: usize = 4;

/// Appends the `width` planes of `words` (the low `width` bytes of each) to `out`, each with
/// its descriptor; `level` is the deflate level (0: no packing or deflate, every plane stored
/// or zero). With `vouch`, plane
/// 0 is never written as [`PLANE_ZERO`].
pub fn put_planes(out: &mut Vec<u8>, words: &[u64], width: usize, level: u8, plane: &mut Vec<u8>, vouch: bool) {
    for b in 0..width {
        plane.clear();
        plane.extend(words.iter().map(|w| (w >> (8 * b)) as u8));
        if !(vouch && b == 0) && plane.iter().all(|&x| x == 0) {
            out.push(PLANE_ZERO);
            out.extend_from_slice(&0u32.to_le_bytes());
            continue;
        }
        let packed = if level > 0 { pack(plane) } else { None };
        // The cheaper to decode of stored and packed, unless deflate beats it by at least
        // 1/DEFLATE_MIN_GAIN (inflating is the slow part of reading).
        let fast_len = packed.as_ref().map_or(plane.len(), |p| p.len());
        let deflated = (level > 0 && !plane.is_empty())
            .then(|| miniz_oxide::deflate::compress_to_vec(plane, level))
            .filter(|c| c.len() * DEFLATE_MIN_GAIN < fast_len * (DEFLATE_MIN_GAIN - 1));
        if let (None, Some(p)) = (&deflated, &packed) {
            out.push(PLANE_PACKED);
            out.extend_from_slice(&(p.len() as u32).to_le_bytes());
            out.extend_from_slice(p);
            continue;
        }
        match deflated {
            Some(c) => {
                out.push(PLANE_DEFLATE);
                out.extend_from_slice(&(c.len() as u32).to_le_bytes());
                out.extend_from_slice(&c);
            }
            None => {
                out.push(PLANE_STORED);
                out.extend_from_slice(&(plane.len() as u32).to_le_bytes());
                out.extend_from_slice(plane);
            }
        }
    }
}

/// The [`PLANE_PACKED`] payload of `plane`, when it has 2 to 16 distinct values.
fn pack(plane: &[u8]) -> Option<Vec<u8>> {
    let mut index = [u8::MAX; 256];
    let mut values = Vec::with_capacity(16);
    for &x in plane {
        if index[x as usize] == u8::MAX {
            if values.len() == 16 {
                return None;
            }
            index[x as usize] = values.len() as u8;
            values.push(x);
        }
    }
    let k = values.len();
    if k < 2 {
        return None;
    }
    let bits = packed_bits(k);
    let per = 8 / bits;
    let mut out = Vec::with_capacity(1 + k + plane.len().div_ceil(per));
    out.push(k as u8);
    out.extend_from_slice(&values);
    for chunk in plane.chunks(per) {
        out.push(
            chunk
                .iter()
                .enumerate()
                .fold(0u8, |b, (s, &x)| b | index[x as usize] << (s * bits)),
        );
    }
    Some(out)
}

/// Index bits of a packed plane with `k` distinct values (1, 2 or 4).
fn packed_bits(k: usize) -> usize {
    match k {
        0..=2 => 1,
        3..=4 => 2,
        _ => 4,
    }
}

/// Unpacks a [`PLANE_PACKED`] payload `data` of `n` rows into `out`; (offset within data,
/// message) on a bad payload.
fn unpack(data: &[u8], n: usize, out: &mut Vec<u8>) -> Result<(), (usize, String)> {
    let k = *data
        .first()
        .ok_or((0, "packed plane without its value count".to_string()))? as usize;
    if !(2..=16).contains(&k) {
        return Err((0, format!("packed plane with {k} values, expected 2 to 16")));
    }
    let bits = packed_bits(k);
    let per = 8 / bits;
    let need = 1 + k + n.div_ceil(per);
    if data.len() != need {
        return Err((
            0,
            format!(
                "packed plane of {} bytes, expected {need} for {n} rows of {k} values",
                data.len()
            ),
        ));
    }
    let values = &data[1..1 + k];
    let codes = &data[1 + k..];
    // Every code byte expands to `per` plane bytes through one table lookup.
    let mut table = [[0u8; 8]; 256];
    let m = (1usize << bits) - 1;
    for (b, row) in table.iter_mut().enumerate() {
        for (s, x) in row.iter_mut().take(per).enumerate() {
            *x = values.get((b >> (s * bits)) & m).copied().unwrap_or(0);
        }
    }
    out.clear();
    out.reserve(codes.len() * per);
    for &c in codes {
        out.extend_from_slice(&table[c as usize][..per]);
    }
    out.truncate(n);
    Ok(())
}

/// Reads `width` planes of `n` words from `b` at `*at` into `words` (cleared and filled),
/// advancing `*at`; `bufs` hold the inflated planes (`bufs[8]` zeros). With `vouch`, plane 0
/// may not be [`PLANE_ZERO`] (it vouches for `n`). Errors give (byte offset within `b`,
/// message).
#[allow(clippy::too_many_arguments)]
pub fn get_planes(
    b: &[u8],
    at: &mut usize,
    n: usize,
    width: usize,
    words: &mut Vec<u64>,
    bufs: &mut [Vec<u8>; 9],
    inflater: &mut DecompressorOxide,
    vouch: bool,
) -> Result<(), (usize, String)> {
    // Where each plane's bytes are: (true, index into bufs) or (false, offset into b).
    let mut place = [(false, 0usize); 8];
    for p in 0..width {
        let d = *at;
        if b.len() - d < PLANE_DESCRIPTOR_LEN {
            return Err((
                d,
                format!("plane {p}: descriptor cut short ({} bytes left)", b.len() - d),
            ));
        }
        let codec = b[d];
        let len = u32::from_le_bytes(b[d + 1..d + 5].try_into().expect("4 bytes")) as usize;
        let data_at = d + PLANE_DESCRIPTOR_LEN;
        if len > b.len() - data_at {
            return Err((
                d,
                format!(
                    "plane {p}: {len} bytes, but only {} remain in the frame",
                    b.len() - data_at
                ),
            ));
        }
        let data = &b[data_at..data_at + len];
        match codec {
            PLANE_STORED => {
                if len != n {
                    return Err((
                        d,
                        format!("plane {p}: stored plane of {len} bytes, expected {n} (one per row value)"),
                    ));
                }
                place[p] = (false, data_at);
            }
            PLANE_DEFLATE => {
                if n as u64 > MAX_INFLATE_RATIO * len as u64 + 64 {
                    return Err((
                        d,
                        format!("plane {p}: {n} bytes cannot come from a {len}-byte deflate stream (at most {MAX_INFLATE_RATIO}:1)"),
                    ));
                }
                let buf = &mut bufs[p];
                buf.clear();
                buf.resize(n, 0);
                inflater.init();
                let flags = inflate_flags::TINFL_FLAG_USING_NON_WRAPPING_OUTPUT_BUF;
                let (status, used, made) = decompress(inflater, data, buf, 0, flags);
                if status != TINFLStatus::Done || made != n || used != len {
                    return Err((
                        data_at,
                        format!(
                            "plane {p}: deflate stream of {len} bytes is corrupt or does not inflate to {n} bytes ({status:?}, {made} bytes from {used})"
                        ),
                    ));
                }
                place[p] = (true, p);
            }
            PLANE_PACKED => {
                unpack(data, n, &mut bufs[p]).map_err(|(o, m)| (data_at + o, format!("plane {p}: {m}")))?;
                place[p] = (true, p);
            }
            PLANE_ZERO => {
                if len != 0 {
                    return Err((d, format!("plane {p}: zero plane with length {len}, expected 0")));
                }
                if vouch && p == 0 {
                    return Err((
                        d,
                        "plane 0: a zero plane cannot vouch for the row count (codec 2 is not allowed here)".into(),
                    ));
                }
                place[p] = (true, 8);
            }
            c => {
                return Err((
                    d,
                    format!("plane {p}: unknown plane codec {c} (0 stored, 1 deflate, 2 zero, 3 packed)"),
                ))
            }
        }
        *at = data_at + len;
    }
    if place[..width].iter().any(|&(_, k)| k == 8) && bufs[8].len() < n {
        bufs[8].clear();
        bufs[8].resize(n, 0);
    }
    let plane = |p: usize| -> &[u8] {
        if p >= width {
            return &bufs[8][..0];
        }
        match place[p] {
            (true, k) => &bufs[k][..n],
            (false, o) => &b[o..o + n],
        }
    };
    let s = [
        plane(0),
        plane(1),
        plane(2),
        plane(3),
        plane(4),
        plane(5),
        plane(6),
        plane(7),
    ];
    unshuffle(&s[..width], n, words);
    Ok(())
}

/// Words from byte planes: word k = Σ_b `planes[b][k]` << 8b (each plane `n` bytes), eight
/// words at a time by an 8 × 8 byte transpose in registers.
fn unshuffle(planes: &[&[u8]], n: usize, words: &mut Vec<u64>) {
    words.clear();
    words.reserve(n);
    if planes.len() == 8 {
        unshuffle_width::<8>(planes.try_into().expect("8 planes"), n, words);
    } else {
        unshuffle_width::<4>(planes.try_into().expect("4 planes"), n, words);
    }
}

fn unshuffle_width<const W: usize>(planes: &[&[u8]; W], n: usize, words: &mut Vec<u64>) {
    let full = n / 8;
    let planes: [&[u8]; W] = std::array::from_fn(|r| &planes[r][..n]);
    for c in 0..full {
        let mut a = [0u64; 8];
        for r in 0..W {
            a[r] = u64::from_le_bytes(planes[r][8 * c..8 * c + 8].try_into().expect("8 bytes"));
        }
        transpose8(&mut a);
        words.extend_from_slice(&a);
    }
    words.extend((8 * full..n).map(|k| (0..W).rev().fold(0u64, |w, b| (w << 8) | u64::from(planes[b][k]))));
}

/// Transposes the 8 × 8 byte matrix whose row r is `a[r]` (byte c = column c): swap the
/// off-diagonal 4 × 4, then 2 × 2, then 1 × 1 blocks.
#[inline(always)]
fn transpose8(a: &mut [u64; 8]) {
    #[inline(always)]
    fn swap(a: &mut [u64; 8], i: usize, j: usize, shift: u32, mask: u64) {
        let t = ((a[i] >> shift) ^ a[j]) & mask;
        a[i] ^= t << shift;
        a[j] ^= t;
    }
    const M32: u64 = 0x0000_0000_ffff_ffff;
    const M16: u64 = 0x0000_ffff_0000_ffff;
    const M8: u64 = 0x00ff_00ff_00ff_00ff;
    swap(a, 0, 4, 32, M32);
    swap(a, 1, 5, 32, M32);
    swap(a, 2, 6, 32, M32);
    swap(a, 3, 7, 32, M32);
    swap(a, 0, 2, 16, M16);
    swap(a, 1, 3, 16, M16);
    swap(a, 4, 6, 16, M16);
    swap(a, 5, 7, 16, M16);
    swap(a, 0, 1, 8, M8);
    swap(a, 2, 3, 8, M8);
    swap(a, 4, 5, 8, M8);
    swap(a, 6, 7, 8, M8);
}

/// zigzag: small signed numbers to small unsigned ones (0, −1, 1, −2 … → 0, 1, 2, 3 …) in
/// `bits`-bit arithmetic.
pub fn zigzag(d: u64, bits: u32) -> u64 {
    let mask = mask(bits);
    let d = d & mask;
    let sign = if d >> (bits - 1) & 1 == 1 { mask } else { 0 };
    ((d << 1) ^ sign) & mask
}

/// Inverse of [`zigzag`].
pub fn unzigzag(z: u64, bits: u32) -> u64 {
    let mask = mask(bits);
    ((z >> 1) ^ (z & 1).wrapping_neg()) & mask
}

/// The low `bits` bits.
pub fn mask(bits: u32) -> u64 {
    if bits == 64 {
        u64::MAX
    } else {
        (1u64 << bits) - 1
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    #[allow(clippy::needless_range_loop)]
    fn transpose_matches_the_definition() {
        let a0: [u64; 8] = std::array::from_fn(|r| (0..8).fold(0u64, |w, c| w | ((16 * r + c) as u64) << (8 * c)));
        let mut a = a0;
        transpose8(&mut a);
        for r in 0..8 {
            for c in 0..8 {
                assert_eq!((a[r] >> (8 * c)) as u8, (a0[c] >> (8 * r)) as u8);
            }
        }
    }

    #[test]
    fn zigzag_round_trips_in_32_and_64_bits() {
        for bits in [32, 64] {
            let m = mask(bits);
            for d in [0u64, 1, 2, m, m - 1, 1 << (bits - 1), (1 << (bits - 1)) - 1, 12345] {
                let d = d & m;
                assert_eq!(unzigzag(zigzag(d, bits), bits), d, "{bits} {d:#x}");
            }
            assert_eq!(zigzag(m, bits), 1); // −1
            assert_eq!(zigzag(1, bits), 2);
        }
    }

    #[test]
    fn planes_round_trip_and_refuse_lies() {
        // Random high bytes, zero bytes 5..: stored, deflated and zero planes.
        let words: Vec<u64> = (0..1000u64)
            .map(|k| (k.wrapping_mul(0x9e37_79b9_7f4a_7c15) >> (k % 7)) & 0x0000_00ff_ffff_ffff)
            .collect();
        let mut bufs: [Vec<u8>; 9] = Default::default();
        let mut inf = DecompressorOxide::new();
        for width in [8, 4] {
            let words: Vec<u64> = words.iter().map(|w| w & mask(8 * width as u32)).collect();
            for n in [0, 1, 7, 8, 9, 1000] {
                let words = &words[..n];
                let (mut out, mut plane, mut back) = (Vec::new(), Vec::<u8>::new(), Vec::<u64>::new());
                put_planes(&mut out, words, width, 6, &mut plane, true);
                let mut at = 0;
                get_planes(&out, &mut at, n, width, &mut back, &mut bufs, &mut inf, true).unwrap();
                assert_eq!((at, &back[..]), (out.len(), words));
                // More rows than the planes hold: refused, nothing huge allocated.
                let mut at = 0;
                assert!(get_planes(&out, &mut at, 1 << 40, width, &mut back, &mut bufs, &mut inf, true).is_err());
            }
        }
    }
}
