//! The library's one error type.

use std::path::PathBuf;

/// Everything that can go wrong inside the library.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A file could not be opened, read or written.
    #[error("{}: {reason}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The operating system's reason.
        reason: std::io::Error,
    },
    /// A file's extension names no format graspmap reads.
    #[error("{}: unknown format '{ext}' (expected {expected})", path.display())]
    UnknownFormat {
        /// The file.
        path: PathBuf,
        /// Its extension.
        ext: String,
        /// The extensions that are understood.
        expected: &'static str,
    },
    /// A file's content does not parse; `at` names the line, element, row or key.
    #[error("{}: {at}: {message}", path.display())]
    Parse {
        /// The file.
        path: PathBuf,
        /// Where in the file: "line 12", "vertex 40", "header line 3", "key opening".
        at: String,
        /// What is wrong there.
        message: String,
    },
    /// A cloud parses but cannot be scored (empty, one point, all points coincident).
    #[error("{}: {message}", path.display())]
    BadCloud {
        /// The file.
        path: PathBuf,
        /// What is wrong with it.
        message: String,
    },
    /// A parameter is out of range (μ = 0, no directions, a negative finger length).
    #[error("invalid {name}: {message}")]
    Invalid {
        /// The parameter's name: an option's name in snake case as the library and Python
        /// spell it (`contact_depth`; the CLI shows `--contact-depth`), or words.
        name: String,
        /// Why the value is refused.
        message: String,
    },
    /// The GPU could not be used: no adapter, a validation error, a lost device.
    #[error("GPU: {0}")]
    Gpu(String),
}

/// The library's result type.
pub type Result<T> = std::result::Result<T, Error>;

impl Error {
    /// An I/O error on `path`.
    pub fn io(path: impl Into<PathBuf>, reason: std::io::Error) -> Self {
        Error::Io {
            path: path.into(),
            reason,
        }
    }

    /// A parse error in `path` at `at`.
    pub fn parse(
        path: impl Into<PathBuf>,
        at: impl Into<String>,
        message: impl Into<String>,
    ) -> Self {
        Error::Parse {
            path: path.into(),
            at: at.into(),
            message: message.into(),
        }
    }

    /// An out-of-range parameter `name` (see [`Error::Invalid`]).
    pub fn invalid(name: impl Into<String>, message: impl Into<String>) -> Self {
        Error::Invalid {
            name: name.into(),
            message: message.into(),
        }
    }
}

/// `text` with every option named in backticks (`` `camera_pixel` ``, as the library's
/// messages name options) written as its command-line flag (`--camera-pixel`) where
/// `is_flag` knows that flag; other backticked words stay as they are.
pub fn with_flags(text: &str, is_flag: impl Fn(&str) -> bool) -> String {
    let mut out = String::with_capacity(text.len());
    let mut rest = text;
    while let Some(open) = rest.find('`') {
        let Some(len) = rest[open + 1..].find('`') else {
            break;
        };
        let word = &rest[open + 1..open + 1 + len];
        let flag = flag_name(word);
        out.push_str(&rest[..open]);
        if flag.starts_with("--") && is_flag(&flag) {
            out.push_str(&flag);
        } else {
            out.push_str(&rest[open..open + len + 2]);
        }
        rest = &rest[open + len + 2..];
    }
    out.push_str(rest);
    out
}

/// The option `name` of [`Error::Invalid`] as a command-line flag: `contact_depth` →
/// `--contact-depth`; a name that is not one option's (it holds a space or capitals) is
/// kept as it is.
pub fn flag_name(name: &str) -> String {
    if !name.is_empty()
        && name
            .chars()
            .all(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || c == '_')
    {
        format!("--{}", name.replace('_', "-"))
    } else {
        name.to_string()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn backticked_options_become_flags_and_other_words_stay() {
        let known = |f: &str| f == "--camera-pixel" || f == "--pose-noise";
        assert_eq!(
            with_flags(
                "give `camera_pixel` or `pose_noise`; `status` is a column",
                known
            ),
            "give --camera-pixel or --pose-noise; `status` is a column"
        );
        assert_eq!(with_flags("an odd ` backtick", known), "an odd ` backtick");
        assert_eq!(with_flags("`Camera Pixel`", known), "`Camera Pixel`");
    }
}
