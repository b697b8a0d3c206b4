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

/// Appends `v` to `out` at `precision` in the `{:e}` layout of the module head (`nan` for NaN).
pub fn push_number(out: &mut Vec<u8>, v: f64, precision: TextPrecision, buffer: &mut zmij::Buffer) {
    if !v.is_finite() {
        out.extend_from_slice(match v {
            f64::INFINITY => b"inf",
            f64::NEG_INFINITY => b"-inf",
            _ => b"nan",
        });
        return;
    }
    match precision {
        TextPrecision::Double => push_as_exponential(out, buffer.format_finite(v).as_bytes()),
        TextPrecision::Single => {
            let single = v as f32;
            if single.is_finite() {
                push_as_exponential(out, buffer.format_finite(single).as_bytes());
            } else {
                // Beyond f32's range: the nearest f32 is an infinity.
                out.extend_from_slice(if single > 0.0 { b"inf" } else { b"-inf" });
            }
        }
        TextPrecision::Digits(d) => push_digits(out, v, d.clamp(1, MAX_DIGITS)),
    }
}

/// Rewrites `zmij`'s text of a finite value (`-0.00125`, `1250.0`, `1.25e-7`, `1e+20`) into
/// the `{:e}` layout: the significant digits without leading or trailing zeros, one before the
/// point, and the decimal exponent. Slices, no per-digit loop but the zero counts: this runs
/// once per value of a 60 MB table, and a byte-by-byte rewrite cost more than `zmij` itself.
fn push_as_exponential(out: &mut Vec<u8>, text: &[u8]) {
    let (negative, text) = match text.split_first() {
        Some((b'-', rest)) => (true, rest),
        _ => (false, text),
    };
    let (mantissa, exponent) = match text.iter().rposition(|&c| c == b'e') {
        Some(k) => (&text[..k], parse_exponent(&text[k + 1..])),
        None => (text, 0),
    };
    let (int, frac) = match mantissa.iter().position(|&c| c == b'.') {
        Some(k) => (&mantissa[..k], &mantissa[k + 1..]),
        None => (mantissa, &[][..]),
    };
    let frac = trim_trailing_zeros(frac);
    if negative {
        out.push(b'-');
    }
    // (first digit, the digits after it in the integer part, the fraction, exponent)
    let (first, int_rest, frac, exponent) = if int != b"0" {
        let int_rest = &int[1..];
        let int_rest = if frac.is_empty() {
            trim_trailing_zeros(int_rest)
        } else {
            int_rest
        };
        (int[0], int_rest, frac, exponent + int.len() as i32 - 1)
    } else {
        let zeros = frac.iter().take_while(|&&c| c == b'0').count();
        if zeros == frac.len() {
            out.extend_from_slice(b"0e0");
            return;
        }
        (frac[zeros], &[][..], &frac[zeros + 1..], exponent - zeros as i32 - 1)
    };
    out.push(first);
    if !int_rest.is_empty() || !frac.is_empty() {
        out.push(b'.');
        out.extend_from_slice(int_rest);
        out.extend_from_slice(frac);
    }
    out.push(b'e');
    push_exponent(out, exponent);
}

fn trim_trailing_zeros(digits: &[u8]) -> &[u8] {
    let end = digits.len() - digits.iter().rev().take_while(|&&c| c == b'0').count();
    &digits[..end]
}

fn parse_exponent(text: &[u8]) -> i32 {
    let (sign, digits) = match text.split_first() {
        Some((b'-', rest)) => (-1, rest),
        Some((b'+', rest)) => (1, rest),
        _ => (1, text),
    };
    sign * digits.iter().fold(0i32, |n, &c| 10 * n + i32::from(c - b'0'))
}

/// A decimal exponent of an f64 (|n| ≤ 324): sign and up to three digits.
fn push_exponent(out: &mut Vec<u8>, n: i32) {
    if n < 0 {
        out.push(b'-');
    }
    let n = n.unsigned_abs();
    if n >= 100 {
        out.push(b'0' + (n / 100) as u8);
    }
    if n >= 10 {
        out.push(b'0' + (n / 10 % 10) as u8);
    }
    out.push(b'0' + (n % 10) as u8);
}

/// `v` rounded to `digits` significant digits (the standard library's correctly rounded
/// `{:.N$e}`), trailing zeros of the mantissa dropped.
fn push_digits(out: &mut Vec<u8>, v: f64, digits: u8) {
    use std::io::Write as _;
    let start = out.len();
    let _ = write!(out, "{:.*e}", usize::from(digits) - 1, v);
    let Some(e) = out[start..].iter().position(|&c| c == b'e').map(|k| start + k) else {
        return;
    };
    let Some(point) = out[start..e].iter().position(|&c| c == b'.').map(|k| start + k) else {
        return;
    };
    let mut end = e;
    while out[end - 1] == b'0' {
        end -= 1;
    }
    if end == point + 1 {
        end = point;
    }
    out.drain(end..e);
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
