//! Errors of the model, static-pose and testing-set readers.

use joint_limits::{FileKind, shown};
use std::fmt;

/// Why a file of the Akhter & Black release cannot be read.
///
/// Every variant names the file (`file`: the path as [`joint_limits::shown_path`] shows it, or
/// the name given to a `from_json` reader; messages escape its control characters either way)
/// and, where the problem is inside a field, the field in MATLAB notation: `sepPlane{2}` is
/// the second cell of `sepPlane`, `sepPlane{2}.data[17]` its 18th number (counting from 0).
#[derive(Debug)]
#[non_exhaustive]
pub enum AkhterError {
    /// The file could not be opened or read, or its gzip stream is damaged or truncated.
    Io {
        /// The file.
        file: String,
        /// Line of the JSON text reached when the error happened (1-based; 0 before any byte).
        line: usize,
        /// The underlying error. Its text is part of the message, so it is not repeated as the
        /// error's [`source`](std::error::Error::source).
        source: std::io::Error,
    },
    /// A folder where a file of the release was expected.
    Folder {
        /// The path.
        file: String,
    },
    /// A named pipe, socket or device where a file of the release was expected: reading it
    /// could block or never end, so it is not opened.
    NotRegular {
        /// The path.
        file: String,
        /// What it is.
        kind: FileKind,
    },
    /// The text is not the JSON this reader accepts (JSON plus the `NaN`, `Infinity` and
    /// `-Infinity` tokens Python writes).
    Syntax {
        /// The file.
        file: String,
        /// Line (1-based).
        line: usize,
        /// Column in bytes (1-based).
        column: usize,
        /// What was expected there.
        expected: &'static str,
    },
    /// A required field is absent.
    MissingField {
        /// The file.
        file: String,
        /// The field.
        field: String,
    },
    /// A field occurs twice in one object.
    DuplicateField {
        /// The file.
        file: String,
        /// The field.
        field: String,
    },
    /// An array's `shape` is not the one the method needs.
    Shape {
        /// The file.
        file: String,
        /// The field.
        field: String,
        /// The shape expected, e.g. `[121, 61, 4]`.
        expected: String,
        /// The shape found.
        found: Vec<usize>,
    },
    /// An array's `data` does not hold as many numbers as its `shape` says.
    DataLength {
        /// The file.
        file: String,
        /// The field.
        field: String,
        /// The product of the shape (`None` when it overflows).
        expected: Option<usize>,
        /// The number of values found.
        found: usize,
    },
    /// An array's `data` comes before its `shape` and holds more values than are stored
    /// without knowing the shape ([`limit`](Self::TooLarge::limit), far above any array of the
    /// release).
    TooLarge {
        /// The file.
        file: String,
        /// The field.
        field: String,
        /// The most values stored before the shape is known.
        limit: usize,
    },
    /// A value is not what the field needs (a NaN or infinity where a finite number is needed,
    /// a non-integer shape, a logical map entry that is not 0 or 1, an unknown array order).
    Value {
        /// The file.
        file: String,
        /// The field, with the index of the value when there is one.
        field: String,
        /// What was expected.
        expected: &'static str,
        /// The value found, as text.
        found: String,
    },
    /// The skeleton description (`edges`, `chlds`, `prnts`) differs from the release's
    /// 17-point, 16-bone skeleton, whose torso the method hard-codes.
    Topology {
        /// The file.
        file: String,
        /// The field.
        field: String,
        /// The values expected.
        expected: String,
        /// The values found.
        found: String,
    },
    /// A list of cells has the wrong number of cells.
    CellCount {
        /// The file.
        file: String,
        /// The field.
        field: String,
        /// The number of cells expected.
        expected: usize,
        /// The number found.
        found: usize,
    },
}

impl AkhterError {
    /// The file the error is about.
    #[must_use]
    pub fn file(&self) -> &str {
        match self {
            Self::Io { file, .. }
            | Self::Folder { file, .. }
            | Self::NotRegular { file, .. }
            | Self::Syntax { file, .. }
            | Self::MissingField { file, .. }
            | Self::DuplicateField { file, .. }
            | Self::Shape { file, .. }
            | Self::DataLength { file, .. }
            | Self::TooLarge { file, .. }
            | Self::Value { file, .. }
            | Self::Topology { file, .. }
            | Self::CellCount { file, .. } => file,
        }
    }
}

impl fmt::Display for AkhterError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}: ", shown(self.file()))?;
        match self {
            Self::Io { line, source, .. } => write!(f, "line {line}: cannot read: {source}"),
            Self::Syntax { line, column, expected, .. } => {
                write!(f, "line {line}, column {column}: expected {expected}")
            }
            Self::MissingField { field, .. } => write!(f, "field {field} is missing"),
            Self::DuplicateField { field, .. } => write!(f, "field {field} is given twice"),
            Self::Shape { field, expected, found, .. } => {
                write!(f, "{field} has shape {found:?}, expected {expected}")
            }
            Self::DataLength { field, expected, found, .. } => match expected {
                Some(n) => write!(f, "{field}.data holds {found} values, its shape says {n}"),
                None => write!(f, "{field}.shape overflows (data holds {found} values)"),
            },
            Self::TooLarge { field, limit, .. } => write!(
                f,
                "{field}.data holds more than {limit} values before {field}.shape; expected the shape first \
                 for an array this large (the largest the release's readers keep holds 54000 values)"
            ),
            Self::Folder { .. } => f.write_str("a folder, not a file; expected a file of Akhter & Black's release"),
            Self::NotRegular { kind, .. } => {
                write!(f, "{kind}, not a regular file; expected a file of Akhter & Black's release")
            }
            Self::Value { field, expected, found, .. } => {
                write!(f, "{field} is {found}, expected {expected}")
            }
            Self::Topology { field, expected, found, .. } => {
                write!(f, "{field} is {found}, expected the release's skeleton {expected}")
            }
            Self::CellCount { field, expected, found, .. } => {
                write!(f, "{field} has {found} cells, expected {expected}")
            }
        }
    }
}

/// The message already holds the text of an I/O error, so no error is given as the source:
/// a caller printing the chain (`{:#}` in `anyhow`) shows each cause once.
impl std::error::Error for AkhterError {}
