//! The few leaves every room stands on: files written whole ([`files`]), the seeded random
//! numbers that make sampling and noise the same on every machine (`rng`), and library
//! enums chosen by name, for the CLI's flag values and Python's strings ([`names`]). They
//! import nothing of the library but its error type.

pub mod files;
pub mod names;
pub(crate) mod rng;
