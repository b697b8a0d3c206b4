//! Spoiling one value of a text dump on disk, for the tests that check a reader names the
//! bad row: the last value of the file's last line, replaced.

use std::path::Path;

/// Replaces the last whitespace-separated value of the last line of the file `path` by
/// `with(value)`; returns `name:line` of that line (the file name and its 1-based line), as
/// readers name it in their errors.
pub fn replace_last_value(path: &Path, with: impl Fn(&str) -> String) -> String {
    let text = std::fs::read_to_string(path).expect("reading the dump");
    let mut lines: Vec<String> = text.lines().map(String::from).collect();
    let last = lines.len() - 1;
    let (rest, value) = lines[last].rsplit_once(' ').expect("a line of several values");
    lines[last] = format!("{rest} {}", with(value));
    std::fs::write(path, lines.join("\n") + "\n").expect("writing the dump");
    format!("{}:{}", path.file_name().expect("a file").to_string_lossy(), last + 1)
}

#[cfg(test)]
mod tests {
    use super::*;

    // Proves: only the last value of the last line changes, and the line is named 1-based.
    #[test]
    fn the_last_value_of_the_last_line() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("d.dump");
        std::fs::write(&path, "ITEM: ATOMS id m\n1 2.5\n2 3.5\n").unwrap();
        assert_eq!(replace_last_value(&path, |v| format!("-{v}")), "d.dump:3");
        assert_eq!(
            std::fs::read_to_string(&path).unwrap(),
            "ITEM: ATOMS id m\n1 2.5\n2 -3.5\n"
        );
    }
}
