//! Byte planes (versions 2 to 4): an array of W-byte words is stored as W planes, plane b
//! holding byte b (b = 0 least significant) of every word in word order, each plane stored as
//! it is, zero, packed or as a raw deflate stream (RFC 1951, no zlib header). Sign, exponent
//! and the high mantissa bytes of similar floats sit together in the high planes and compress;
//! the low mantissa bytes are close to random and are usually stored as they are. Version 3
//! adds three codecs: constant planes (one byte value repeated), sparse planes (one value but
//! at a few rows) and order-0 rANS ([`super::rans`]), which codes the skewed sign/exponent
//! planes smaller than deflate and decodes them about twice as fast.

use super::rans;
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
/// Plane codec byte (version 3): every byte of the plane is the one payload byte (length 1).
/// Not allowed where [`PLANE_ZERO`] is not.
pub const PLANE_CONSTANT: u8 = 4;
/// Plane codec byte (version 3): an order-0 rANS payload ([`super::rans`]) of exactly `words`
/// bytes. Where [`PLANE_ZERO`] is not allowed, refused when the plane claims more than
/// [`MAX_INFLATE_RATIO`] rows per payload byte (as for deflate).
pub const PLANE_RANS: u8 = 5;
/// Plane codec byte (version 3): one byte value everywhere but at a few rows. Payload: u8 B,
/// then per exception, in increasing row order, the gap g (LEB128, at most 5 bytes, below
/// 2³²) and u8 V ≠ B: the exception's row is g after the row following the previous
/// exception (the first: row g), and holds V; every other row holds B. Decodes at the speed of
/// filling memory; for planes where one value is almost everywhere (the sign/exponent bytes of
/// torque residuals). Limits as [`PLANE_RANS`].
pub const PLANE_SPARSE: u8 = 6;
/// Plane codec byte (version 4): one zstd frame (RFC 8878) that decompresses to exactly
/// `words` bytes. Limits as [`PLANE_RANS`].
pub const PLANE_ZSTD: u8 = 7;
/// zstd level of the version 4 writer: the sign/exponent planes come out as small as at
/// level 19 within a percent or two, and writing stays cheap next to a DEM step.
const ZSTD_LEVEL: i32 = 3;
/// Bytes of a plane descriptor: codec (u8), stored length (u32).
pub const PLANE_DESCRIPTOR_LEN: usize = 5;
/// Deflate cannot expand more than 1032:1 (a 258-byte match in at least 2 bits); a plane
/// that claims more output from its stream is corrupt, which bounds every allocation by the
/// bytes actually present.
pub const MAX_INFLATE_RATIO: u64 = 1032;
/// A deflated plane is kept only when it is at least 1/this smaller than the best of the
/// faster codecs.
const DEFLATE_MIN_GAIN: usize = 4;
/// Version 3 writer: a deflated plane is kept only when it saves at least this many bytes too
/// (a small stream costs more to set up, Huffman tables and all, than it saves).
const DEFLATE_MIN_SAVING: usize = 512;
/// A rANS or sparse plane (version 3) is kept only when it is at most this many tenths of the
/// plane stored, packed (or, for rANS, sparse): decoding rANS costs more time than it saves
/// on planes that are close to random.
const RANS_MAX_TENTHS: usize = 7;
/// A sparse plane (version 3) is kept over rANS unless rANS is smaller by this factor (a
/// sparse plane decodes many times faster).
const SPARSE_OVER_RANS: usize = 2;

/// Which plane codecs a file's version has.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Codecs {
    /// Version 2: stored, deflate, zero, packed.
    V2,
    /// Version 3: those and constant, sparse, rANS.
    V3,
    /// Version 4: version 3's with zstd in place of rANS.
    #[default]
    V4,
}

impl Codecs {
    /// The plane codecs of format `version` (2, 3 or 4).
    pub fn of_version(version: u32) -> Codecs {
        match version {
            0..=2 => Codecs::V2,
            3 => Codecs::V3,
            _ => Codecs::V4,
        }
    }

    /// Constant and sparse planes (versions 3 and 4).
    fn constant_and_sparse(self) -> bool {
        self != Codecs::V2
    }

    /// The codecs a plane descriptor may name, for error messages.
    fn known(self) -> &'static str {
        match self {
            Codecs::V2 => "0 stored, 1 deflate, 2 zero, 3 packed",
            Codecs::V3 => "0 stored, 1 deflate, 2 zero, 3 packed, 4 constant, 5 rANS, 6 sparse",
            Codecs::V4 => "0 stored, 1 deflate, 2 zero, 3 packed, 4 constant, 6 sparse, 7 zstd",
        }
    }
}

/// Reusable buffers of the plane decoder: the decoded planes (`bufs[8]` zeros), the inflater,
/// the rANS table and the zstd context (made on first use).
#[derive(Default)]
pub struct Scratch {
    bufs: [Vec<u8>; 9],
    inflater: Box<DecompressorOxide>,
    rans: rans::Table,
    zstd: Option<zstd::bulk::Decompressor<'static>>,
}

/// Reusable state of the plane encoder: the plane being built and the zstd context (made on
/// first use).
#[derive(Default)]
pub struct PlaneEncoder {
    plane: Vec<u8>,
    zstd: Option<zstd::bulk::Compressor<'static>>,
}

impl std::fmt::Debug for PlaneEncoder {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("PlaneEncoder").finish_non_exhaustive()
    }
}

impl PlaneEncoder {
    /// The zstd frame of `plane`, None when the library fails (then the plane is stored
    /// another way).
    fn zstd(zstd: &mut Option<zstd::bulk::Compressor<'static>>, plane: &[u8]) -> Option<Vec<u8>> {
        if zstd.is_none() {
            *zstd = zstd::bulk::Compressor::new(ZSTD_LEVEL).ok();
        }
        zstd.as_mut()?.compress(plane).ok()
    }
}

/// Appends the `width` planes of `words` (the low `width` bytes of each) to `out`, each with
/// its descriptor, using the codecs of `codecs`; `level` is the deflate level (0: no packing,
/// constant, rANS, zstd or deflate, every plane stored or zero). With `vouch`, plane 0 is
/// never written as [`PLANE_ZERO`] or [`PLANE_CONSTANT`].
pub fn put_planes(
    out: &mut Vec<u8>,
    words: &[u64],
    width: usize,
    level: u8,
    encoder: &mut PlaneEncoder,
    vouch: bool,
    codecs: Codecs,
) {
    let PlaneEncoder { plane, zstd } = encoder;
    let v3 = codecs.constant_and_sparse() && level > 0;
    for b in 0..width {
        plane.clear();
        plane.extend(words.iter().map(|w| (w >> (8 * b)) as u8));
        let guard = vouch && b == 0;
        if !guard && plane.iter().all(|&x| x == 0) {
            out.push(PLANE_ZERO);
            out.extend_from_slice(&0u32.to_le_bytes());
            continue;
        }
        if v3 && !guard && plane.iter().all(|&x| x == plane[0]) {
            out.push(PLANE_CONSTANT);
            out.extend_from_slice(&1u32.to_le_bytes());
            out.push(plane[0]);
            continue;
        }
        let n = plane.len() as u64;
        let vouched = |c: &Vec<u8>| !guard || n <= MAX_INFLATE_RATIO * c.len() as u64 + 64;
        let packed = if level > 0 { pack(plane) } else { None };
        let sparse = v3
            .then(|| sparse(plane))
            .flatten()
            .filter(|c| c.len() * 10 <= plane.len() * RANS_MAX_TENTHS)
            .filter(vouched);
        // The smallest of stored, packed and sparse (all fast to decode), unless rANS is at
        // most RANS_MAX_TENTHS of it (of a sparse plane: 1/SPARSE_OVER_RANS), unless deflate
        // beats that by at least 1/DEFLATE_MIN_GAIN and DEFLATE_MIN_SAVING bytes (inflating
        // is the slowest; rANS next).
        let mut best: (u8, Option<Vec<u8>>) = match packed {
            Some(p) if p.len() < plane.len() => (PLANE_PACKED, Some(p)),
            _ => (PLANE_STORED, None),
        };
        let len = |b: &(u8, Option<Vec<u8>>)| b.1.as_ref().map_or(plane.len(), |c| c.len());
        if let Some(c) = sparse.filter(|c| c.len() < len(&best)) {
            best = (PLANE_SPARSE, Some(c));
        }
        // The entropy coder of the version: rANS (version 3) or zstd (version 4), chosen by
        // the same rule.
        let entropy = match codecs {
            _ if !v3 => None,
            Codecs::V3 => rans::encode(plane).map(|c| (PLANE_RANS, c)),
            Codecs::V4 => PlaneEncoder::zstd(zstd, plane).map(|c| (PLANE_ZSTD, c)),
            Codecs::V2 => None,
        };
        let ans = entropy
            .filter(|(_, c)| match best.0 {
                PLANE_SPARSE => c.len() * SPARSE_OVER_RANS < len(&best),
                _ => c.len() * 10 <= len(&best) * RANS_MAX_TENTHS,
            })
            .filter(|(_, c)| vouched(c));
        if let Some((codec, c)) = ans {
            best = (codec, Some(c));
        }
        let deflated = (level > 0 && !plane.is_empty())
            .then(|| miniz_oxide::deflate::compress_to_vec(plane, level))
            .filter(|c| c.len() * DEFLATE_MIN_GAIN < len(&best) * (DEFLATE_MIN_GAIN - 1))
            .filter(|c| !v3 || c.len() + DEFLATE_MIN_SAVING <= len(&best));
        if let Some(c) = deflated {
            best = (PLANE_DEFLATE, Some(c));
        }
        let (codec, payload): (u8, &[u8]) = (best.0, best.1.as_deref().unwrap_or(plane));
        out.push(codec);
        out.extend_from_slice(&(payload.len() as u32).to_le_bytes());
        out.extend_from_slice(payload);
    }
}

/// Decodes a [`PLANE_ZSTD`] payload `data` of `n` rows into `out`. The output buffer holds
/// at most `n` bytes (or what an earlier plane left as capacity), so a frame that claims more
/// is refused without allocating for it.
fn unzstd(
    data: &[u8],
    n: usize,
    zstd: &mut Option<zstd::bulk::Decompressor<'static>>,
    out: &mut Vec<u8>,
) -> Result<(), String> {
    if zstd.is_none() {
        *zstd = Some(zstd::bulk::Decompressor::new().map_err(|e| format!("zstd: {e}"))?);
    }
    let z = zstd.as_mut().expect("made above");
    out.clear();
    out.reserve(n);
    match z.decompress_to_buffer(data, out) {
        Ok(made) if made == n => Ok(()),
        Ok(made) => Err(format!(
            "zstd frame of {} bytes decompresses to {made} bytes, expected {n}",
            data.len()
        )),
        Err(e) => Err(format!(
            "zstd frame of {} bytes is corrupt or does not decompress to {n} bytes ({e})",
            data.len()
        )),
    }
}

/// The [`PLANE_SPARSE`] payload of `plane` with its most frequent byte as B, or None when
/// it has fewer than 2 distinct bytes or the payload would not be smaller than the plane.
fn sparse(plane: &[u8]) -> Option<Vec<u8>> {
    let mut count = [0usize; 256];
    plane.iter().for_each(|&x| count[x as usize] += 1);
    let base = (0..256).max_by_key(|&s| (count[s], std::cmp::Reverse(s)))? as u8;
    let exceptions = plane.len() - count[base as usize];
    if exceptions == 0 || 1 + 2 * exceptions >= plane.len() {
        return None;
    }
    let mut out = Vec::with_capacity(1 + 3 * exceptions);
    out.push(base);
    let mut next = 0usize;
    for (k, &x) in plane.iter().enumerate() {
        if x != base {
            let mut g = (k - next) as u32;
            while g >= 128 {
                out.push(g as u8 | 128);
                g >>= 7;
            }
            out.push(g as u8);
            out.push(x);
            next = k + 1;
            if out.len() >= plane.len() {
                return None;
            }
        }
    }
    Some(out)
}

/// Decodes a [`PLANE_SPARSE`] payload `data` of `n` rows into `out`; (offset within data,
/// message) on a bad payload.
fn unsparse(data: &[u8], n: usize, out: &mut Vec<u8>) -> Result<(), (usize, String)> {
    let (&base, mut rest) = data
        .split_first()
        .ok_or((0, "sparse plane without its base byte".to_string()))?;
    out.clear();
    out.resize(n, base);
    let mut next = 0usize;
    while !rest.is_empty() {
        let at = data.len() - rest.len();
        let mut g = 0u64;
        let mut k = 0;
        loop {
            let &b = rest
                .get(k)
                .ok_or((at, "sparse plane: exception cut short".to_string()))?;
            g |= u64::from(b & 127) << (7 * k);
            k += 1;
            if b & 128 == 0 {
                break;
            }
            if k == 5 {
                return Err((at, "sparse plane: gap of more than 5 LEB128 bytes".into()));
            }
        }
        let &v = rest
            .get(k)
            .ok_or((at, "sparse plane: exception cut short".to_string()))?;
        let row = next as u64 + g;
        if row >= n as u64 || v == base {
            return Err((
                at,
                format!("sparse plane: exception at row {row} with byte {v} (base {base}, {n} rows)"),
            ));
        }
        out[row as usize] = v;
        next = row as usize + 1;
        rest = &rest[k + 1..];
    }
    Ok(())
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
/// advancing `*at`; the codecs of `codecs` are accepted. With `vouch`, plane 0 may not be
/// [`PLANE_ZERO`] or [`PLANE_CONSTANT`] (it vouches for `n`). Errors give (byte offset within
/// `b`, message).
#[allow(clippy::too_many_arguments)]
pub fn get_planes(
    b: &[u8],
    at: &mut usize,
    n: usize,
    width: usize,
    words: &mut Vec<u64>,
    scratch: &mut Scratch,
    vouch: bool,
    codecs: Codecs,
) -> Result<(), (usize, String)> {
    let Scratch {
        bufs,
        inflater,
        rans,
        zstd,
    } = scratch;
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
            PLANE_CONSTANT if codecs.constant_and_sparse() => {
                if len != 1 {
                    return Err((d, format!("plane {p}: constant plane with length {len}, expected 1")));
                }
                if vouch && p == 0 {
                    return Err((
                        d,
                        "plane 0: a constant plane cannot vouch for the row count (codec 4 is not allowed here)".into(),
                    ));
                }
                bufs[p].clear();
                bufs[p].resize(n, data[0]);
                place[p] = (true, p);
            }
            PLANE_RANS if codecs == Codecs::V3 => {
                if vouch && p == 0 && n as u64 > MAX_INFLATE_RATIO * len as u64 + 64 {
                    return Err((
                        d,
                        format!("plane {p}: {n} rows cannot be vouched for by a {len}-byte rANS plane (at most {MAX_INFLATE_RATIO} rows a byte)"),
                    ));
                }
                rans::decode(data, n, rans, &mut bufs[p]).map_err(|(o, m)| (data_at + o, format!("plane {p}: {m}")))?;
                place[p] = (true, p);
            }
            PLANE_SPARSE if codecs.constant_and_sparse() => {
                if vouch && p == 0 && n as u64 > MAX_INFLATE_RATIO * len as u64 + 64 {
                    return Err((
                        d,
                        format!("plane {p}: {n} rows cannot be vouched for by a {len}-byte sparse plane (at most {MAX_INFLATE_RATIO} rows a byte)"),
                    ));
                }
                unsparse(data, n, &mut bufs[p]).map_err(|(o, m)| (data_at + o, format!("plane {p}: {m}")))?;
                place[p] = (true, p);
            }
            PLANE_ZSTD if codecs == Codecs::V4 => {
                if vouch && p == 0 && n as u64 > MAX_INFLATE_RATIO * len as u64 + 64 {
                    return Err((
                        d,
                        format!("plane {p}: {n} rows cannot be vouched for by a {len}-byte zstd plane (at most {MAX_INFLATE_RATIO} rows a byte)"),
                    ));
                }
                unzstd(data, n, zstd, &mut bufs[p]).map_err(|m| (data_at, format!("plane {p}: {m}")))?;
                place[p] = (true, p);
            }
            c => {
                let known = codecs.known();
                return Err((d, format!("plane {p}: unknown plane codec {c} ({known})")));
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
    let planes: [&[u8]; W] = std::array::from_fn(|r| &planes[r][..n]);
    #[cfg(all(target_arch = "x86_64", target_feature = "sse2"))]
    // SAFETY: the target has SSE2 (every x86-64 CPU does; the cfg checks it).
    let done = unsafe { sse2::unshuffle(&planes, words) };
    #[cfg(not(all(target_arch = "x86_64", target_feature = "sse2")))]
    let done = 0;
    let full = n / 8;
    for c in done / 8..full {
        let mut a = [0u64; 8];
        for r in 0..W {
            a[r] = u64::from_le_bytes(planes[r][8 * c..8 * c + 8].try_into().expect("8 bytes"));
        }
        transpose8(&mut a);
        words.extend_from_slice(&a);
    }
    words.extend((8 * full..n).map(|k| (0..W).rev().fold(0u64, |w, b| (w << 8) | u64::from(planes[b][k]))));
}

/// The transpose with SSE2 byte, word and dword interleaves (every x86-64 has SSE2): 16 words
/// from 16 bytes of each plane.
#[cfg(all(target_arch = "x86_64", target_feature = "sse2"))]
mod sse2 {
    use std::arch::x86_64::*;

    /// 16 bytes of `p` from `at` (which the caller keeps within `p`).
    #[inline(always)]
    fn load(p: &[u8], at: usize) -> __m128i {
        let b: &[u8; 16] = p[at..at + 16].try_into().expect("16 bytes");
        // SAFETY: `b` is 16 readable bytes; the load is unaligned.
        unsafe { _mm_loadu_si128(b.as_ptr().cast()) }
    }

    #[inline(always)]
    fn store(v: [__m128i; 8], words: &mut Vec<u64>) {
        let mut out = [0u64; 16];
        for (k, x) in v.iter().enumerate() {
            // SAFETY: `out[2k..2k + 2]` is 16 writable bytes; the store is unaligned.
            unsafe { _mm_storeu_si128(out[2 * k..2 * k + 2].as_mut_ptr().cast(), *x) };
        }
        words.extend_from_slice(&out);
    }

    /// Appends the words of the first ⌊n/16⌋·16 rows of `planes` (4 or 8, each n bytes) to
    /// `words`; returns how many rows that was.
    #[target_feature(enable = "sse2")]
    pub fn unshuffle<const W: usize>(planes: &[&[u8]; W], words: &mut Vec<u64>) -> usize {
        let n = planes[0].len();
        let full = n / 16 * 16;
        for at in (0..full).step_by(16) {
            let p: [__m128i; W] = std::array::from_fn(|b| load(planes[b], at));
            // Bytes of planes 2m and 2m + 1 side by side, rows 0–7 (lo) and 8–15 (hi).
            let (a0l, a0h) = (_mm_unpacklo_epi8(p[0], p[1]), _mm_unpackhi_epi8(p[0], p[1]));
            let (a1l, a1h) = (_mm_unpacklo_epi8(p[2], p[3]), _mm_unpackhi_epi8(p[2], p[3]));
            // Bytes 0–3 of rows 0–3, 4–7, 8–11, 12–15.
            let c = [
                _mm_unpacklo_epi16(a0l, a1l),
                _mm_unpackhi_epi16(a0l, a1l),
                _mm_unpacklo_epi16(a0h, a1h),
                _mm_unpackhi_epi16(a0h, a1h),
            ];
            let d = if W == 8 {
                let (a2l, a2h) = (
                    _mm_unpacklo_epi8(p[4 % W], p[5 % W]),
                    _mm_unpackhi_epi8(p[4 % W], p[5 % W]),
                );
                let (a3l, a3h) = (
                    _mm_unpacklo_epi8(p[6 % W], p[7 % W]),
                    _mm_unpackhi_epi8(p[6 % W], p[7 % W]),
                );
                [
                    _mm_unpacklo_epi16(a2l, a3l),
                    _mm_unpackhi_epi16(a2l, a3l),
                    _mm_unpacklo_epi16(a2h, a3h),
                    _mm_unpackhi_epi16(a2h, a3h),
                ]
            } else {
                [_mm_setzero_si128(); 4]
            };
            // Rows 2k, 2k + 1 of each group of four: bytes 0–3 then 4–7.
            store(
                [
                    _mm_unpacklo_epi32(c[0], d[0]),
                    _mm_unpackhi_epi32(c[0], d[0]),
                    _mm_unpacklo_epi32(c[1], d[1]),
                    _mm_unpackhi_epi32(c[1], d[1]),
                    _mm_unpacklo_epi32(c[2], d[2]),
                    _mm_unpackhi_epi32(c[2], d[2]),
                    _mm_unpacklo_epi32(c[3], d[3]),
                    _mm_unpackhi_epi32(c[3], d[3]),
                ],
                words,
            );
        }
        full
    }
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
    fn unshuffle_matches_the_definition_for_every_length() {
        let mut rng = grainfield_testkit::Rng::new(77);
        let planes: Vec<Vec<u8>> = (0..8)
            .map(|_| (0..77).map(|_| rng.next_u64() as u8).collect())
            .collect();
        for width in [4, 8] {
            for n in 0..77 {
                let p: Vec<&[u8]> = planes[..width].iter().map(|p| &p[..n]).collect();
                let mut words = Vec::new();
                unshuffle(&p, n, &mut words);
                let want: Vec<u64> = (0..n)
                    .map(|k| (0..width).fold(0u64, |w, b| w | u64::from(p[b][k]) << (8 * b)))
                    .collect();
                assert_eq!(words, want, "width {width}, {n} rows");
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
        // Random high bytes, zero bytes 5..: stored, deflated and zero planes; with version 3
        // codecs also rANS, and constant planes; with version 4 zstd instead of rANS.
        let words: Vec<u64> = (0..1000u64)
            .map(|k| (k.wrapping_mul(0x9e37_79b9_7f4a_7c15) >> (k % 7)) & 0x0000_00ff_ffff_ffff)
            .collect();
        let mut scratch = Scratch::default();
        for codecs in [Codecs::V2, Codecs::V3, Codecs::V4] {
            for width in [8, 4] {
                for constant in [0u64, 0x0301_0000_0000_0000] {
                    let words: Vec<u64> = words.iter().map(|w| (w | constant) & mask(8 * width as u32)).collect();
                    for n in [0, 1, 7, 8, 9, 1000] {
                        let words = &words[..n];
                        let (mut out, mut plane, mut back) = (Vec::new(), PlaneEncoder::default(), Vec::<u64>::new());
                        put_planes(&mut out, words, width, 6, &mut plane, true, codecs);
                        let mut at = 0;
                        get_planes(&out, &mut at, n, width, &mut back, &mut scratch, true, codecs).unwrap();
                        assert_eq!((at, &back[..]), (out.len(), words));
                        // More rows than the planes hold: refused, nothing huge allocated.
                        let mut at = 0;
                        assert!(
                            get_planes(&out, &mut at, 1 << 40, width, &mut back, &mut scratch, true, codecs).is_err()
                        );
                    }
                }
            }
        }
    }

    #[test]
    fn sparse_planes_round_trip_and_refuse_bad_payloads() {
        let mut out = Vec::new();
        for n in [2usize, 3, 100, 200, 20_000, 100_000] {
            // Exceptions at the first and last rows and with gaps of 1, 2 and 3 LEB128 bytes.
            for rows in [vec![0], vec![n - 1], vec![0, 1, n - 1], vec![5, 140, 17_000, 99_999]] {
                let mut plane = vec![7u8; n];
                for &r in rows.iter().filter(|&&r| r < n) {
                    plane[r] = (r % 250) as u8 + 8;
                }
                match sparse(&plane) {
                    Some(c) => {
                        assert!(c.len() < n);
                        unsparse(&c, n, &mut out).unwrap();
                        assert_eq!(out, plane, "{n} rows, exceptions at {rows:?}");
                        let last = rows.iter().copied().filter(|&r| r < n).max();
                        assert!(unsparse(&c, n - 1, &mut out).is_err() || last < Some(n - 1));
                        for cut in 1..c.len() {
                            let r = unsparse(&c[..cut], n, &mut out);
                            assert!(r.is_err() || out != plane, "cut at {cut}");
                        }
                    }
                    None => assert!(n <= 3, "{n} rows, exceptions at {rows:?}"),
                }
            }
        }
        for (data, what) in [
            (&[][..], "without its base"),
            (&[7, 0x80][..], "cut short"),
            (&[7, 3][..], "cut short"),
            (&[7, 0xff, 0xff, 0xff, 0xff, 0xff, 1][..], "more than 5"),
            (&[7, 10, 1][..], "row 10"),
            (&[7, 1, 7][..], "base 7"),
            (&[7, 1, 8, 0, 9, 8, 1][..], "row 11"),
        ] {
            let e = unsparse(data, 10, &mut out).unwrap_err().1;
            assert!(e.contains(what), "{data:?}: {e}");
        }
        assert_eq!(unsparse(&[7, 1, 8, 0, 9], 10, &mut out), Ok(()));
        assert_eq!(out, [7, 8, 9, 7, 7, 7, 7, 7, 7, 7]);
    }

    #[test]
    fn version_3_codecs_are_chosen_and_refused_in_version_2() {
        // Plane 7 constant, plane 6 skewed (rANS), plane 5 uniform (stored), plane 4 one value
        // but at about 1 row in 1000 (sparse), plane 0 one value but vouching (neither zero
        // nor constant).
        let mut rng = grainfield_testkit::Rng::new(0x2545_f491_4f6c_dd1d);
        let words: Vec<u64> = (0..5000u64)
            .map(|_| {
                let s = rng.next_u64();
                let skew = match s % 40 {
                    0..=27 => 0x40,
                    k => 0x41 + (k - 28) / 3,
                };
                let rare = if s % 1000 == 1 { 0x33 } else { 0x22 };
                0x3f00_0000_0000_0000 | skew << 48 | (s >> 8) & 0xff << 40 | rare << 32 | 5
            })
            .collect();
        let (mut out, mut plane, mut back) = (Vec::new(), PlaneEncoder::default(), Vec::new());
        put_planes(&mut out, &words, 8, 6, &mut plane, true, Codecs::V3);
        let mut codecs = Vec::new();
        let mut at = 0;
        while at < out.len() {
            codecs.push(out[at]);
            at += PLANE_DESCRIPTOR_LEN + u32::from_le_bytes(out[at + 1..at + 5].try_into().unwrap()) as usize;
        }
        assert_eq!(
            codecs,
            [
                PLANE_DEFLATE,
                2,
                2,
                2,
                PLANE_SPARSE,
                PLANE_STORED,
                PLANE_RANS,
                PLANE_CONSTANT
            ]
        );
        let mut scratch = Scratch::default();
        let mut at = 0;
        get_planes(&out, &mut at, words.len(), 8, &mut back, &mut scratch, true, Codecs::V3).unwrap();
        assert_eq!(back, words);
        let mut at = 0;
        let e = get_planes(&out, &mut at, words.len(), 8, &mut back, &mut scratch, true, Codecs::V2).unwrap_err();
        assert!(
            e.1.contains("unknown plane codec 6 (0 stored, 1 deflate, 2 zero, 3 packed)"),
            "{e:?}"
        );
        // A constant or rANS plane 0 where it has to vouch for the rows is refused.
        let mut one = vec![PLANE_CONSTANT];
        one.extend_from_slice(&1u32.to_le_bytes());
        one.push(5);
        let mut at = 0;
        let e = get_planes(&one, &mut at, 10, 8, &mut back, &mut scratch, true, Codecs::V3).unwrap_err();
        assert!(e.1.contains("cannot vouch"), "{e:?}");
        let r = rans::encode(&[0u8, 1, 0, 0]).unwrap();
        let mut bad = vec![PLANE_RANS];
        bad.extend_from_slice(&(r.len() as u32).to_le_bytes());
        bad.extend_from_slice(&r);
        let mut at = 0;
        let e = get_planes(&bad, &mut at, 1 << 30, 8, &mut back, &mut scratch, true, Codecs::V3).unwrap_err();
        assert!(e.1.contains("cannot be vouched for"), "{e:?}");

        // Version 4: the same planes with zstd where version 3 has rANS; codec 7 is unknown
        // to version 3 and codec 5 to version 4; a zstd plane 0 cannot vouch for more rows
        // than 1032 a byte, and a zstd frame that decompresses to other than n bytes is refused.
        let mut out4 = Vec::new();
        put_planes(&mut out4, &words, 8, 6, &mut plane, true, Codecs::V4);
        let mut codecs4 = Vec::new();
        let mut at = 0;
        while at < out4.len() {
            codecs4.push(out4[at]);
            at += PLANE_DESCRIPTOR_LEN + u32::from_le_bytes(out4[at + 1..at + 5].try_into().unwrap()) as usize;
        }
        // Plane 0 (vouching, one value, deflate in version 3) goes to zstd too: deflate must be
        // 512 bytes smaller than the entropy coder's payload to be chosen.
        assert_eq!(
            codecs4,
            [
                PLANE_ZSTD,
                2,
                2,
                2,
                PLANE_SPARSE,
                PLANE_STORED,
                PLANE_ZSTD,
                PLANE_CONSTANT
            ]
        );
        let mut at = 0;
        get_planes(
            &out4,
            &mut at,
            words.len(),
            8,
            &mut back,
            &mut scratch,
            true,
            Codecs::V4,
        )
        .unwrap();
        assert_eq!(back, words);
        let mut at = 0;
        let e = get_planes(
            &out4,
            &mut at,
            words.len(),
            8,
            &mut back,
            &mut scratch,
            true,
            Codecs::V3,
        )
        .unwrap_err();
        assert!(e.1.contains("unknown plane codec 7"), "{e:?}");
        let mut at = 0;
        let e = get_planes(&out, &mut at, words.len(), 8, &mut back, &mut scratch, true, Codecs::V4).unwrap_err();
        assert!(e.1.contains("unknown plane codec 5") && e.1.contains("7 zstd"), "{e:?}");
        let z = zstd::bulk::compress(&[0u8, 1, 0, 0], 3).unwrap();
        let mut bad = vec![PLANE_ZSTD];
        bad.extend_from_slice(&(z.len() as u32).to_le_bytes());
        bad.extend_from_slice(&z);
        let mut at = 0;
        let e = get_planes(&bad, &mut at, 1 << 30, 8, &mut back, &mut scratch, true, Codecs::V4).unwrap_err();
        assert!(e.1.contains("cannot be vouched for"), "{e:?}");
        for n in [3, 5] {
            let mut at = 0;
            let e = get_planes(&bad, &mut at, n, 8, &mut back, &mut scratch, false, Codecs::V4).unwrap_err();
            let says_n = e.1.contains(&format!("expected {n}")) || e.1.contains(&format!("to {n} bytes"));
            assert!(e.1.contains("zstd frame") && says_n, "{e:?}");
        }
    }
}
