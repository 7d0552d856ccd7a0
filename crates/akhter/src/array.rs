//! MATLAB arrays as the release's JSON stores them: `{"shape": [..], "order": "column-major
//! (MATLAB)", "data": [..]}`, the data in column-major order (the first index fastest).

use crate::error::AkhterError;
use crate::json::{JsonReader, Next};
use std::io::Read;

/// The only array order the release uses.
pub(crate) const COLUMN_MAJOR: &str = "column-major (MATLAB)";
/// Most dimensions accepted in a shape (the release's largest array has four).
const MAX_DIMS: usize = 8;

/// Most values of an array stored while its `shape` is not yet known (a `data` before its
/// `shape`); once the shape is read, no more than it allows are stored. The largest array the
/// readers keep from the release is the testing set's `S`, 3000 × 18 = 54,000 values (the
/// model's largest kept cells, of `sepPlane` and `bounds`, hold 121 × 61 × 4 = 29,524): 2^20
/// values (8 MB) leave a margin of 19 and still hold a model of 0.5° bins (721 × 361 × 4).
pub(crate) const MAX_UNSHAPED_VALUES: usize = 1 << 20;

/// Characters of a string from the file quoted in an error message.
const ECHO_CHARS: usize = 40;

/// Bytes of an `order` string kept: room for [`ECHO_CHARS`] characters of up to four bytes,
/// and one more to tell that it was cut.
const ORDER_BYTES: usize = 4 * (ECHO_CHARS + 1);

/// A string from the file, of which `kept` was kept of `len` bytes, for an error message:
/// quoted with control characters escaped, and cut at [`ECHO_CHARS`] characters followed by
/// its length when longer, so that a message stays short whatever the file holds.
fn echo(kept: &str, len: usize) -> String {
    match kept.char_indices().nth(ECHO_CHARS) {
        None if kept.len() == len => format!("{kept:?}"),
        None => format!("{kept:?}… ({len} bytes)"),
        Some((cut, _)) => format!("{:?}… ({len} bytes)", &kept[..cut]),
    }
}

/// A MATLAB numeric or logical array: its shape and, when kept, its values.
#[derive(Clone, Debug, Default, PartialEq)]
pub(crate) struct MatArray {
    /// The field it was read from, for errors (`sepPlane{2}`).
    pub(crate) field: String,
    /// The MATLAB shape.
    pub(crate) shape: Vec<usize>,
    /// The values in column-major order; empty when the reader was told not to keep them.
    pub(crate) data: Vec<f64>,
}

/// Reads one array object. With `keep == false` the values are checked and counted but not
/// stored (for cells the method never reads).
pub(crate) fn read_array<R: Read>(r: &mut JsonReader<R>, field: &str, keep: bool) -> Result<MatArray, AkhterError> {
    let mut shape: Option<Vec<usize>> = None;
    // The order's start and its length: only the one value is accepted.
    let mut order: Option<(String, usize)> = None;
    let mut data: Vec<f64> = Vec::new();
    let mut count: Option<usize> = None;
    r.object(|r, key| {
        let duplicate = || AkhterError::DuplicateField { file: r.file().to_owned(), field: format!("{field}.{key}") };
        match key.as_str() {
            "shape" => {
                if shape.is_some() {
                    return Err(duplicate());
                }
                shape = Some(read_shape(r, field)?);
            }
            "order" => {
                if order.is_some() {
                    return Err(duplicate());
                }
                order = Some(r.string_prefix(ORDER_BYTES)?);
            }
            "data" => {
                if count.is_some() {
                    return Err(duplicate());
                }
                // Store no more than the shape allows (the rest are only counted, for the
                // length error), or than the cap while the shape is unknown.
                let room = match &shape {
                    _ if !keep => 0,
                    Some(s) => s.iter().try_fold(1usize, |acc, &d| acc.checked_mul(d)).unwrap_or(0),
                    None => MAX_UNSHAPED_VALUES,
                };
                r.begin_array()?;
                let mut n = 0;
                let mut first = true;
                while let Next::Element = r.next(first)? {
                    first = false;
                    if n < room {
                        data.push(r.number()?);
                    } else if keep && shape.is_none() {
                        return Err(AkhterError::TooLarge {
                            file: r.file().to_owned(),
                            field: field.to_owned(),
                            limit: MAX_UNSHAPED_VALUES,
                        });
                    } else {
                        r.skip_number()?;
                    }
                    n += 1;
                }
                count = Some(n);
            }
            _ => r.skip_value()?,
        }
        Ok(())
    })?;
    let file = r.file();
    let missing = |what: &str| AkhterError::MissingField { file: file.to_owned(), field: format!("{field}.{what}") };
    let shape = shape.ok_or_else(|| missing("shape"))?;
    let order = order.ok_or_else(|| missing("order"))?;
    let count = count.ok_or_else(|| missing("data"))?;
    if order.0 != COLUMN_MAJOR || order.1 != COLUMN_MAJOR.len() {
        return Err(AkhterError::Value {
            file: file.to_owned(),
            field: format!("{field}.order"),
            expected: "\"column-major (MATLAB)\"",
            found: echo(&order.0, order.1),
        });
    }
    let expected = shape.iter().try_fold(1usize, |acc, &d| acc.checked_mul(d));
    if expected != Some(count) {
        return Err(AkhterError::DataLength { file: file.to_owned(), field: field.to_owned(), expected, found: count });
    }
    Ok(MatArray { field: field.to_owned(), shape, data })
}

fn read_shape<R: Read>(r: &mut JsonReader<R>, field: &str) -> Result<Vec<usize>, AkhterError> {
    let mut shape = Vec::new();
    r.begin_array()?;
    let mut first = true;
    while let Next::Element = r.next(first)? {
        first = false;
        let d = r.number()?;
        // Dimensions are whole and far below 2^32 in any real file.
        let whole = d.is_finite() && d >= 0.0 && d.fract() == 0.0 && d < 4_294_967_296.0;
        if !whole || shape.len() == MAX_DIMS {
            return Err(AkhterError::Value {
                file: r.file().to_owned(),
                field: format!("{field}.shape[{}]", shape.len()),
                expected: "at most 8 whole, non-negative dimensions",
                found: format!("{d}"),
            });
        }
        #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
        shape.push(d as usize);
    }
    Ok(shape)
}

/// Reads a list of array cells (a MATLAB cell array). `keep(i)` says whether cell `i`
/// (0-based) is stored; `name` is the MATLAB name, and cells are named `name{i+1}`.
pub(crate) fn read_cells<R: Read>(
    r: &mut JsonReader<R>,
    name: &str,
    keep: impl Fn(usize) -> bool,
) -> Result<Vec<MatArray>, AkhterError> {
    let mut cells = Vec::new();
    r.begin_array()?;
    let mut first = true;
    while let Next::Element = r.next(first)? {
        first = false;
        let i = cells.len();
        cells.push(read_array(r, &format!("{name}{{{}}}", i + 1), keep(i))?);
    }
    Ok(cells)
}

impl MatArray {
    /// An error about this array's shape.
    pub(crate) fn shape_error(&self, file: &str, expected: String) -> AkhterError {
        AkhterError::Shape { file: file.to_owned(), field: self.field.clone(), expected, found: self.shape.clone() }
    }

    /// Checks the shape is exactly `want`.
    pub(crate) fn expect_shape(&self, file: &str, want: &[usize]) -> Result<(), AkhterError> {
        if self.shape == want { Ok(()) } else { Err(self.shape_error(file, format!("{want:?}"))) }
    }

    /// Checks every value is finite (no NaN, no infinity).
    pub(crate) fn expect_finite(&self, file: &str) -> Result<(), AkhterError> {
        match self.data.iter().position(|x| !x.is_finite()) {
            None => Ok(()),
            Some(i) => Err(AkhterError::Value {
                file: file.to_owned(),
                field: format!("{}.data[{i}]", self.field),
                expected: "a finite number",
                found: format!("{}", self.data[i]),
            }),
        }
    }

    /// Checks no value is infinite (NaN marks an empty bin and is allowed).
    pub(crate) fn expect_no_infinity(&self, file: &str) -> Result<(), AkhterError> {
        match self.data.iter().position(|x| x.is_infinite()) {
            None => Ok(()),
            Some(i) => Err(AkhterError::Value {
                file: file.to_owned(),
                field: format!("{}.data[{i}]", self.field),
                expected: "a finite number or NaN (an empty bin)",
                found: format!("{}", self.data[i]),
            }),
        }
    }

    /// The values as whole numbers, for index arrays (`edges`, `chlds`, `prnts`).
    pub(crate) fn to_indices(&self, file: &str) -> Result<Vec<i64>, AkhterError> {
        self.data
            .iter()
            .enumerate()
            .map(|(i, &x)| {
                if x.is_finite() && x.fract() == 0.0 && x.abs() < 1e9 {
                    #[allow(clippy::cast_possible_truncation)]
                    Ok(x as i64)
                } else {
                    Err(AkhterError::Value {
                        file: file.to_owned(),
                        field: format!("{}.data[{i}]", self.field),
                        expected: "a whole number",
                        found: format!("{x}"),
                    })
                }
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(s: &str, keep: bool) -> Result<MatArray, AkhterError> {
        let mut r = JsonReader::new(s.as_bytes(), "t.json");
        read_array(&mut r, "x", keep)
    }

    #[test]
    fn reads_shape_order_and_data_in_any_order() {
        let a = parse(r#"{"data": [1, 2, NaN, 4, 5, 6], "order": "column-major (MATLAB)", "shape": [2, 3]}"#, true)
            .unwrap();
        assert_eq!(a.shape, [2, 3]);
        assert_eq!(a.data.len(), 6);
        assert!(a.data[2].is_nan());
        let skipped =
            parse(r#"{"shape": [2, 3], "order": "column-major (MATLAB)", "data": [1, 2, 3, 4, 5, 6]}"#, false).unwrap();
        assert!(skipped.data.is_empty());
    }

    #[test]
    fn rejects_inconsistent_arrays() {
        let wrong_len = parse(r#"{"shape": [2, 3], "order": "column-major (MATLAB)", "data": [1, 2]}"#, false);
        assert!(matches!(wrong_len, Err(AkhterError::DataLength { expected: Some(6), found: 2, .. })));
        let overflow = parse(
            r#"{"shape": [4294967295, 4294967295, 4294967295], "order": "column-major (MATLAB)", "data": []}"#,
            true,
        );
        assert!(matches!(overflow, Err(AkhterError::DataLength { expected: None, .. })));
        let row_major = parse(r#"{"shape": [1], "order": "row-major", "data": [1]}"#, true);
        assert!(matches!(row_major, Err(AkhterError::Value { .. })));
        let no_data = parse(r#"{"shape": [1], "order": "column-major (MATLAB)"}"#, true);
        assert!(matches!(no_data, Err(AkhterError::MissingField { field, .. }) if field == "x.data"));
        let fractional = parse(r#"{"shape": [1.5], "order": "column-major (MATLAB)", "data": [1]}"#, true);
        assert!(matches!(fractional, Err(AkhterError::Value { .. })));
        let twice = parse(r#"{"shape": [1], "shape": [1], "order": "column-major (MATLAB)", "data": [1]}"#, true);
        assert!(matches!(twice, Err(AkhterError::DuplicateField { .. })));
    }

    /// Found by hand beside the `akhter` fuzz target: the order string was echoed whole, so a
    /// long one made a message of any length.
    #[test]
    fn a_long_or_binary_order_is_quoted_short_and_escaped() {
        let long = "row-major ".repeat(1000);
        let e = parse(&format!(r#"{{"shape": [1], "order": "{long}", "data": [1]}}"#), true).unwrap_err();
        assert_eq!(
            e.to_string(),
            format!(r#"t.json: x.order is "{}"… (10000 bytes), expected "column-major (MATLAB)""#, &long[..ECHO_CHARS])
        );
        let e = parse(r#"{"shape": [1], "order": "a\u001bb\u0085", "data": [1]}"#, true).unwrap_err();
        assert_eq!(e.to_string(), r#"t.json: x.order is "a\u{1b}b\u{85}", expected "column-major (MATLAB)""#);
    }

    /// Values past the count the shape allows were stored until the array closed: 2 M zeros
    /// under shape [3, 17] held 16 MB before the length error.
    #[test]
    fn values_past_the_shape_are_counted_not_stored() {
        let mut input = crate::test_support::Repeat::new(&[
            (r#"{"shape": [3, 17], "order": "column-major (MATLAB)", "data": [0"#, 1),
            (", 0", 1_999_999),
            ("]}", 1),
        ]);
        let (e, peak) = crate::test_support::peak_during(|| {
            read_array(&mut JsonReader::new(&mut input, "t.json"), "x", true).unwrap_err()
        });
        assert_eq!(e.to_string(), "t.json: x.data holds 2000000 values, its shape says 51");
        assert!(peak < 200_000, "held {peak} bytes");
    }

    /// With `data` before `shape` nothing bounds the values but this cap.
    #[test]
    fn data_before_its_shape_is_capped() {
        let mut input = crate::test_support::Repeat::new(&[
            (r#"{"data": [0"#, 1),
            (", 0", MAX_UNSHAPED_VALUES),
            (r#"], "shape": [1], "order": "column-major (MATLAB)"}"#, 1),
        ]);
        let (e, peak) = crate::test_support::peak_during(|| {
            read_array(&mut JsonReader::new(&mut input, "t.json"), "x", true).unwrap_err()
        });
        assert_eq!(
            e.to_string(),
            format!(
                "t.json: x.data holds more than {MAX_UNSHAPED_VALUES} values before x.shape; expected the shape \
                 first for an array this large (the largest the release's readers keep holds 54000 values)"
            )
        );
        assert!(peak < 20 * MAX_UNSHAPED_VALUES, "held {peak} bytes");
        // Under the cap, the order of the fields does not matter.
        let n = MAX_UNSHAPED_VALUES;
        let mut input = crate::test_support::Repeat::new(&[
            (r#"{"data": [1"#, 1),
            (", 0", n - 1),
            (&format!(r#"], "shape": [{n}], "order": "column-major (MATLAB)"}}"#), 1),
        ]);
        let a = read_array(&mut JsonReader::new(&mut input, "t.json"), "x", true).unwrap();
        assert_eq!((a.shape, a.data.len(), a.data[0]), (vec![n], n, 1.0));
    }

    /// The order string was read whole: 20 MB of it held 20 MB (the probe's 600 MB, 591 MB).
    #[test]
    fn a_long_order_is_kept_short() {
        let mut input = crate::test_support::Repeat::new(&[
            (r#"{"shape": [1], "data": [1], "order": ""#, 1),
            ("row-major ", 2_000_000),
            (r#""}"#, 1),
        ]);
        let (e, peak) = crate::test_support::peak_during(|| {
            read_array(&mut JsonReader::new(&mut input, "t.json"), "x", true).unwrap_err()
        });
        assert_eq!(
            e.to_string(),
            format!(
                r#"t.json: x.order is "{}"… (20000000 bytes), expected "column-major (MATLAB)""#,
                &"row-major ".repeat(4)
            )
        );
        assert!(peak < 200_000, "held {peak} bytes");
        // Cut inside a four-byte character, the message still shows 40 characters.
        let long = "😀".repeat(100);
        let e = parse(&format!(r#"{{"shape": [1], "order": "{long}", "data": [1]}}"#), true).unwrap_err();
        assert_eq!(
            e.to_string(),
            format!(r#"t.json: x.order is "{}"… (400 bytes), expected "column-major (MATLAB)""#, "😀".repeat(40))
        );
        // What is kept must be UTF-8; past the kept bytes the string is only skipped.
        let order = |text: &[u8]| {
            let json = [&br#"{"shape": [1], "data": [1], "order": ""#[..], text, b"\"}"].concat();
            read_array(&mut JsonReader::new(&json[..], "t.json"), "x", true).unwrap_err()
        };
        for bad in [b"a\xffb".to_vec(), [&b"a\xff"[..], &[b'a'; 300]].concat()] {
            assert!(matches!(order(&bad), AkhterError::Syntax { expected: "a string in UTF-8", .. }));
        }
        assert!(matches!(order(&[&[b'a'; 300][..], b"\xff"].concat()), AkhterError::Value { .. }));
        // The column-major text followed by more is not it.
        let e = parse(&format!(r#"{{"shape": [1], "order": "{COLUMN_MAJOR}{long}", "data": [1]}}"#), true);
        assert!(matches!(e, Err(AkhterError::Value { .. })));
    }

    /// Object keys were read whole: a 20 MB unknown key held 20 MB (the probe's 600 MB,
    /// 592 MB). It is skipped like any unknown key.
    #[test]
    fn a_long_key_is_skipped_without_being_held() {
        let mut input = crate::test_support::Repeat::new(&[
            (r#"{"shape": [2], ""#, 1),
            ("shape", 4_000_000),
            (r#"": 1, "order": "column-major (MATLAB)", "data": [1, 2]}"#, 1),
        ]);
        let (a, peak) =
            crate::test_support::peak_during(|| read_array(&mut JsonReader::new(&mut input, "t.json"), "x", true));
        assert_eq!(a.unwrap().data, [1.0, 2.0]);
        assert!(peak < 200_000, "held {peak} bytes");
    }
}
