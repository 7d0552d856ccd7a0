//! Text for messages: bounded quoting of input, so that a file's bytes never reach a message
//! whole and no control character of a file's bytes or name reaches one; and counts with their
//! nouns.

use std::fmt;
use std::path::Path;

/// The most characters of input an error message quotes; longer fragments are cut with an
/// ellipsis and their length in bytes.
pub const ECHO_CHARS: usize = 40;

/// `bytes` quoted for an error message: between single quotes, at most [`ECHO_CHARS`]
/// characters, control characters, the invisible ones that reorder or hide text (bidi
/// controls, zero-width marks, the byte-order mark) and bytes that are not UTF-8 escaped
/// (`\n`, `\u{7f}`, `\u{202e}`, `\xff`), and when cut, an ellipsis and the whole length
/// (`'0123…' (10485760 bytes)`).
#[must_use]
pub fn echo(bytes: &[u8]) -> String {
    let mut out = String::with_capacity(ECHO_CHARS + 24);
    out.push('\'');
    let cut = escape_into(&mut out, bytes, ECHO_CHARS).expect("writing to a String");
    if cut {
        out.push_str(&format!("…' ({} bytes)", bytes.len()));
    } else {
        out.push('\'');
    }
    out
}

/// `path` for an error message: whole and unquoted, unlike [`echo`], with the same characters
/// escaped, so that a file name met in a folder cannot clear the terminal, move the cursor or
/// start a line of its own.
#[must_use]
pub fn shown_path(path: &Path) -> Shown<'_> {
    Shown(path.as_os_str().as_encoded_bytes())
}

/// `text` (a whole message, say) as [`shown_path`] shows a path: whole, escaped, unquoted.
#[must_use]
pub fn shown(text: &str) -> Shown<'_> {
    Shown(text.as_bytes())
}

/// Bytes as [`shown_path`] and [`shown`] show them.
#[derive(Clone, Copy, Debug)]
pub struct Shown<'a>(&'a [u8]);

impl fmt::Display for Shown<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        escape_into(f, self.0, usize::MAX).map(|_| ())
    }
}

/// Writes `bytes` as [`echo`] shows them, at most `limit` characters; whether any were left.
fn escape_into(out: &mut impl fmt::Write, bytes: &[u8], limit: usize) -> Result<bool, fmt::Error> {
    let mut shown = 0;
    for chunk in bytes.utf8_chunks() {
        for c in chunk.valid().chars() {
            if shown == limit {
                return Ok(true);
            }
            if c.is_control() || is_invisible(c) {
                write!(out, "{}", c.escape_default())?;
            } else {
                out.write_char(c)?;
            }
            shown += 1;
        }
        for b in chunk.invalid() {
            if shown == limit {
                return Ok(true);
            }
            write!(out, "\\x{b:02x}")?;
            shown += 1;
        }
    }
    Ok(false)
}

/// Format characters that change how text around them shows: bidi embeddings, overrides,
/// isolates and marks, zero-width spaces and joiners, and the byte-order mark.
fn is_invisible(c: char) -> bool {
    matches!(c, '\u{061c}' | '\u{200b}'..='\u{200f}' | '\u{202a}'..='\u{202e}' | '\u{2060}'..='\u{2069}' | '\u{feff}')
}

/// `n` and `noun`, plural unless `n` is 1: "1 run", "2 runs" (English nouns whose plural
/// adds an s).
#[must_use]
pub fn counted(n: usize, noun: &str) -> String {
    if n == 1 { format!("1 {noun}") } else { format!("{n} {noun}s") }
}

/// The name of `names` within two edits (Levenshtein, in chars) of `given`, ignoring case,
/// the nearest first: what a typing slip may have meant, for a "did you mean" hint.
#[must_use]
pub fn nearest<'a>(given: &str, names: impl IntoIterator<Item = &'a str>) -> Option<&'a str> {
    let given = given.to_lowercase();
    names
        .into_iter()
        .map(|name| (edits(&given, &name.to_lowercase()), name))
        .filter(|&(d, _)| d <= 2)
        .min_by_key(|&(d, _)| d)
        .map(|(_, name)| name)
}

/// The edit (Levenshtein) distance between `a` and `b`, in chars.
fn edits(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut row: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut diagonal = row[0];
        row[0] = i + 1;
        for (j, &cb) in b.iter().enumerate() {
            let substitute = diagonal + usize::from(ca != cb);
            diagonal = row[j + 1];
            row[j + 1] = substitute.min(row[j] + 1).min(diagonal + 1);
        }
    }
    row[b.len()]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_nearest_name_is_within_two_edits_ignoring_case() {
        assert_eq!((edits("", "ab"), edits("kitten", "sitting"), edits("abc", "abc")), (2, 3, 0));
        let names = ["RightUpLeg", "RightArm", "Head"];
        assert_eq!(nearest("rightupleg", names), Some("RightUpLeg"));
        assert_eq!(nearest("RightArn", names), Some("RightArm"));
        assert_eq!(nearest("Hed", names), Some("Head"));
        assert_eq!(nearest("Neck", names), None);
    }

    #[test]
    fn echo_cuts_long_input_and_escapes_control_and_invalid_bytes() {
        assert_eq!(echo(b"x1"), "'x1'");
        assert_eq!(echo(b""), "''");
        assert_eq!(echo(b"a\x00b\n\x1b\xff\xfe"), "'a\\u{0}b\\n\\u{1b}\\xff\\xfe'");
        assert_eq!(echo("\u{feff}x\u{202e}y".as_bytes()), "'\\u{feff}x\\u{202e}y'");
        let long = vec![b'7'; 10 << 20];
        let e = echo(&long);
        assert_eq!(e, format!("'{}…' ({} bytes)", "7".repeat(ECHO_CHARS), 10 << 20));
        // Exactly the cap is shown whole; multi-byte characters count as one.
        assert_eq!(echo("é".repeat(ECHO_CHARS).as_bytes()), format!("'{}'", "é".repeat(ECHO_CHARS)));
        assert!(echo("é".repeat(ECHO_CHARS + 1).as_bytes()).ends_with(&format!("…' ({} bytes)", 2 * (ECHO_CHARS + 1))));
    }

    #[test]
    fn a_path_is_shown_whole_with_its_control_characters_escaped() {
        let long = format!("/data/{}/S9.bvh", "x".repeat(100));
        assert_eq!(shown_path(Path::new(&long)).to_string(), long);
        assert_eq!(
            shown_path(Path::new("/d/evil\x1b[2J\nS9\u{202e}.bvh")).to_string(),
            "/d/evil\\u{1b}[2J\\nS9\\u{202e}.bvh"
        );
        #[cfg(unix)]
        {
            use std::os::unix::ffi::OsStrExt;
            assert_eq!(shown_path(Path::new(std::ffi::OsStr::from_bytes(b"/d/\xffa"))).to_string(), "/d/\\xffa");
        }
        assert_eq!(shown("a: b\x1b[2J").to_string(), "a: b\\u{1b}[2J");
    }
}
