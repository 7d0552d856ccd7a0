//! The names of the crate's enums on command lines, in reports and in JSON: one table per
//! enum, one parser, one error.

use std::fmt;

/// A name that names no variant of one of the crate's enums.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct UnknownName {
    /// What was being named, e.g. "limits mode".
    pub what: &'static str,
    /// The name given.
    pub found: String,
    /// The names that are accepted.
    pub expected: &'static [&'static str],
}

impl fmt::Display for UnknownName {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        // The name comes from the user: quoted in part (40 characters), escaped.
        let shown: String = self.found.chars().take(40).flat_map(char::escape_debug).collect();
        let cut =
            if self.found.chars().count() > 40 { format!("…' ({} bytes)", self.found.len()) } else { "'".into() };
        write!(f, "unknown {} '{shown}{cut}; expected one of: {}", self.what, self.expected.join(", "))
    }
}

impl std::error::Error for UnknownName {}

/// Gives a field-less enum its table of names: `ALL`, `NAMES`, `name()`, `Display` and a
/// `FromStr` whose error is [`UnknownName`].
macro_rules! named {
    ($ty:ident, $what:literal { $($variant:ident => $name:literal),+ $(,)? }) => {
        impl $ty {
            /// Every variant, in the order of [`Self::NAMES`].
            pub const ALL: &'static [Self] = &[$(Self::$variant),+];
            /// The name of every variant, as on the command line.
            pub const NAMES: &'static [&'static str] = &[$($name),+];

            /// The name on the command line, in reports and in JSON.
            #[must_use]
            pub fn name(self) -> &'static str {
                match self {
                    $(Self::$variant => $name),+
                }
            }
        }

        impl ::std::fmt::Display for $ty {
            fn fmt(&self, f: &mut ::std::fmt::Formatter<'_>) -> ::std::fmt::Result {
                f.write_str(self.name())
            }
        }

        impl ::std::str::FromStr for $ty {
            type Err = $crate::UnknownName;

            fn from_str(s: &str) -> Result<Self, Self::Err> {
                Self::ALL.iter().copied().find(|v| v.name() == s).ok_or_else(|| $crate::UnknownName {
                    what: $what,
                    found: s.to_owned(),
                    expected: Self::NAMES,
                })
            }
        }
    };
}

pub(crate) use named;
