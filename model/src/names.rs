//! Named choices from one definition: [`named_enum!`](crate::named_enum) declares an enum
//! of unit variants, each with its kebab-case name, and derives from that one list every
//! spelling of it: `ALL` and `NAMES`, `name()`, [`Display`](std::fmt::Display),
//! [`FromStr`](std::str::FromStr) (an [`UnknownName`] that lists the names), serde (the
//! name as a string) and, in a crate built with its `clap` feature, `clap::ValueEnum`
//! (each variant's doc comment is its help). A name that works in one place works in all:
//! flags, config files, result files and the command lines of worker processes.
//!
//! ```
//! cosim_model::named_enum! {
//!     /// A colour.
//!     pub enum Colour: "colour" {
//!         /// Red.
//!         Red = "red",
//!         /// Dark blue.
//!         DarkBlue = "dark-blue",
//!     }
//! }
//! assert_eq!(Colour::DarkBlue.to_string(), "dark-blue");
//! assert_eq!("dark-blue".parse::<Colour>(), Ok(Colour::DarkBlue));
//! assert_eq!(Colour::NAMES, ["red", "dark-blue"]);
//! let err = "green".parse::<Colour>().unwrap_err().to_string();
//! assert_eq!(err, "unknown colour `green`, expected `red` or `dark-blue`");
//! ```

#[doc(hidden)]
pub use serde as __serde;

/// A name that is none of a [`named_enum!`](crate::named_enum)'s variants; its text lists
/// the names (in serde's words: "expected `a` or `b`", "expected one of `a`, `b`, `c`").
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("unknown {what} `{name}`, expected {}", expected(valid))]
pub struct UnknownName {
    /// What was named (`plant engine`).
    pub what: &'static str,
    /// The name given.
    pub name: String,
    /// The names there are.
    pub valid: &'static [&'static str],
}

/// `` `a` or `b` ``, or `` one of `a`, `b`, `c` ``.
fn expected(valid: &[&str]) -> String {
    let quoted: Vec<String> = valid.iter().map(|n| format!("`{n}`")).collect();
    match quoted.as_slice() {
        [] => "nothing".into(),
        [one] => one.clone(),
        [a, b] => format!("{a} or {b}"),
        more => format!("one of {}", more.join(", ")),
    }
}

/// What [`named_enum!`](crate::named_enum) implements, so that serde and parsing share
/// one generic path.
pub trait Named: Sized + Copy + 'static {
    /// What a value names, in messages (`plant engine`).
    const WHAT: &'static str;
    /// Every name, in declaration order.
    fn names() -> &'static [&'static str];
    /// Every value, in declaration order.
    fn values() -> &'static [Self];

    /// The value named `name`.
    fn from_name(name: &str) -> Result<Self, UnknownName> {
        Self::names()
            .iter()
            .position(|n| *n == name)
            .map(|i| Self::values()[i])
            .ok_or_else(|| UnknownName {
                what: Self::WHAT,
                name: name.into(),
                valid: Self::names(),
            })
    }
}

/// Deserialises a [`Named`] value from its name.
#[doc(hidden)]
pub fn deserialize<'de, T: Named, D: serde::Deserializer<'de>>(d: D) -> Result<T, D::Error> {
    struct NameVisitor<T>(std::marker::PhantomData<T>);
    impl<T: Named> serde::de::Visitor<'_> for NameVisitor<T> {
        type Value = T;
        fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
            write!(f, "a {}: {}", T::WHAT, expected(T::names()))
        }
        fn visit_str<E: serde::de::Error>(self, v: &str) -> Result<T, E> {
            T::from_name(v).map_err(E::custom)
        }
    }
    d.deserialize_str(NameVisitor::<T>(std::marker::PhantomData))
}

/// Declares an enum of named unit variants (see the [module docs](crate::names)):
///
/// ```text
/// named_enum! {
///     /// doc
///     #[derive(Default)]            // more attributes pass through
///     pub enum PlantEngine: "plant engine" {
///         /// doc (the first line is clap's help)
///         Rapier = "rapier",
///         #[default]
///         Rigid = "rigid",
///     }
/// }
/// ```
///
/// The enum derives `Clone, Copy, Debug, PartialEq, Eq, Hash`; `"plant engine"` is what
/// error messages call a value.
#[macro_export]
macro_rules! named_enum {
    (
        $(#[$meta:meta])*
        $vis:vis enum $Enum:ident : $what:literal {
            $( $(#[$vmeta:meta])* $Variant:ident = $name:literal ),+ $(,)?
        }
    ) => {
        $(#[$meta])*
        #[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
        #[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
        $vis enum $Enum {
            $(
                $(#[$vmeta])*
                #[cfg_attr(feature = "clap", value(name = $name))]
                $Variant,
            )+
        }

        impl $Enum {
            /// Every value, in the order messages list them.
            pub const ALL: [$Enum; [$($name),+].len()] = [$($Enum::$Variant),+];

            /// Every value's name, in the order of `ALL`.
            pub const NAMES: [&'static str; [$($name),+].len()] = [$($name),+];

            /// Its name: in flags, config and result files, messages and the command
            /// lines of worker processes alike.
            pub const fn name(self) -> &'static str {
                match self {
                    $($Enum::$Variant => $name,)+
                }
            }

            /// Every name, joined by `separator` (for messages and help texts).
            pub fn joined(separator: &str) -> String {
                Self::NAMES.join(separator)
            }
        }

        impl $crate::names::Named for $Enum {
            const WHAT: &'static str = $what;
            fn names() -> &'static [&'static str] {
                &Self::NAMES
            }
            fn values() -> &'static [Self] {
                &Self::ALL
            }
        }

        impl ::std::fmt::Display for $Enum {
            fn fmt(&self, f: &mut ::std::fmt::Formatter<'_>) -> ::std::fmt::Result {
                f.write_str(self.name())
            }
        }

        impl ::std::str::FromStr for $Enum {
            type Err = $crate::names::UnknownName;
            fn from_str(s: &str) -> ::std::result::Result<Self, Self::Err> {
                <Self as $crate::names::Named>::from_name(s)
            }
        }

        impl $crate::names::__serde::Serialize for $Enum {
            fn serialize<S: $crate::names::__serde::Serializer>(
                &self,
                serializer: S,
            ) -> ::std::result::Result<S::Ok, S::Error> {
                serializer.serialize_str(self.name())
            }
        }

        impl<'de> $crate::names::__serde::Deserialize<'de> for $Enum {
            fn deserialize<D: $crate::names::__serde::Deserializer<'de>>(
                deserializer: D,
            ) -> ::std::result::Result<Self, D::Error> {
                $crate::names::deserialize(deserializer)
            }
        }
    };
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    crate::named_enum! {
        /// Three names.
        pub enum Things: "thing" {
            /// One.
            One = "one",
            /// Two words.
            TwoWords = "two-words",
            /// Three.
            Three = "three",
        }
    }

    #[test]
    fn every_spelling_agrees() {
        for v in Things::ALL {
            assert_eq!(v.to_string(), v.name());
            assert_eq!(v.name().parse::<Things>().unwrap(), v);
            let json = serde_json::to_string(&v).unwrap();
            assert_eq!(json, format!("\"{}\"", v.name()));
            assert_eq!(serde_json::from_str::<Things>(&json).unwrap(), v);
        }
        assert_eq!(Things::joined("|"), "one|two-words|three");
        let err = "four".parse::<Things>().unwrap_err();
        assert_eq!(
            err.to_string(),
            "unknown thing `four`, expected one of `one`, `two-words`, `three`"
        );
        let err = serde_json::from_str::<Things>("\"four\"").unwrap_err();
        assert!(err.to_string().contains("unknown thing `four`"), "{err}");
    }
}
