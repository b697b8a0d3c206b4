//! Order-0 rANS (range asymmetric numeral systems, J. Duda 2013; the 32-bit state with 16-bit
//! renormalisation of F. Giesen's `rans_word`), eight interleaved states, 12-bit frequencies:
//! the plane codec [`super::planes::PLANE_RANS`] of version 3. Written for this format (no
//! crate): it codes a byte plane close to its order-0 entropy (deflate's Huffman codes cannot
//! go below 1 bit per byte, and the sign/exponent planes of DEM output are that skewed) and
//! decodes faster than inflating, with one 16 KiB table per plane instead of Huffman tables
//! (docs/formats.md compares it with deflate and zstd on real planes).
//!
//! Payload (the byte layout is also in `docs/formats.md`):
//!
//! - 32 bytes: the set of symbols present, bit s (byte ⌊s/8⌋, bit s mod 8, least significant
//!   first) set when byte value s occurs; at least 2 symbols;
//! - for each present symbol in increasing order its frequency f_s (1 ≤ f_s ≤ 4095) as LEB128
//!   (7 bits a byte, least significant group first, high bit = more follows; 1 or 2 bytes, no
//!   redundant zero group); Σ f_s = 4096; c_s = Σ_{t<s} f_t;
//! - 8 × u32: the decoder's initial states x_0 … x_7, each in [2¹⁶, 2³²);
//! - u16 words (an even number of bytes remains), read in order.
//!
//! Decoding row k (k = 0, 1, …, n − 1) uses state j = k mod 8: slot = x_j mod 4096, the row's
//! byte is the symbol s with c_s ≤ slot < c_s + f_s, x_j ← f_s ⌊x_j / 4096⌋ + slot − c_s, and
//! if then x_j < 2¹⁶, x_j ← x_j · 2¹⁶ + (next word). After the last row every state is exactly
//! 2¹⁶ and every word has been read; anything else is a corrupt plane.

/// Bits of the frequencies: they sum to 2^SCALE_BITS.
pub const SCALE_BITS: u32 = 12;
const M: u32 = 1 << SCALE_BITS;
/// Lower bound of a state (and the encoder's initial state).
const L: u32 = 1 << 16;
/// Interleaved states.
const WAYS: usize = 8;
/// Bytes of the symbol set.
const SET_LEN: usize = 32;

/// The decoding table of one plane: per slot, symbol | f << 8 | (slot − c) << 20 (f ≤ 4095
/// fits its 12 bits), and the plane's words.
pub struct Table(Box<[u32; M as usize]>, Vec<u16>);

impl Default for Table {
    fn default() -> Self {
        Table(Box::new([0; M as usize]), Vec::new())
    }
}

/// Frequencies summing to `M` for the byte counts `count` of `n` bytes (at least 2 distinct),
/// every present symbol at least 1, hence every one at most `M` − 1.
fn normalise(count: &[u32; 256], n: usize) -> [u32; 256] {
    let mut f = [0u32; 256];
    let mut sum = 0u32;
    for s in 0..256 {
        if count[s] > 0 {
            let x = ((u64::from(count[s]) * u64::from(M) + n as u64 / 2) / n as u64) as u32;
            f[s] = x.max(1);
            sum += f[s];
        }
    }
    // Give or take the difference from the most frequent symbols (one unit at a time from
    // the largest keeps every frequency at least 1).
    while sum != M {
        let big = (0..256)
            .max_by_key(|&s| (f[s], std::cmp::Reverse(s)))
            .expect("256 symbols");
        if sum < M {
            f[big] += M - sum;
            sum = M;
        } else {
            // sum > M ≥ 256 · 16 means the largest is above 16.
            let take = (sum - M).min(f[big] - 1);
            f[big] -= take;
            sum -= take;
        }
    }
    f
}

/// The payload of `plane`, or None when it has fewer than 2 distinct bytes.
pub fn encode(plane: &[u8]) -> Option<Vec<u8>> {
    let mut count = [0u32; 256];
    for &x in plane {
        count[x as usize] += 1;
    }
    if count.iter().filter(|&&c| c > 0).count() < 2 {
        return None;
    }
    let freq = normalise(&count, plane.len());
    let mut cum = [0u32; 257];
    for s in 0..256 {
        cum[s + 1] = cum[s] + freq[s];
    }
    let mut out = Vec::with_capacity(SET_LEN + 512 + 16 + plane.len());
    let mut set = [0u8; SET_LEN];
    for s in 0..256 {
        if freq[s] > 0 {
            set[s / 8] |= 1 << (s % 8);
        }
    }
    out.extend_from_slice(&set);
    for &f in freq.iter().filter(|&&f| f > 0) {
        if f < 128 {
            out.push(f as u8);
        } else {
            out.push((f & 127) as u8 | 128);
            out.push((f >> 7) as u8);
        }
    }
    let mut x = [L; WAYS];
    let mut words: Vec<u16> = Vec::with_capacity(plane.len() / 2 + 8);
    for k in (0..plane.len()).rev() {
        let s = plane[k] as usize;
        let (f, c) = (freq[s], cum[s]);
        let st = &mut x[k % WAYS];
        if *st >= f << (32 - SCALE_BITS) {
            words.push(*st as u16);
            *st >>= 16;
        }
        *st = ((*st / f) << SCALE_BITS) + (*st % f) + c;
    }
    for st in x {
        out.extend_from_slice(&st.to_le_bytes());
    }
    for w in words.iter().rev() {
        out.extend_from_slice(&w.to_le_bytes());
    }
    Some(out)
}

/// One decoding step of state `x`; the renormalisation word, if needed, is word `used` of
/// `win` (then `used` + 1).
#[inline(always)]
fn step(x: &mut u32, t: &[u32; M as usize], win: &[u16; WAYS], used: &mut usize) -> u8 {
    let e = t[(*x & (M - 1)) as usize];
    let s = ((e >> 8) & (M - 1)) * (*x >> SCALE_BITS) + (e >> 20);
    let need = s < L;
    let w = u32::from(win[*used & (WAYS - 1)]);
    *x = if need { s << 16 | w } else { s };
    *used += usize::from(need);
    e as u8
}

/// Decodes the payload `data` of `n` rows into `out` (cleared, then `n` bytes); (offset within
/// `data`, message) on a corrupt payload.
pub fn decode(data: &[u8], n: usize, table: &mut Table, out: &mut Vec<u8>) -> Result<(), (usize, String)> {
    if data.len() < SET_LEN {
        return Err((0, format!("rANS plane of {} bytes has no symbol set", data.len())));
    }
    let mut at = SET_LEN;
    let mut cum = 0u32;
    let mut k = 0usize;
    for s in 0..256usize {
        if data[s / 8] >> (s % 8) & 1 == 0 {
            continue;
        }
        let f_at = at;
        let lo = *data.get(at).ok_or((at, "rANS frequency table cut short".to_string()))?;
        at += 1;
        let f = if lo & 128 == 0 {
            u32::from(lo)
        } else {
            let hi = *data.get(at).ok_or((at, "rANS frequency table cut short".to_string()))?;
            at += 1;
            if hi == 0 || hi & 128 != 0 {
                return Err((
                    f_at,
                    format!("rANS frequency of symbol {s}: bad LEB128 bytes {lo:#x} {hi:#x}"),
                ));
            }
            u32::from(lo & 127) | u32::from(hi) << 7
        };
        if f == 0 || f >= M || cum + f > M {
            return Err((
                f_at,
                format!("rANS frequency {f} of symbol {s}: frequencies must be 1 to 4095 and sum to 4096"),
            ));
        }
        for slot in cum..cum + f {
            table.0[slot as usize] = s as u32 | f << 8 | (slot - cum) << 20;
        }
        cum += f;
        k += 1;
    }
    if k < 2 || cum != M {
        return Err((
            0,
            format!("rANS plane with {k} symbols and frequencies summing to {cum}, expected at least 2 and 4096"),
        ));
    }
    if data.len() - at < 4 * WAYS || !(data.len() - at).is_multiple_of(2) {
        return Err((
            at,
            format!(
                "rANS plane: {} bytes after the frequencies, expected {} bytes of states and whole 2-byte words",
                data.len() - at,
                4 * WAYS
            ),
        ));
    }
    let mut x = [0u32; WAYS];
    for (j, st) in x.iter_mut().enumerate() {
        *st = u32::from_le_bytes(data[at + 4 * j..at + 4 * j + 4].try_into().expect("4 bytes"));
        if *st < L {
            return Err((at + 4 * j, format!("rANS state {j} is {st}, below 2^16")));
        }
    }
    at += 4 * WAYS;
    let words = &data[at..];
    let nw = words.len() / 2;
    table.1.clear();
    table
        .1
        .extend(words.chunks_exact(2).map(|w| u16::from_le_bytes([w[0], w[1]])));
    let w16 = &table.1[..];
    let t = &*table.0;
    out.clear();
    out.resize(n, 0);
    let mut pos = 0usize;
    // Fast path: eight rows, one per state, while eight words are certainly there (each row
    // reads at most one, from a window of eight words); the renormalisation is branch-free.
    let mut xs = x;
    let mut row = 0usize;
    for chunk in out.chunks_exact_mut(WAYS) {
        if pos + WAYS > nw {
            break;
        }
        let win: &[u16; WAYS] = w16[pos..pos + WAYS].try_into().expect("WAYS words");
        let mut used = 0usize;
        let mut bytes = [0u8; WAYS];
        for j in 0..WAYS {
            bytes[j] = step(&mut xs[j], t, win, &mut used);
        }
        chunk.copy_from_slice(&bytes);
        pos += used;
        row += WAYS;
    }
    let mut x = xs;
    // The rest, one row at a time, every word read checked.
    for (r, b) in out.iter_mut().enumerate().skip(row) {
        let j = r % WAYS;
        let st = x[j];
        let e = t[(st & (M - 1)) as usize];
        *b = e as u8;
        let mut st = ((e >> 8) & (M - 1)) * (st >> SCALE_BITS) + (e >> 20);
        if st < L {
            if pos == nw {
                return Err((at + 2 * pos, format!("rANS plane: the words run out at row {r} of {n}")));
            }
            st = st << 16 | u32::from(w16[pos]);
            pos += 1;
        }
        x[j] = st;
    }
    if x != [L; WAYS] || pos != nw {
        return Err((
            at + 2 * pos,
            format!(
                "rANS plane does not end cleanly after {n} rows ({} of {nw} words read, final states {x:?}, expected all 65536)",
                pos
            ),
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rng(seed: u64) -> impl FnMut() -> u64 {
        let mut r = grainfield_testkit::Rng::new(seed);
        move || r.next_u64()
    }

    /// Planes of many shapes: two symbols, one dominant symbol, skewed, uniform over 256, a
    /// handful, every length from 0 to 40 and some large ones.
    fn planes() -> Vec<Vec<u8>> {
        let mut r = rng(0x1234_5678_9abc_def1);
        let mut v = Vec::new();
        for n in (0..41).chain([63, 64, 65, 1000, 4095, 4096, 4097, 30_001]) {
            v.push((0..n).map(|k| (k % 2) as u8).collect());
            v.push((0..n).map(|_| if r().is_multiple_of(1000) { 7 } else { 200 }).collect());
            v.push((0..n).map(|_| (r() % 256) as u8).collect());
            v.push((0..n).map(|_| (r() % 5) as u8 * 50).collect());
            // Geometric: symbol s with probability 2^-(s+1).
            v.push((0..n).map(|_| (r() | 1 << 40).trailing_zeros() as u8).collect());
            let mut p: Vec<u8> = (0..n).map(|_| 9).collect();
            if n > 1 {
                p[n - 1] = 10;
            }
            v.push(p);
        }
        v
    }

    #[test]
    fn round_trips_and_approaches_the_entropy() {
        let mut t = Table::default();
        let mut out = Vec::new();
        for p in planes() {
            let Some(c) = encode(&p) else {
                let distinct = p.iter().collect::<std::collections::BTreeSet<_>>().len();
                assert!(distinct < 2, "{} bytes, {distinct} distinct", p.len());
                continue;
            };
            decode(&c, p.len(), &mut t, &mut out).unwrap();
            assert_eq!(out, p);
            if p.len() > 4000 {
                let mut count = [0f64; 256];
                p.iter().for_each(|&x| count[x as usize] += 1.0);
                let n = p.len() as f64;
                let h: f64 = count
                    .iter()
                    .filter(|&&c| c > 0.0)
                    .map(|&c| -c * (c / n).log2())
                    .sum::<f64>()
                    / 8.0;
                // Table and states: at most 32 + 2·256 + 16 bytes; coding loss from 12-bit
                // frequencies about 1 %.
                assert!((c.len() as f64) < 1.02 * h + 600.0, "{} > entropy {h}", c.len());
            }
        }
    }

    #[test]
    fn wrong_row_counts_and_every_corruption_are_errors_or_other_bytes_never_panics() {
        let mut t = Table::default();
        let mut out = Vec::new();
        let mut r = rng(77);
        let p: Vec<u8> = (0..3000).map(|_| (r() % 7) as u8 * 3).collect();
        let c = encode(&p).unwrap();
        for n in [0, 1, 2999, 3001, 6000] {
            assert!(decode(&c, n, &mut t, &mut out).is_err(), "{n} rows");
        }
        for cut in 0..c.len() {
            assert!(decode(&c[..cut], p.len(), &mut t, &mut out).is_err(), "cut at {cut}");
        }
        let mut wrong = 0;
        for at in 0..c.len() {
            for x in [1u8, 0x80, 0xff] {
                let mut b = c.clone();
                b[at] ^= x;
                match decode(&b, p.len(), &mut t, &mut out) {
                    Err(_) => {}
                    Ok(()) => {
                        assert_eq!(out.len(), p.len());
                        wrong += 1;
                    }
                }
            }
        }
        // rANS has no check bits, but a changed state, frequency or word almost always leaves
        // the final states off 2^16.
        println!("{wrong} of {} byte changes decoded without an error", 3 * c.len());
        assert!(wrong * 100 < 3 * c.len(), "{wrong} of {} flips decoded", 3 * c.len());
        // Hand-made bad tables.
        let mut bad = vec![0u8; 32];
        bad[0] = 0b11;
        for (tail, what) in [
            (vec![], "cut short"),
            (vec![0x80, 0x20], "frequencies must be"), // 4096 for symbol 0
            (vec![0x81, 0x00], "bad LEB128"),
            (vec![1, 1], "summing to 2"),
            (vec![0x80, 0x10, 0x80, 0x10], "sum to 4096"), // 2048 + 2048: ok, then no states
        ] {
            let mut b = bad.clone();
            b.extend_from_slice(&tail);
            let e = decode(&b, 10, &mut t, &mut out).unwrap_err().1;
            assert!(
                e.contains(what) || what == "sum to 4096" && e.contains("32 bytes of states"),
                "{e}"
            );
        }
    }
}
