//! Property tests of the two config loaders: whatever TOML text they are given, they return
//! a config or an error naming the file — never a panic, never an allocation the text asks
//! for (the probe memory check and the insertion's jamming check come before any).
//!
//! Two generators: arbitrary text (mostly not TOML: the parser's errors), and the good
//! configs of `tests/good/` with one value replaced by an arbitrary number, boolean or
//! string, or one line dropped (the validators' errors, the part that can go wrong).

use std::path::Path;

use grainfield_config::average::LoadedConfig;
use grainfield_config::simulate::LoadedSimulateConfig;
use proptest::prelude::*;

fn good(name: &str) -> String {
    std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/good").join(name)).unwrap()
}

/// Any value TOML can hold where a number is expected, the extremes included.
fn value() -> impl Strategy<Value = String> {
    prop_oneof![
        any::<f64>().prop_map(|v| format!("{v:?}").replace("NaN", "nan")),
        any::<i64>().prop_map(|v| v.to_string()),
        Just("0".to_string()),
        Just("-0.0".to_string()),
        Just("1e300".to_string()),
        Just("1e-300".to_string()),
        Just("inf".to_string()),
        Just("nan".to_string()),
        Just("18446744073709551615".to_string()),
        Just("true".to_string()),
        Just("\"text\"".to_string()),
        Just("[]".to_string()),
        Just("[1e9, 1e9, 1e9]".to_string()),
    ]
}

/// `text` with the `k`-th number (counted over the whole text) replaced by `v`, or, when
/// `drop` is set, with the line of that number removed.
fn mutate(text: &str, k: usize, v: &str, drop: bool) -> String {
    let re_like: Vec<(usize, usize)> = {
        let b = text.as_bytes();
        let mut spans = Vec::new();
        let mut i = 0;
        while i < b.len() {
            let starts = (b[i].is_ascii_digit() || b[i] == b'-') && (i == 0 || !b[i - 1].is_ascii_alphanumeric());
            if starts {
                let mut j = i + 1;
                while j < b.len() && (b[j].is_ascii_alphanumeric() || b"._-+".contains(&b[j])) {
                    j += 1;
                }
                spans.push((i, j));
                i = j;
            } else {
                i += 1;
            }
        }
        spans
    };
    let (a, b) = re_like[k % re_like.len()];
    if drop {
        let start = text[..a].rfind('\n').map_or(0, |p| p + 1);
        let end = text[b..].find('\n').map_or(text.len(), |p| b + p + 1);
        format!("{}{}", &text[..start], &text[end..])
    } else {
        format!("{}{v}{}", &text[..a], &text[b..])
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 2000, failure_persistence: None, ..ProptestConfig::default() })]

    // Proves: arbitrary text is a config or an error naming the file, for both loaders.
    #[test]
    fn any_text_is_a_config_or_an_error(text in "\\PC{0,200}") {
        if let Err(e) = LoadedConfig::from_str(&text, Path::new("a.toml")) {
            prop_assert!(e.to_string().starts_with("a.toml"), "{e}");
        }
        if let Err(e) = LoadedSimulateConfig::from_str(&text, Path::new("s.toml")) {
            prop_assert!(e.to_string().starts_with("s.toml"), "{e}");
        }
    }

    // Proves: one value of a good average config replaced by anything (or its line dropped)
    // gives a config whose probe set builds, or an error naming the file; never a panic.
    #[test]
    fn a_mutated_average_config_loads_or_is_refused(k in 0usize..64, v in value(), drop in any::<bool>()) {
        let text = mutate(&good("average.toml"), k, &v, drop);
        match LoadedConfig::from_str(&text, Path::new("a.toml")) {
            Ok(c) => {
                let p = c.probe_set();
                prop_assert!(p.is_ok(), "accepted, but the probes fail: {:?}\n{text}", p.err());
            }
            Err(e) => prop_assert!(e.to_string().starts_with("a.toml: "), "{e}"),
        }
    }

    // Proves: likewise for the simulate config; an accepted one has a countable step count.
    #[test]
    fn a_mutated_simulate_config_loads_or_is_refused(k in 0usize..64, v in value(), drop in any::<bool>()) {
        let text = mutate(&good("simulate.toml"), k, &v, drop);
        match LoadedSimulateConfig::from_str(&text, Path::new("s.toml")) {
            Ok(c) => prop_assert!(c.step_count().is_ok()),
            Err(e) => prop_assert!(e.to_string().starts_with("s.toml: "), "{e}"),
        }
    }
}
