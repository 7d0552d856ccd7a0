//! Bounded quoting of input in error messages: a file's bytes never reach a message whole.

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
    let mut shown = 0;
    let mut cut = false;
    'chunks: for chunk in bytes.utf8_chunks() {
        for c in chunk.valid().chars() {
            if shown == ECHO_CHARS {
                cut = true;
                break 'chunks;
            }
            if c.is_control() || is_invisible(c) {
                out.extend(c.escape_default());
            } else {
                out.push(c);
            }
            shown += 1;
        }
        for b in chunk.invalid() {
            if shown == ECHO_CHARS {
                cut = true;
                break 'chunks;
            }
            out.push_str(&format!("\\x{b:02x}"));
            shown += 1;
        }
    }
    if cut {
        out.push_str(&format!("…' ({} bytes)", bytes.len()));
    } else {
        out.push('\'');
    }
    out
}

/// Format characters that change how text around them shows: bidi embeddings, overrides,
/// isolates and marks, zero-width spaces and joiners, and the byte-order mark.
fn is_invisible(c: char) -> bool {
    matches!(c, '\u{061c}' | '\u{200b}'..='\u{200f}' | '\u{202a}'..='\u{202e}' | '\u{2060}'..='\u{2069}' | '\u{feff}')
}

#[cfg(test)]
mod tests {
    use super::*;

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
}
