//! The host error type: every failure of parameter files, output files and
//! the CLI, with messages that name the offending key, path or value.

use std::path::PathBuf;

/// Every failure of the host layer. `Display` gives a complete one-line
/// message (nested errors are included in it, so printing the top-level
/// error is enough).
#[derive(Debug, thiserror::Error)]
pub enum HostError {
    /// A file could not be read.
    #[error("cannot read `{}`: {error}", path.display())]
    Read {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        error: std::io::Error,
    },
    /// A file could not be written (atomically).
    #[error("cannot write `{}`: {error}", path.display())]
    Write {
        /// The target file.
        path: PathBuf,
        /// The I/O error.
        error: std::io::Error,
    },
    /// An output path that is not a regular file or a new path (device
    /// node, FIFO, symbolic link, directory, …): refused, never replaced.
    #[error("refusing to write `{}`: it is {kind} (give a new path or a regular file)", path.display())]
    NotRegular {
        /// The path given.
        path: PathBuf,
        /// What it is.
        kind: &'static str,
    },
    /// An input file larger than its cap (e.g. `/dev/urandom` given as a
    /// file).
    #[error("cannot read `{}`: larger than the limit of {limit} bytes for this input", path.display())]
    TooLarge {
        /// The file.
        path: PathBuf,
        /// The cap \[bytes\].
        limit: u64,
    },
    /// A parameter-file problem, attributed to the file it came from.
    #[error("parameter file `{}`: {error}", path.display())]
    InFile {
        /// The parameter file.
        path: PathBuf,
        /// What is wrong with its contents.
        error: Box<HostError>,
    },
    /// The text is not valid TOML.
    #[error("TOML syntax error: {error}")]
    Syntax {
        /// The parser's message (with line and column).
        error: Box<toml::de::Error>,
    },
    /// The `[rotor]` table is absent.
    #[error("missing the [rotor] table")]
    MissingTable,
    /// `rotor` exists but is not a table.
    #[error("`rotor` must be a table ([rotor]), found {found}")]
    NotATable {
        /// TOML type actually found.
        found: &'static str,
    },
    /// A top-level key outside any table (probably meant for `[rotor]`).
    #[error("key `{key}` is outside the [rotor] table")]
    StrayKey {
        /// The key.
        key: String,
    },
    /// A key of `[rotor]` that is not a rotor parameter.
    #[error("unknown key `{key}` in [rotor]{}", hint.map(|h| format!(" (did you mean `{h}`?{})", if h.eq_ignore_ascii_case(key) { " keys are case-sensitive" } else { "" })).unwrap_or_default())]
    UnknownKey {
        /// The key.
        key: String,
        /// The parameter it probably meant (`params_file::suggest`).
        hint: Option<&'static str>,
    },
    /// Rotor parameters absent from `[rotor]` (all of them, in file order).
    #[error("missing key{} in [rotor]: {}", if keys.len() == 1 { "" } else { "s" }, keys.iter().map(|k| format!("`{k}`")).collect::<Vec<_>>().join(", "))]
    MissingKeys {
        /// Names of the missing parameters.
        keys: Vec<&'static str>,
    },
    /// A `[rotor]` value that is not a number.
    #[error("key `{key}` in [rotor] must be a number, found {found}")]
    WrongType {
        /// The parameter's name.
        key: &'static str,
        /// TOML type actually found.
        found: &'static str,
    },
    /// The core rejected the parameters (the message names the field).
    #[error("invalid rotor parameters: {0}")]
    InvalidParams(dualrub_core::Error),
    /// The core solver failed at one speed.
    #[error("solve at omega1 = {omega1} rad/s failed: {error}")]
    Solve {
        /// LP speed [rad/s].
        omega1: f64,
        /// The core's error.
        error: dualrub_core::Error,
    },
    /// A sweep ended before its end speed (points so far were written).
    #[error("sweep incomplete: {message}")]
    Sweep {
        /// The termination reason.
        message: String,
    },
    /// Writing to standard output failed.
    #[error("cannot write output: {0}")]
    Output(std::io::Error),
    /// JSON serialisation failed.
    #[error("cannot serialise JSON: {0}")]
    Json(serde_json::Error),
    /// An option value outside its valid range (library or CLI).
    #[error("invalid {option}: {message}")]
    InvalidOption {
        /// The option (e.g. `--to`).
        option: &'static str,
        /// What is wrong.
        message: String,
    },
    /// The eigenvalue problem of the Campbell diagram failed at one speed.
    #[error("eigenvalue problem at omega1 = {omega1} rad/s: {message}")]
    Eigen {
        /// LP speed [rad/s].
        omega1: f64,
        /// What went wrong.
        message: String,
    },
    /// A time integration failed (`dualrub simulate`): the message of the
    /// integrator's error (`simulate::SimulateError`; held as text so that
    /// this module depends on nothing above it).
    #[error("{0}")]
    Simulate(String),
    /// Drawing a plot failed.
    #[error("cannot draw plot: {0}")]
    Plot(String),
    /// An envelope file (or band) the core's format rejects.
    #[error("envelope{}: {error}", path.as_ref().map(|p| format!(" file `{}`", p.display())).unwrap_or_default())]
    Envelope {
        /// The file, when the bytes came from one.
        path: Option<PathBuf>,
        /// The core's reason.
        error: dualrub_core::envelope::FormatError,
    },
    /// An envelope cannot be built from the given curves or options.
    #[error("cannot build the envelope: {message}")]
    EnvelopeBuild {
        /// What is wrong (names the band and sector).
        message: String,
    },
    /// Polar angle interpolation: a malformed curve or layout.
    #[error("polar angle interpolation: {message}")]
    Pai {
        /// What is wrong.
        message: String,
    },
    /// Polar angle interpolation: a curve whose sectors do not match the
    /// origins (crossing count, side of r0, origin outside its sector).
    #[error("polar angle interpolation of the {rotor} curve: {message}")]
    PaiSectors {
        /// `r_h` or `r_l`.
        rotor: &'static str,
        /// What is wrong, naming the sector.
        message: String,
    },
    /// Polar angle interpolation: a sector of a curve that is not
    /// single-valued in the polar angle.
    #[error("the {rotor} curve is not single-valued in the polar angle in sector {sector} (origin omega0 = {omega0} rad/s, r0 = {r0:e} m): the angle turns back near omega1 = {omega1:.3} rad/s, r = {r:e} m; choose other origins")]
    NotSingleValued {
        /// `r_h` or `r_l`.
        rotor: &'static str,
        /// Sector (part) index, 0-based in path order.
        sector: usize,
        /// The sector's origin speed [rad/s].
        omega0: f64,
        /// The origin ordinate \[m\].
        r0: f64,
        /// Where the angle turns back: speed [rad/s].
        omega1: f64,
        /// Where the angle turns back: amplitude \[m\].
        r: f64,
    },
    /// An uncertain-parameter specification that cannot be used.
    #[error("uncertain parameter `{spec}`: {message}")]
    Uncertain {
        /// The specification as given (e.g. `e1=10%`).
        spec: String,
        /// What is wrong.
        message: String,
    },
    /// One parameter sample of a UQ or ISM run failed (the run fails).
    #[error("sample at gamma = [{}] ({params}) failed: {error}", gamma.iter().map(|g| format!("{g:.6}")).collect::<Vec<_>>().join(", "))]
    UqSample {
        /// The standard variables of the sample.
        gamma: Vec<f64>,
        /// The physical parameter values, e.g. `e1 = 4.4e-5`.
        params: String,
        /// Why it failed.
        error: Box<HostError>,
    },
    /// `envelope check --fail-on`: the condition is one to fail on (exit
    /// status [`EXIT_CHECK_FAILED`]).
    #[error("condition `{condition}` (--fail-on {fail_on})")]
    CheckFailed {
        /// The condition code.
        condition: String,
        /// The `--fail-on` value.
        fail_on: &'static str,
    },
    /// A checkpoint file of a resumable run is unusable.
    #[error("checkpoint `{}`: {message}", path.display())]
    Checkpoint {
        /// The checkpoint file.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
}

/// Exit status of a usage error (bad argument value), as clap's own.
pub const EXIT_USAGE: u8 = 2;
/// Exit status of a runtime error (bad file contents, solver failure,
/// I/O, divergence).
pub const EXIT_RUNTIME: u8 = 1;
/// Exit status of `envelope check --fail-on` when the condition fails.
pub const EXIT_CHECK_FAILED: u8 = 3;
/// Exit status when stdout was closed by the reader (a broken pipe, e.g.
/// `dualrub … | head`): 128 + SIGPIPE, as a process killed by SIGPIPE; no
/// message is printed.
pub const EXIT_BROKEN_PIPE: u8 = 141;

impl HostError {
    /// The process exit status for this error: [`EXIT_USAGE`] for a bad
    /// command-line value (every [`HostError::InvalidOption`] and
    /// [`HostError::Uncertain`]), [`EXIT_BROKEN_PIPE`] for a closed stdout,
    /// [`EXIT_CHECK_FAILED`] for [`HostError::CheckFailed`],
    /// [`EXIT_RUNTIME`] for everything else.
    pub fn exit_code(&self) -> u8 {
        match self {
            HostError::InvalidOption { .. } | HostError::Uncertain { .. } => EXIT_USAGE,
            HostError::CheckFailed { .. } => EXIT_CHECK_FAILED,
            HostError::Output(e) if e.kind() == std::io::ErrorKind::BrokenPipe => EXIT_BROKEN_PIPE,
            _ => EXIT_RUNTIME,
        }
    }

    /// Attributes a content error to the file `path` it came from.
    pub fn in_file(self, path: impl Into<PathBuf>) -> Self {
        HostError::InFile {
            path: path.into(),
            error: Box::new(self),
        }
    }
}
