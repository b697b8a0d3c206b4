//! Numbers as text for the field tables: [`TextPrecision`] (`[output] precision` of the
//! averaging config) and [`push_number`], which appends one value to a byte buffer.
//!
//! Every precision writes Rust's `{:e}` layout: an optional `-`, one digit, optionally `.` and
//! more digits, `e` and the decimal exponent without `+` or leading zeros (`1.25e0`,
//! `-3e-7`, `0e0`); `inf`, `-inf`, and `nan` for NaN. So any float parser reads every value
//! back.
//!
//! `double` and `single` are the shortest digits that read back to the same f64 (or f32)
//! value; they come from `zmij` (a Schubfach-class shortest formatter, several times faster
//! than the standard library's Grisu/Dragon) and are laid out here, because `zmij` writes
//! the JavaScript-like layout (`1.0`, `0.0001`, `1e+20`) instead of `{:e}`'s. The text is
//! `format!("{v:e}")`'s, byte for byte, except on exact decimal ties: when v lies exactly
//! half-way between the two nearest shortest decimals (a value with few mantissa bits whose
//! exact decimal is one digit longer than the shortest, e.g. the f64 −764885087418148.25),
//! `zmij` takes the even last digit and the standard library the larger; both read back to v.
//! Averaged fields, whose exact decimals run to dozens of digits, have no such values in
//! practice: on a million random field-like values (normal deviates times 10⁻⁶ … 10⁶) the text
//! is byte for byte std's; on a million random bit patterns 2.5 in 10⁴ are ties (nearly all
//! integers above 2⁴⁹ with a fraction of a few bits).

use serde::de::{self, Deserializer, Visitor};
use serde::Deserialize;

/// How many digits a text output writes per value (`[output] precision`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum TextPrecision {
    /// The shortest text that reads back to the same f64 (lossless; the default).
    #[default]
    Double,
    /// The value rounded to the nearest f32, written as the shortest text that reads back to
    /// that f32 (at most 9 significant digits).
    Single,
    /// The value rounded to this many significant digits (1 to 17), trailing zeros of the
    /// mantissa dropped: 6 is MercuryCG's default output (C++ streams' precision 6).
    Digits(u8),
}

/// The largest `digits` precision: 17 significant digits represent every f64 exactly.
pub const MAX_DIGITS: u8 = 17;

impl<'de> Deserialize<'de> for TextPrecision {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct PrecisionVisitor;
        impl Visitor<'_> for PrecisionVisitor {
            type Value = TextPrecision;

            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                write!(
                    f,
                    "\"double\", \"single\" or a number of significant digits from 1 to {MAX_DIGITS}"
                )
            }

            fn visit_str<E: de::Error>(self, s: &str) -> Result<TextPrecision, E> {
                match s {
                    "double" => Ok(TextPrecision::Double),
                    "single" => Ok(TextPrecision::Single),
                    _ => Err(E::invalid_value(de::Unexpected::Str(s), &self)),
                }
            }

            fn visit_i64<E: de::Error>(self, n: i64) -> Result<TextPrecision, E> {
                match u8::try_from(n) {
                    Ok(d) if (1..=MAX_DIGITS).contains(&d) => Ok(TextPrecision::Digits(d)),
                    _ => Err(E::invalid_value(de::Unexpected::Signed(n), &self)),
                }
            }

            fn visit_u64<E: de::Error>(self, n: u64) -> Result<TextPrecision, E> {
                self.visit_i64(i64::try_from(n).unwrap_or(i64::MAX))
            }
        }
        d.deserialize_any(PrecisionVisitor)
    }
}

impl TextPrecision {
    /// The name used in configs and file headers: `double`, `single` or the digit count.
    pub fn describe(self) -> String {
        match self {
            TextPrecision::Double => "double".into(),
            TextPrecision::Single => "single".into(),
            TextPrecision::Digits(d) => format!("{d} significant digits"),
        }
    }
}

/// Room for one number's text in [`write_number`]: the longest `{:e}` text of an f64 is 24
/// bytes (`-`, 17 digits, `.`, `e-308`), and the slot leaves 8 more, so a caller can put a
/// separator after the text and copy whole slots (fixed-size copies, no length-dependent
/// `memcpy` call per value).
pub const NUMBER_SLOT: usize = 32;

/// The longest text [`write_number`] writes.
pub const MAX_NUMBER_LEN: usize = 24;

/// Appends `v` to `out` at `precision` in the `{:e}` layout of the module head (`nan` for NaN).
pub fn push_number(out: &mut Vec<u8>, v: f64, precision: TextPrecision, buffer: &mut zmij::Buffer) {
    let mut slot = [0u8; NUMBER_SLOT];
    let n = write_number(&mut slot, v, precision, buffer);
    out.extend_from_slice(&slot[..n]);
}

/// Writes `v` at `precision` in the `{:e}` layout of the module head to the start of `slot`;
/// returns the text's length (at most [`MAX_NUMBER_LEN`]). The bytes after it are left as
/// they were or overwritten with scratch.
#[inline]
pub fn write_number(
    slot: &mut [u8; NUMBER_SLOT],
    v: f64,
    precision: TextPrecision,
    buffer: &mut zmij::Buffer,
) -> usize {
    if !v.is_finite() {
        let text: &[u8] = match v {
            f64::INFINITY => b"inf",
            f64::NEG_INFINITY => b"-inf",
            _ => b"nan",
        };
        slot[..text.len()].copy_from_slice(text);
        return text.len();
    }
    match precision {
        TextPrecision::Double => exponential_from_zmij(slot, buffer.format_finite(v).as_bytes()),
        TextPrecision::Single => {
            let single = v as f32;
            if single.is_finite() {
                exponential_from_zmij(slot, buffer.format_finite(single).as_bytes())
            } else {
                // Beyond f32's range: the nearest f32 is an infinity.
                let text: &[u8] = if single > 0.0 { b"inf" } else { b"-inf" };
                slot[..text.len()].copy_from_slice(text);
                text.len()
            }
        }
        TextPrecision::Digits(d) => write_digits(slot, v, d.clamp(1, MAX_DIGITS)),
    }
}

/// Rewrites `zmij`'s text `t` of a finite value into the `{:e}` layout in `slot`; returns its
/// length. `zmij` writes one of (sign aside):
/// - fixed `I.F`, for decimal exponents −5…15 (f64) or −6…12 (f32): `1250.0`, `12.5`,
///   `0.00125`; the significant digits are I and F without the leading and trailing zeros;
/// - exponential `D[.DDD]e±X`: `1.25e-7`, `1e+20`, already `{:e}`'s but for the `+`.
///
/// Only `t` is read and `slot` only written, each run of digits moved by [`copy_short`]: this
/// runs once per value of a 60 MB table, and both the earlier rewrite (a `memcpy` call per
/// piece) and a rewrite through a scratch array (stores read back at once, which the CPU
/// cannot forward) cost as much as `zmij` itself or more.
#[inline]
fn exponential_from_zmij(slot: &mut [u8; NUMBER_SLOT], t: &[u8]) -> usize {
    let len = t.len();
    let sign = usize::from(t[0] == b'-');
    slot[0] = b'-';
    // The exponent's `e` is 3 to 5 bytes from the end (`e-7`, `e+20`, `e-308`); a fixed text
    // has none.
    if let Some(e) = (3..=5).filter(|&k| k <= len).map(|k| len - k).find(|&k| t[k] == b'e') {
        copy_short(&mut slot[..e], &t[..e]);
        slot[e] = b'e';
        let exp_start = if t[e + 1] == b'+' { e + 2 } else { e + 1 };
        copy_short(&mut slot[e + 1..], &t[exp_start..]);
        return e + 1 + (len - exp_start);
    }
    let point = sign
        + t[sign..]
            .iter()
            .position(|&c| c == b'.')
            .expect("zmij's fixed text has a point");
    // The first significant digit and the exponent.
    let (first, exponent) = if t[sign] != b'0' {
        (sign, (point - sign) as i32 - 1)
    } else {
        let mut f = sign + 2;
        while f < len && t[f] == b'0' {
            f += 1;
        }
        if f == len {
            // ±0: `0e0` or `-0e0`.
            slot[sign..sign + 3].copy_from_slice(b"0e0");
            return sign + 3;
        }
        (f, -((f - sign - 1) as i32))
    };
    // The last significant digit: trailing zeros (and the point between them) dropped.
    let mut last = len - 1;
    while last > first && (t[last] == b'0' || t[last] == b'.') {
        last -= 1;
    }
    slot[sign] = t[first];
    let mut end = sign + 1;
    if last > first {
        slot[end] = b'.';
        end += 1;
        if first < point && last > point {
            // I's other digits, then F's, the point between them left out.
            copy_short(&mut slot[end..], &t[first + 1..point]);
            end += point - first - 1;
            copy_short(&mut slot[end..], &t[point + 1..=last]);
            end += last - point;
        } else {
            copy_short(&mut slot[end..], &t[first + 1..=last]);
            end += last - first;
        }
    }
    slot[end] = b'e';
    end + 1 + write_exponent(&mut slot[end + 1..end + 5], exponent)
}

/// Copies `src` (at most 32 bytes) to the start of `dst` with at most two fixed-size loads and
/// stores, overlapping for lengths between the sizes (as `memcpy` does inside, without its
/// call).
#[inline(always)]
fn copy_short(dst: &mut [u8], src: &[u8]) {
    let n = src.len();
    debug_assert!(n <= 32, "a run of digits is at most 17 bytes");
    if n >= 16 {
        dst[..16].copy_from_slice(&src[..16]);
        dst[n - 16..n].copy_from_slice(&src[n - 16..]);
    } else if n >= 8 {
        dst[..8].copy_from_slice(&src[..8]);
        dst[n - 8..n].copy_from_slice(&src[n - 8..]);
    } else if n >= 4 {
        dst[..4].copy_from_slice(&src[..4]);
        dst[n - 4..n].copy_from_slice(&src[n - 4..]);
    } else if n > 0 {
        // 1 to 3 bytes: the first, the middle and the last cover them.
        dst[0] = src[0];
        dst[n / 2] = src[n / 2];
        dst[n - 1] = src[n - 1];
    }
}

/// A decimal exponent of an f64 (|n| ≤ 324) as `{:e}` writes it: `-` when negative, then
/// the digits without leading zeros; returns the length.
#[inline]
fn write_exponent(out: &mut [u8], n: i32) -> usize {
    let mut k = 0;
    if n < 0 {
        out[0] = b'-';
        k = 1;
    }
    let n = n.unsigned_abs();
    if n >= 100 {
        out[k] = b'0' + (n / 100) as u8;
        k += 1;
    }
    if n >= 10 {
        out[k] = b'0' + (n / 10 % 10) as u8;
        k += 1;
    }
    out[k] = b'0' + (n % 10) as u8;
    k + 1
}

/// `v` rounded to `digits` significant digits (the standard library's correctly rounded
/// `{:.N$e}`), trailing zeros of the mantissa dropped, into `slot`; returns the length.
fn write_digits(slot: &mut [u8; NUMBER_SLOT], v: f64, digits: u8) -> usize {
    use std::io::Write as _;
    let mut cursor = std::io::Cursor::new(&mut slot[..]);
    let _ = write!(cursor, "{:.*e}", usize::from(digits) - 1, v);
    let len = usize::try_from(cursor.position()).expect("within the slot");
    let text = &slot[..len];
    let Some(e) = text.iter().position(|&c| c == b'e') else {
        return len;
    };
    let Some(point) = text[..e].iter().position(|&c| c == b'.') else {
        return len;
    };
    let mut end = e;
    while slot[end - 1] == b'0' {
        end -= 1;
    }
    if end == point + 1 {
        end = point;
    }
    slot.copy_within(e..len, end);
    end + (len - e)
}

#[cfg(test)]
mod tests {
    use super::*;
    use grainfield_testkit::Rng;

    fn text(v: f64, precision: TextPrecision) -> String {
        let mut out = Vec::new();
        push_number(&mut out, v, precision, &mut zmij::Buffer::new());
        String::from_utf8(out).unwrap()
    }

    /// Values whose layouts differ between zmij and `{:e}`: zeros, integers with trailing
    /// zeros, small numbers written without exponent, large with `e+`, the extremes.
    const EDGE_VALUES: [f64; 22] = [
        0.0,
        -0.0,
        1.0,
        -1.5,
        10.0,
        1250.0,
        1e15,
        1e16,
        1e20,
        1e21,
        0.3,
        0.001,
        0.000012345,
        1e-7,
        123456.789,
        12345678901234567890.0,
        f64::MAX,
        f64::MIN_POSITIVE,
        5e-324,
        -2.2250738585072014e-308,
        std::f64::consts::PI,
        1.0 / 3.0,
    ];

    /// True when `ours` and the standard library's `theirs` (both `{:e}` texts of `v` with the
    /// same digit count) differ only in the last digit, by one, and v lies exactly half-way
    /// between them: its exact decimal expansion (`{:.60e}`, correctly rounded, so exact for
    /// these short dyadic values) is their common prefix, a 5, and zeros.
    fn is_exact_tie(v: f64, ours: &str, theirs: &str) -> bool {
        let (mo, eo) = ours.split_once('e').unwrap();
        let (mt, et) = theirs.split_once('e').unwrap();
        if eo != et || mo.len() != mt.len() || mo.len() < 2 {
            return false;
        }
        let (po, lo) = mo.split_at(mo.len() - 1);
        let (pt, lt) = mt.split_at(mt.len() - 1);
        let (lo, lt) = (lo.as_bytes()[0], lt.as_bytes()[0]);
        if po != pt || lo.abs_diff(lt) != 1 {
            return false;
        }
        let exact = format!("{v:.60e}");
        let exact_mantissa = exact.split_once('e').unwrap().0;
        let low = lo.min(lt) as char;
        exact_mantissa
            .strip_prefix(&format!("{po}{low}5"))
            .is_some_and(|rest| rest.bytes().all(|c| c == b'0'))
    }

    /// Proves: `double` is the standard library's `{:e}` text, byte for byte, on the edge
    /// values and on a million random bit patterns (every exponent, every mantissa), except
    /// on exact decimal ties (module head), which are checked to be ties, to read back to v
    /// and to be rare; non-finite values are `inf`, `-inf`, `nan` as the CSV writer always
    /// wrote them.
    #[test]
    fn double_is_the_text_of_std_exponential_format() {
        for v in EDGE_VALUES {
            assert_eq!(text(v, TextPrecision::Double), format!("{v:e}"), "{v:?}");
        }
        let mut rng = Rng::new(12);
        let mut buffer = zmij::Buffer::new();
        let mut out = Vec::new();
        let (mut checked, mut ties) = (0, 0);
        while checked < 1_000_000 {
            let v = f64::from_bits(rng.next_u64());
            if !v.is_finite() {
                continue;
            }
            out.clear();
            push_number(&mut out, v, TextPrecision::Double, &mut buffer);
            let ours = std::str::from_utf8(&out).unwrap();
            let theirs = format!("{v:e}");
            if ours != theirs {
                assert!(is_exact_tie(v, ours, &theirs), "{v:?}: {ours} vs {theirs}");
                assert_eq!(ours.parse::<f64>().unwrap().to_bits(), v.to_bits(), "{ours}");
                ties += 1;
            }
            checked += 1;
        }
        assert!(ties < checked / 1000, "{ties} ties in {checked}");
        // Field-like values (every mantissa bit used): no tie, the text is std's exactly.
        for _ in 0..1_000_000 {
            let v = rng.normal() * 10f64.powi((rng.next_u64() % 13) as i32 - 6);
            out.clear();
            push_number(&mut out, v, TextPrecision::Double, &mut buffer);
            assert_eq!(std::str::from_utf8(&out).unwrap(), format!("{v:e}"), "{v:?}");
        }
        assert_eq!(text(f64::INFINITY, TextPrecision::Double), "inf");
        assert_eq!(text(f64::NEG_INFINITY, TextPrecision::Single), "-inf");
        assert_eq!(text(f64::NAN, TextPrecision::Digits(6)), "nan");
    }

    /// Proves: `single` is `{:e}` of the nearest f32 but for exact ties (as for `double`), it
    /// reads back to that f32, and values beyond f32's range become infinities.
    #[test]
    fn single_is_the_text_of_the_nearest_f32() {
        let mut rng = Rng::new(13);
        let random = std::iter::repeat_with(|| f64::from(f32::from_bits(rng.next_u64() as u32)));
        for v in EDGE_VALUES.into_iter().chain(random.take(200_000)) {
            let single = v as f32;
            if !single.is_finite() {
                continue;
            }
            let t = text(v, TextPrecision::Single);
            let theirs = format!("{single:e}");
            assert!(
                t == theirs || is_exact_tie(f64::from(single), &t, &theirs),
                "{v:?}: {t} vs {theirs}"
            );
            assert_eq!(t.parse::<f32>().unwrap().to_bits(), single.to_bits());
        }
        assert_eq!(text(1e300, TextPrecision::Single), "inf");
        assert_eq!(text(-1e300, TextPrecision::Single), "-inf");
    }

    /// Proves: `digits = n` is the correctly rounded n-digit value (what `{:.(n-1)e}` gives),
    /// with the mantissa's trailing zeros dropped, as C's `%g` drops them.
    #[test]
    fn digits_round_and_drop_trailing_zeros() {
        assert_eq!(text(1.0, TextPrecision::Digits(6)), "1e0");
        assert_eq!(text(1.25, TextPrecision::Digits(6)), "1.25e0");
        assert_eq!(text(123456.789, TextPrecision::Digits(6)), "1.23457e5");
        assert_eq!(text(-0.000999999, TextPrecision::Digits(3)), "-1e-3");
        assert_eq!(text(0.0, TextPrecision::Digits(6)), "0e0");
        assert_eq!(text(2.5, TextPrecision::Digits(1)), "2e0");
        let mut rng = Rng::new(14);
        for _ in 0..100_000 {
            let v = f64::from_bits(rng.next_u64());
            if !v.is_finite() {
                continue;
            }
            for d in [1u8, 6, 17] {
                let t = text(v, TextPrecision::Digits(d));
                let std_text = format!("{:.*e}", usize::from(d) - 1, v);
                let parsed: f64 = t.parse().unwrap();
                assert_eq!(
                    parsed.to_bits(),
                    std_text.parse::<f64>().unwrap().to_bits(),
                    "{v:?} {d}"
                );
                let mantissa = t.split('e').next().unwrap();
                assert!(!mantissa.contains('.') || !mantissa.ends_with('0'), "{t}");
            }
        }
    }

    /// Proves: the config values parse, and wrong ones are rejected with the accepted forms.
    #[test]
    fn precision_from_toml() {
        #[derive(Deserialize)]
        struct T {
            precision: TextPrecision,
        }
        let parse = |s: &str| toml::from_str::<T>(s).map(|t| t.precision).map_err(|e| e.to_string());
        assert_eq!(parse("precision = \"double\""), Ok(TextPrecision::Double));
        assert_eq!(parse("precision = \"single\""), Ok(TextPrecision::Single));
        assert_eq!(parse("precision = 6"), Ok(TextPrecision::Digits(6)));
        for bad in [
            "precision = 0",
            "precision = 18",
            "precision = -3",
            "precision = \"half\"",
            "precision = 6.5",
        ] {
            let e = parse(bad).unwrap_err();
            assert!(
                e.contains("\"double\", \"single\" or a number of significant digits from 1 to 17"),
                "{bad}: {e}"
            );
        }
    }
}
