//! A streaming reader for the JSON of the release's `.json.gz` files.
//!
//! The model file is 170 MB of text, most of it one 54-million-entry map the method never
//! reads, and it holds `NaN` tokens that strict JSON parsers reject. This reader walks the
//! text once, keeps only the fields asked for, and skips the rest while still checking its
//! syntax. Nothing is allocated from a count in the file: arrays grow as their values arrive.

use crate::error::AkhterError;
use std::io::Read;

/// Read buffer size: large enough that gzip blocks and system calls are not the bottleneck.
const BUFFER: usize = 1 << 16;
/// Longest number token accepted (the release writes at most 24 characters).
const MAX_NUMBER: usize = 64;
/// Longest object key kept whole: longer than any key the readers know (`avgBone_Lengths`,
/// 15 bytes), so that a longer key, kept cut, matches none and is skipped.
const MAX_KEY: usize = 64;
/// Deepest nesting skipped; the release nests four levels.
const MAX_DEPTH: usize = 64;

/// A pull reader of JSON values over a byte stream, tracking line and column for errors.
pub(crate) struct JsonReader<R> {
    inner: R,
    buf: Box<[u8]>,
    pos: usize,
    len: usize,
    line: usize,
    column: usize,
    file: String,
}

/// One element of an array being read: either another element follows, or the array ended.
pub(crate) enum Next {
    /// Another element starts at the reader's position.
    Element,
    /// The closing bracket was consumed.
    End,
}

impl<R: Read> JsonReader<R> {
    /// A reader over `inner`; `file` names the input in errors.
    pub(crate) fn new(inner: R, file: &str) -> Self {
        Self {
            inner,
            buf: vec![0; BUFFER].into_boxed_slice(),
            pos: 0,
            len: 0,
            line: 1,
            column: 1,
            file: file.to_owned(),
        }
    }

    /// The name of the input.
    pub(crate) fn file(&self) -> &str {
        &self.file
    }

    /// A syntax error at the current position.
    pub(crate) fn syntax(&self, expected: &'static str) -> AkhterError {
        AkhterError::Syntax { file: self.file.clone(), line: self.line, column: self.column, expected }
    }

    fn peek(&mut self) -> Result<Option<u8>, AkhterError> {
        if self.pos == self.len {
            self.pos = 0;
            self.len = loop {
                match self.inner.read(&mut self.buf) {
                    Ok(n) => break n,
                    Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
                    Err(source) => return Err(AkhterError::Io { file: self.file.clone(), line: self.line, source }),
                }
            };
            if self.len == 0 {
                return Ok(None);
            }
        }
        Ok(Some(self.buf[self.pos]))
    }

    fn bump(&mut self, b: u8) {
        self.pos += 1;
        if b == b'\n' {
            self.line += 1;
            self.column = 1;
        } else {
            self.column += 1;
        }
    }

    fn skip_whitespace(&mut self) -> Result<Option<u8>, AkhterError> {
        while let Some(b) = self.peek()? {
            if matches!(b, b' ' | b'\t' | b'\n' | b'\r') {
                self.bump(b);
            } else {
                return Ok(Some(b));
            }
        }
        Ok(None)
    }

    /// Consumes `want` after optional whitespace.
    fn expect(&mut self, want: u8, expected: &'static str) -> Result<(), AkhterError> {
        match self.skip_whitespace()? {
            Some(b) if b == want => {
                self.bump(b);
                Ok(())
            }
            _ => Err(self.syntax(expected)),
        }
    }

    /// Checks that only whitespace follows the top-level value, reading the input to its end
    /// (which also makes a gzip decoder verify its checksum).
    pub(crate) fn finish(&mut self) -> Result<(), AkhterError> {
        match self.skip_whitespace()? {
            None => Ok(()),
            Some(_) => Err(self.syntax("the end of the file after the top-level object")),
        }
    }

    /// Reads the members of an object, calling `member` with each key while the reader stands
    /// at its value; `member` must consume the value.
    pub(crate) fn object(
        &mut self,
        mut member: impl FnMut(&mut Self, String) -> Result<(), AkhterError>,
    ) -> Result<(), AkhterError> {
        self.expect(b'{', "'{' opening an object")?;
        if self.skip_whitespace()? == Some(b'}') {
            self.bump(b'}');
            return Ok(());
        }
        loop {
            let key = self.key()?;
            self.expect(b':', "':' after an object key")?;
            member(self, key)?;
            match self.skip_whitespace()? {
                Some(b',') => self.bump(b','),
                Some(b'}') => {
                    self.bump(b'}');
                    return Ok(());
                }
                _ => return Err(self.syntax("',' or '}' after an object member")),
            }
        }
    }

    /// Opens an array; follow with [`Self::next`] until it returns [`Next::End`].
    pub(crate) fn begin_array(&mut self) -> Result<(), AkhterError> {
        self.expect(b'[', "'[' opening an array")
    }

    /// Whether another element follows in the array being read. `first` is true before the
    /// first element.
    pub(crate) fn next(&mut self, first: bool) -> Result<Next, AkhterError> {
        match self.skip_whitespace()? {
            Some(b']') => {
                self.bump(b']');
                Ok(Next::End)
            }
            Some(b',') if !first => {
                self.bump(b',');
                Ok(Next::Element)
            }
            Some(_) if first => Ok(Next::Element),
            _ => Err(self.syntax("',' or ']' after an array element")),
        }
    }

    /// Reads a string, keeping at most `limit` bytes of it: the kept text (cut at a character
    /// boundary) and the whole string's length in bytes, so that a long string costs no
    /// memory. The kept bytes must be UTF-8.
    pub(crate) fn string_prefix(&mut self, limit: usize) -> Result<(String, usize), AkhterError> {
        let mut kept = Vec::new();
        let len = self.string_into(Some((&mut kept, limit)))?;
        match String::from_utf8(kept) {
            Ok(text) => Ok((text, len)),
            // Cut inside a character: keep the ones before it.
            Err(e) if len > limit && e.utf8_error().error_len().is_none() => {
                let valid = e.utf8_error().valid_up_to();
                let mut bytes = e.into_bytes();
                bytes.truncate(valid);
                Ok((String::from_utf8(bytes).map_err(|_| self.syntax("a string in UTF-8"))?, len))
            }
            Err(_) => Err(self.syntax("a string in UTF-8")),
        }
    }

    /// Reads an object key: whole when it is at most [`MAX_KEY`] bytes, else its start and an
    /// ellipsis, which match no key the readers know.
    fn key(&mut self) -> Result<String, AkhterError> {
        let (mut key, len) = self.string_prefix(MAX_KEY)?;
        if len > key.len() {
            key.push('…');
        }
        Ok(key)
    }

    /// Reads a string, unescaped, keeping its bytes in `out` up to the limit given with it;
    /// returns the string's length in bytes.
    fn string_into(&mut self, mut out: Option<(&mut Vec<u8>, usize)>) -> Result<usize, AkhterError> {
        let mut len = 0usize;
        let mut keep = |len: &mut usize, bytes: &[u8]| {
            *len = len.saturating_add(bytes.len());
            if let Some((o, limit)) = out.as_mut() {
                let room = limit.saturating_sub(o.len());
                o.extend_from_slice(&bytes[..bytes.len().min(room)]);
            }
        };
        self.expect(b'"', "'\"' opening a string")?;
        loop {
            let Some(b) = self.peek()? else { return Err(self.syntax("'\"' closing a string")) };
            self.bump(b);
            let byte = match b {
                b'"' => return Ok(len),
                b'\\' => {
                    let Some(e) = self.peek()? else { return Err(self.syntax("an escape after '\\'")) };
                    self.bump(e);
                    match e {
                        b'"' | b'\\' | b'/' => e,
                        b'b' => 8,
                        b'f' => 12,
                        b'n' => b'\n',
                        b'r' => b'\r',
                        b't' => b'\t',
                        b'u' => {
                            let c = self.unicode_escape()?;
                            keep(&mut len, c.encode_utf8(&mut [0; 4]).as_bytes());
                            continue;
                        }
                        _ => return Err(self.syntax("a valid escape after '\\'")),
                    }
                }
                0..=0x1f => return Err(self.syntax("no control character inside a string")),
                _ => b,
            };
            keep(&mut len, &[byte]);
        }
    }

    /// The character of the four hex digits after `\u` (and a second `\uXXXX` for a
    /// surrogate pair).
    fn unicode_escape(&mut self) -> Result<char, AkhterError> {
        let first = self.hex4()?;
        let code = if (0xD800..0xDC00).contains(&first) {
            self.expect(b'\\', "the low half of a surrogate pair")?;
            self.expect(b'u', "the low half of a surrogate pair")?;
            let second = self.hex4()?;
            if !(0xDC00..0xE000).contains(&second) {
                return Err(self.syntax("the low half of a surrogate pair"));
            }
            0x10000 + ((first - 0xD800) << 10) + (second - 0xDC00)
        } else {
            first
        };
        char::from_u32(code).ok_or_else(|| self.syntax("a valid unicode escape"))
    }

    fn hex4(&mut self) -> Result<u32, AkhterError> {
        let mut v = 0;
        for _ in 0..4 {
            let d = self.peek()?.and_then(|b| char::from(b).to_digit(16));
            let Some(d) = d else { return Err(self.syntax("four hex digits after '\\u'")) };
            self.bump(b'0');
            v = v * 16 + d;
        }
        Ok(v)
    }

    /// Reads a number: JSON's grammar, or `NaN`, `Infinity`, `-Infinity`.
    pub(crate) fn number(&mut self) -> Result<f64, AkhterError> {
        let mut token = [0u8; MAX_NUMBER];
        let n = match self.buffered_token()? {
            Some(n) => {
                token[..n].copy_from_slice(&self.buf[self.pos..self.pos + n]);
                self.advance(n);
                n
            }
            None => self.number_token(&mut token)?,
        };
        // The grammar was checked, so the token is ASCII and parses.
        let text = std::str::from_utf8(&token[..n]).map_err(|_| self.syntax("a number"))?;
        match text {
            "NaN" => Ok(f64::NAN),
            "Infinity" => Ok(f64::INFINITY),
            "-Infinity" => Ok(f64::NEG_INFINITY),
            _ => text.parse().map_err(|_| self.syntax("a number")),
        }
    }

    /// Checks and skips a number without converting it.
    pub(crate) fn skip_number(&mut self) -> Result<(), AkhterError> {
        match self.buffered_token()? {
            Some(n) => self.advance(n),
            None => {
                self.number_token(&mut [0u8; MAX_NUMBER])?;
            }
        }
        Ok(())
    }

    /// The fast path of the number readers: after whitespace, the length of a valid number
    /// token lying wholly in the buffer with its terminator, `None` when the slow, byte-wise
    /// path must decide (token across the buffer's end, too long, or malformed: the slow path
    /// then reports the error at the right column).
    fn buffered_token(&mut self) -> Result<Option<usize>, AkhterError> {
        if self.skip_whitespace()?.is_none() {
            return Ok(None);
        }
        let rest = &self.buf[self.pos..self.len];
        let Some(n) = rest.iter().take(MAX_NUMBER + 1).position(|&b| !is_number_byte(b)) else { return Ok(None) };
        Ok(valid_number(&rest[..n]).then_some(n))
    }

    /// Consumes `n` bytes known to hold no newline.
    fn advance(&mut self, n: usize) {
        self.pos += n;
        self.column += n;
    }

    /// Copies one number token into `token`, checking its grammar; returns its length.
    fn number_token(&mut self, token: &mut [u8; MAX_NUMBER]) -> Result<usize, AkhterError> {
        let mut n = 0;
        let mut push = |r: &mut Self, b: u8| -> Result<(), AkhterError> {
            if n == MAX_NUMBER {
                return Err(r.syntax("a number of at most 64 characters"));
            }
            token[n] = b;
            n += 1;
            r.bump(b);
            Ok(())
        };
        let Some(mut b) = self.skip_whitespace()? else { return Err(self.syntax("a number")) };
        let negative = b == b'-';
        if negative {
            push(self, b)?;
            b = self.peek()?.ok_or_else(|| self.syntax("a digit or 'Infinity' after '-'"))?;
        }
        if b == b'N' || b == b'I' {
            let word: &[u8] = if b == b'N' { b"NaN" } else { b"Infinity" };
            if b == b'N' && negative {
                return Err(self.syntax("a number"));
            }
            for &w in word {
                if self.peek()? != Some(w) {
                    return Err(self.syntax("'NaN', 'Infinity' or a number"));
                }
                push(self, w)?;
            }
            return Ok(n);
        }
        let digits = |r: &mut Self, push: &mut dyn FnMut(&mut Self, u8) -> Result<(), AkhterError>| {
            let mut count = 0;
            while let Some(d) = r.peek()? {
                if !d.is_ascii_digit() {
                    break;
                }
                push(r, d)?;
                count += 1;
            }
            Ok::<usize, AkhterError>(count)
        };
        if b == b'0' {
            push(self, b)?;
        } else if digits(self, &mut push)? == 0 {
            return Err(self.syntax("a number"));
        }
        if self.peek()? == Some(b'.') {
            push(self, b'.')?;
            if digits(self, &mut push)? == 0 {
                return Err(self.syntax("a digit after the decimal point"));
            }
        }
        if let Some(e @ (b'e' | b'E')) = self.peek()? {
            push(self, e)?;
            if let Some(s @ (b'+' | b'-')) = self.peek()? {
                push(self, s)?;
            }
            if digits(self, &mut push)? == 0 {
                return Err(self.syntax("a digit in the exponent"));
            }
        }
        Ok(n)
    }

    /// Skips one value of any kind, checking its syntax.
    pub(crate) fn skip_value(&mut self) -> Result<(), AkhterError> {
        // Containers open on this stack: b']' or b'}' for what closes each, with a flag telling
        // whether the next token starts the container's first element.
        let mut stack: Vec<u8> = Vec::new();
        let mut first = false;
        loop {
            // At the start of a value, or (inside a container) of the next element.
            if let Some(&close) = stack.last() {
                match self.skip_whitespace()? {
                    Some(b) if b == close => {
                        self.bump(b);
                        stack.pop();
                        first = false;
                        if stack.is_empty() {
                            return Ok(());
                        }
                        continue;
                    }
                    Some(b',') if !first => self.bump(b','),
                    Some(_) if first => {}
                    _ => return Err(self.syntax("',' or a closing bracket after an element")),
                }
                if close == b'}' {
                    self.string_into(None)?;
                    self.expect(b':', "':' after an object key")?;
                }
            }
            first = false;
            match self.skip_whitespace()? {
                Some(b @ (b'[' | b'{')) => {
                    if stack.len() == MAX_DEPTH {
                        return Err(self.syntax("at most 64 levels of nesting"));
                    }
                    self.bump(b);
                    stack.push(if b == b'[' { b']' } else { b'}' });
                    first = true;
                    continue;
                }
                Some(b'"') => {
                    self.string_into(None)?;
                }
                Some(b't') => self.word(b"true")?,
                Some(b'f') => self.word(b"false")?,
                Some(b'n') => self.word(b"null")?,
                Some(_) => self.skip_number()?,
                None => return Err(self.syntax("a value")),
            }
            if stack.is_empty() {
                return Ok(());
            }
        }
    }

    fn word(&mut self, w: &'static [u8]) -> Result<(), AkhterError> {
        for &c in w {
            if self.peek()? != Some(c) {
                return Err(self.syntax("'true', 'false', 'null', a string, a number or a container"));
            }
            self.bump(c);
        }
        Ok(())
    }
}

/// Bytes that can occur in a number token (digits, signs, point, exponent, `NaN`, `Infinity`).
fn is_number_byte(b: u8) -> bool {
    matches!(b, b'0'..=b'9' | b'-' | b'+' | b'.' | b'e' | b'E' | b'N' | b'a' | b'I' | b'n' | b'f' | b'i' | b't' | b'y')
}

/// JSON's number grammar, plus `NaN`, `Infinity` and `-Infinity`.
fn valid_number(t: &[u8]) -> bool {
    let body = t.strip_prefix(b"-").unwrap_or(t);
    if t == b"NaN" || body == b"Infinity" {
        return true;
    }
    let digits = |s: &[u8]| s.iter().take_while(|b| b.is_ascii_digit()).count();
    let int = digits(body);
    if int == 0 || (int > 1 && body[0] == b'0') {
        return false;
    }
    let mut rest = &body[int..];
    if let Some(frac) = rest.strip_prefix(b".") {
        let n = digits(frac);
        if n == 0 {
            return false;
        }
        rest = &frac[n..];
    }
    if let Some(exp) = rest.strip_prefix(b"e").or_else(|| rest.strip_prefix(b"E")) {
        let exp = exp.strip_prefix(b"+").or_else(|| exp.strip_prefix(b"-")).unwrap_or(exp);
        let n = digits(exp);
        if n == 0 {
            return false;
        }
        rest = &exp[n..];
    }
    rest.is_empty()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn reader(s: &str) -> JsonReader<&[u8]> {
        JsonReader::new(s.as_bytes(), "t.json")
    }

    #[test]
    fn numbers_include_python_tokens() {
        for (text, want) in [("0", 0.0), ("-1.5e3", -1500.0), ("0.25", 0.25), ("Infinity", f64::INFINITY)] {
            assert_eq!(reader(text).number().unwrap(), want, "{text}");
        }
        assert!(reader("NaN").number().unwrap().is_nan());
        assert_eq!(reader("-Infinity").number().unwrap(), f64::NEG_INFINITY);
        for bad in ["", "-", "01x", "1.", "1e", "-NaN", "Nan", "+1", "x", "01", "1.5.2", "1e+", "--1"] {
            assert!(!valid_number(bad.as_bytes()), "{bad:?}");
            // The slow path (the token at the end of the input) and the fast one (a terminator
            // in the buffer) must both reject it.
            let mut r = reader(bad);
            assert!(r.number().is_err() || r.finish().is_err(), "{bad:?}");
            assert!(reader(&format!("[1, {bad}]")).skip_value().is_err(), "[1, {bad}]");
        }
        for good in ["0", "-0", "12", "1.5", "1e5", "1E-5", "-2.5e+10", "NaN", "Infinity", "-Infinity"] {
            assert!(valid_number(good.as_bytes()), "{good:?}");
            assert!(reader(&format!("{good},")).number().is_ok(), "{good:?}");
        }
    }

    #[test]
    fn skips_nested_values_and_reports_the_position() {
        let mut r = reader("{\"a\": [1, {\"b\": [true, null, \"x\\u00e9\"]}], \"c\": -2}");
        r.skip_value().unwrap();
        r.finish().unwrap();
        let mut r = reader("{\"a\": [1,\n 2,, 3]}");
        match r.skip_value() {
            Err(AkhterError::Syntax { line, column, .. }) => assert_eq!((line, column), (2, 4)),
            other => panic!("expected a syntax error, got {other:?}"),
        }
        let deep = "[".repeat(100) + &"]".repeat(100);
        assert!(matches!(reader(&deep).skip_value(), Err(AkhterError::Syntax { .. })));
    }

    #[test]
    fn objects_and_arrays_walk_in_order() {
        let mut r = reader("{\"k\": [1, 2, 3], \"s\": \"v\"}");
        let mut seen = Vec::new();
        r.object(|r, key| {
            if key == "k" {
                r.begin_array()?;
                let mut first = true;
                while let Next::Element = r.next(first)? {
                    first = false;
                    seen.push(r.number()?);
                }
                Ok(())
            } else {
                assert_eq!(r.string_prefix(8)?, ("v".to_owned(), 1));
                Ok(())
            }
        })
        .unwrap();
        r.finish().unwrap();
        assert_eq!(seen, [1.0, 2.0, 3.0]);
        assert!(reader("{\"k\": 1} x").skip_value().is_ok());
        let mut r = reader("{\"k\": 1} x");
        r.skip_value().unwrap();
        assert!(r.finish().is_err());
    }
}
