//! Per-file caps, bounded line reading and bounded quoting of input in error messages.
//!
//! Declared sizes are caps, not allocations: no count read from a file (a BVH `Frames:` or
//! `CHANNELS` count, a line's length) reserves memory before the data it describes has been
//! read. What a reader keeps grows with the data actually read and stops at these caps, each
//! refused with [`ReadErrorKind::TooLarge`](super::ReadErrorKind::TooLarge) naming the file,
//! the line and the cap.

pub(crate) use crate::echo::echo;
use std::io::{self, BufRead};

/// The longest line a reader accepts, in bytes, its newline included: 1 MiB. A Human3.6M
/// exp-map line is about 1 KB and a BVH frame line at the channel cap under 60 KB; a longer
/// line is refused before it is read whole, so a file without newlines cannot fill memory.
pub const MAX_LINE_BYTES: usize = 1 << 20;

/// The most joints a BVH hierarchy may declare (`ROOT` and `JOINT`; End Sites are not joints):
/// 512. Motion-capture rigs with fingers have under 100. A trainer keeps a dense look-up map
/// of about 1 MB (360 × 360 bins) for each limited joint, so the cap also bounds that.
pub const MAX_JOINTS: usize = 512;

/// The most channels one BVH joint may declare: three positions and three rotations, each
/// axis at most once.
pub const MAX_CHANNELS_PER_JOINT: usize = 6;

/// The most channels a whole BVH hierarchy may declare, which is the number of values on each
/// frame line: 2,048 (three per joint and six on the root at the joint cap, or six on each of
/// 341 joints).
pub const MAX_CHANNELS: usize = 2048;

/// The largest frame count a BVH `Frames:` line may declare: 10⁸ (231 hours at 120 Hz). The
/// count is a promise checked against the data, never an allocation. Exp-map text declares no
/// count: its frames are its lines.
pub const MAX_FRAMES: u64 = 100_000_000;

/// The longest rotation vector an exp-map field may hold, and the largest angle of a BVH or
/// AMC rotation channel, in radians: 1000 (159 turns). Real captures stay within a few π; a
/// larger angle is not a measurement, one whose square overflows `f32` would give a rotation of
/// NaNs, and `f32`'s sine of a huge angle has no precision left. Unlike the size caps above, it
/// is refused as a bad value ([`ReadErrorKind::Syntax`](super::ReadErrorKind::Syntax)).
pub const MAX_ROTATION_RAD: f32 = 1000.0;

/// The longest joint name a BVH or ASF skeleton may give, in bytes: 200. A joint's limits are
/// stored in files named after it (`NAME.jlim`, and pictures up to
/// `NAME_paper_vs_calibrated.png`), which must fit the 255 bytes file systems allow.
pub const MAX_JOINT_NAME_BYTES: usize = 200;

/// What is wrong with `name` as a joint's name, if anything. The name becomes a file name
/// inside a set folder, so it must be one plain name: no `/`, `\` or control characters, not
/// starting with `.`, and at most [`MAX_JOINT_NAME_BYTES`].
pub(crate) fn joint_name_problem(name: &str) -> Option<String> {
    let plain = !name.is_empty()
        && !name.starts_with('.')
        && name.len() <= MAX_JOINT_NAME_BYTES
        && !name.contains(|c: char| c == '/' || c == '\\' || c.is_control());
    (!plain).then(|| {
        format!(
            "joint name {}; expected a name that can name its limits' file: no '/', '\\' or control characters, not starting with '.', at most {MAX_JOINT_NAME_BYTES} bytes",
            echo(name.as_bytes())
        )
    })
}

/// Whether `bytes` hold a line ending in a lone carriage return (classic Mac OS): a `\r`
/// followed by a byte that is not blank space (`\r\n` and `\r\r\n` are line ends).
pub(crate) fn has_lone_cr(bytes: &[u8]) -> bool {
    bytes.windows(2).any(|w| w[0] == b'\r' && !w[1].is_ascii_whitespace())
}

/// Why a line could not be read.
#[derive(Debug)]
pub(crate) enum LineError {
    /// The input failed.
    Io(io::Error),
    /// The line is longer than [`MAX_LINE_BYTES`]; nothing past the cap was read.
    /// `lone_cr`: what was read holds lines ending in a lone carriage return
    /// ([`has_lone_cr`]), which read as one.
    TooLong {
        /// Whether the bytes read hold a lone carriage return.
        lone_cr: bool,
    },
}

/// Reads one line, through its `\n` or the end of the input, into `buf` (cleared first) and
/// returns its length in bytes, 0 at the end of the input. Stops with [`LineError::TooLong`]
/// before `buf` would exceed [`MAX_LINE_BYTES`].
pub(crate) fn read_line<R: BufRead + ?Sized>(input: &mut R, buf: &mut Vec<u8>) -> Result<usize, LineError> {
    buf.clear();
    loop {
        let available = match input.fill_buf() {
            Ok(b) => b,
            Err(e) if e.kind() == io::ErrorKind::Interrupted => continue,
            Err(e) => return Err(LineError::Io(e)),
        };
        if available.is_empty() {
            return Ok(buf.len());
        }
        let (end, used) = match available.iter().position(|&b| b == b'\n') {
            Some(i) => (true, i + 1),
            None => (false, available.len()),
        };
        if buf.len() + used > MAX_LINE_BYTES {
            return Err(LineError::TooLong { lone_cr: has_lone_cr(buf) || has_lone_cr(&available[..used]) });
        }
        buf.extend_from_slice(&available[..used]);
        input.consume(used);
        if end {
            return Ok(buf.len());
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::{BufReader, Cursor};

    #[test]
    fn lines_are_read_whole_up_to_the_cap_and_refused_past_it() {
        let mut buf = Vec::new();
        let mut input = BufReader::with_capacity(3, Cursor::new(b"ab\ncdefg\n\nh".to_vec()));
        let lines: Vec<Vec<u8>> = std::iter::from_fn(|| match read_line(&mut input, &mut buf).unwrap() {
            0 => None,
            _ => Some(buf.clone()),
        })
        .collect();
        assert_eq!(lines, [&b"ab\n"[..], b"cdefg\n", b"\n", b"h"]);

        let mut text = vec![b'1'; MAX_LINE_BYTES - 1];
        text.push(b'\n');
        text.extend_from_slice(&vec![b'2'; MAX_LINE_BYTES + 1]);
        let mut input = BufReader::with_capacity(4096, Cursor::new(text));
        assert_eq!(read_line(&mut input, &mut buf).unwrap(), MAX_LINE_BYTES);
        assert!(matches!(read_line(&mut input, &mut buf), Err(LineError::TooLong { lone_cr: false })));
        assert!(buf.len() <= MAX_LINE_BYTES, "the buffer stops at the cap");
    }
}
