//! Typed errors of the library. Each variant says which input triggers it.

use std::path::PathBuf;

/// Everything that can go wrong in archtap's library.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A parameter outside its valid range.
    #[error("invalid {param} = {value}: must be {valid}")]
    Param {
        /// The parameter's key (`window_margin`), as campaign files and run specifications
        /// spell it; the command line shows it as its flag (`--window-margin`). The command
        /// line's own checks name their flags directly (`--jobs`).
        param: &'static str,
        /// The value given.
        value: String,
        /// The valid range, in words; other parameters named in it are quoted keys
        /// (`'width'`), which the command line shows as flags too.
        valid: String,
    },
    /// A shape name that is neither in the catalogue, nor `polygon:N`, nor a readable file.
    #[error(
        "unknown shape '{name}' for --shape: known shapes are {known}, or polygon:N (3 <= N <= 4096), or a path to a shape file (NAME.toml files in ./shapes or in the directories of ARCHTAP_SHAPES, colon separated, are found by name; see shapes/ for the format)"
    )]
    UnknownShape {
        /// What the user asked for.
        name: String,
        /// The catalogue's names, comma separated.
        known: String,
    },
    /// A shape file that does not parse or describes an invalid shape.
    #[error("shape file {path}: {msg}")]
    ShapeFile {
        /// The file.
        path: String,
        /// What is wrong with it.
        msg: String,
    },
    /// A campaign file that does not parse or lists an invalid run.
    #[error("campaign {path}: line {line}: {msg}")]
    Campaign {
        /// The file (or preset).
        path: String,
        /// The line the problem is on.
        line: usize,
        /// What is wrong.
        msg: String,
    },
    /// A run file (series.csv, run.json, summary.json, checkpoint.json) that is not valid.
    #[error("{what} {path}: {msg}")]
    RunFile {
        /// Which file it is ("series", "run specification", ...).
        what: &'static str,
        /// The file.
        path: PathBuf,
        /// What is wrong with it.
        msg: String,
    },
    /// A snapshot that cannot be read or is not valid.
    #[error("snapshot {path}: {msg}")]
    Snapshot {
        /// The file.
        path: PathBuf,
        /// What is wrong with it.
        msg: String,
    },
    /// An input or output file that cannot be read or written.
    #[error("{what} {path}: {source}")]
    Io {
        /// Which file it was (for example "--out directory").
        what: &'static str,
        /// The path.
        path: PathBuf,
        /// The operating system's error.
        source: std::io::Error,
    },
    /// An output file or directory that cannot be written (no space, a file size limit, no
    /// permission): a failure of the machine, not of the input, so the CLI exits with 1.
    #[error("cannot write {path}: {source}")]
    Write {
        /// The file or directory.
        path: PathBuf,
        /// The operating system's error.
        source: std::io::Error,
    },
    /// A run directory that another process is writing.
    #[error(
        "run directory {dir} is being written by {holder} (one writer per run: wait for it, or choose another --out)"
    )]
    Locked {
        /// The run directory.
        dir: PathBuf,
        /// Who holds its lock, as its lock file says.
        holder: String,
    },
    /// A run directory whose files disagree (a series short of its checkpoint, an edited
    /// specification, a finished run short of its taps).
    #[error("run {dir} cannot be resumed: {msg}")]
    Inconsistent {
        /// The run directory.
        dir: PathBuf,
        /// What disagrees with what.
        msg: String,
    },
    /// A deposition that kept moving past its sweep cap.
    #[error(
        "the PMDM deposition did not come to rest within {sweeps} sweeps (raise --max-sweeps, or check the bed)"
    )]
    SweepCap {
        /// The cap that was reached.
        sweeps: u64,
    },
    /// A grain that kept moving past the move cap (a bug or a degenerate configuration).
    #[error("grain {grain} did not come to rest within {moves} moves")]
    NoSettle {
        /// The grain's id.
        grain: usize,
        /// The cap that was reached.
        moves: usize,
    },
}

impl Error {
    /// True for errors caused by the user's input (the CLI exits with status 2 for them).
    pub fn is_input_error(&self) -> bool {
        !matches!(
            self,
            Error::NoSettle { .. } | Error::SweepCap { .. } | Error::Write { .. }
        )
    }

    /// Shorthand for [`Error::Param`].
    pub fn param(param: &'static str, value: impl ParamValue, valid: impl Into<String>) -> Self {
        Error::Param {
            param,
            value: value.shown(),
            valid: valid.into(),
        }
    }
}

/// A value as an [`Error::Param`] message shows it.
pub trait ParamValue {
    /// The value in words.
    fn shown(&self) -> String;
}

/// A number is written as given when of everyday size, in exponent form when tiny or huge
/// (`1e-300`, not three hundred zeros).
impl ParamValue for f64 {
    fn shown(&self) -> String {
        let a = self.abs();
        if a == 0.0 || !a.is_finite() || (1e-4..1e15).contains(&a) {
            self.to_string()
        } else {
            format!("{self:e}")
        }
    }
}

macro_rules! shown_as_displayed {
    ($($t:ty),*) => {$(
        impl ParamValue for $t {
            fn shown(&self) -> String {
                self.to_string()
            }
        }
    )*};
}
shown_as_displayed!(
    u8,
    u16,
    u32,
    u64,
    usize,
    i32,
    i64,
    &str,
    String,
    std::path::Display<'_>
);

impl<T: ParamValue + ?Sized> ParamValue for &T {
    fn shown(&self) -> String {
        (**self).shown()
    }
}

/// Result alias of the library.
pub type Result<T> = std::result::Result<T, Error>;
