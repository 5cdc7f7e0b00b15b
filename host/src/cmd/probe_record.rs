//! `dualrub envelope probe-record`: a probe record (the firmware's binary
//! input, [`dualrub_core::measure::record`]) synthesised from the
//! harmonic-balance coefficients of one steady state at a speed, on any
//! branch, also an unstable one that a time integration cannot stay on.

use std::io::Write;
use std::path::PathBuf;

use super::args::parse_positive;
use crate::cmd::ModelArgs;
use crate::error::HostError;
use crate::units::parse_finite;

/// Which of the steady states at one speed (sorted by r_h).
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum BranchArg {
    /// The one with the smallest r_h.
    Lower,
    /// The median one (needs an odd number, e.g. the 3 of a hysteresis band).
    Middle,
    /// The one with the largest r_h.
    Upper,
}

/// Arguments of `dualrub envelope probe-record`.
#[derive(Debug, Clone, clap::Args)]
pub struct ProbeRecordArgs {
    /// LP speed omega1 in rad/s, or with a unit (10600rpm, 177Hz).
    #[arg(long, value_name = "SPEED", value_parser = crate::units::speed_arg)]
    pub omega: f64,
    /// Which steady state at that speed (of those on the sweep path
    /// 0..1500 rad/s, sorted by r_h).
    #[arg(long, value_enum, default_value_t = BranchArg::Lower)]
    pub branch: BranchArg,
    /// Sample rate in Hz.
    #[arg(long, value_name = "HZ", value_parser = parse_positive)]
    pub fs: f64,
    /// Samples per channel.
    #[arg(long, value_name = "N", default_value_t = 1024,
          value_parser = clap::value_parser!(u32).range(64..=1_000_000))]
    pub samples: u32,
    /// Time of the first sample in s (phases refer to t = 0).
    #[arg(long, value_name = "S", default_value_t = 0.0, value_parser = parse_finite)]
    pub t0: f64,
    /// Output file (binary probe record, `dualrub_core::measure::record`).
    #[arg(short = 'o', long = "out", value_name = "FILE.bin")]
    pub out: PathBuf,
    /// The rotor model.
    #[command(flatten)]
    pub model: ModelArgs,
}

/// Runs `dualrub envelope probe-record`.
pub fn run(args: &ProbeRecordArgs, out: &mut dyn Write) -> Result<(), HostError> {
    crate::output::check_output_file(&args.out)?;
    let model = args.model.load()?;
    let all = crate::measure::solutions_at(&model, args.omega, 0.0, 1500.0)?;
    let n = all.len();
    let pick = match args.branch {
        BranchArg::Lower => all.first(),
        BranchArg::Upper => all.last(),
        BranchArg::Middle if n % 2 == 1 => all.get(n / 2),
        BranchArg::Middle => None,
    };
    let Some(s) = pick else {
        return Err(HostError::InvalidOption {
            option: "--branch",
            message: format!(
                "{n} steady state(s) at {} rad/s: `middle` needs an odd number (> 0)",
                args.omega
            ),
        });
    };
    let sol = &s.solution;
    let bytes = crate::measure::synthesized_record_bytes(
        &s.coefficients,
        sol.omega1,
        sol.omega2,
        args.fs,
        args.samples as usize,
        args.t0,
        crate::measure::RECORD_SCALE,
    )
    .map_err(|message| HostError::InvalidOption {
        option: "--samples",
        message,
    })?;
    crate::output::write_atomic(&args.out, &bytes)?;
    writeln!(
        out,
        "wrote {} ({} bytes): harmonic-balance steady state {} of {n} at {} rad/s (r_h = {:e} m, r_l = {:e} m, {}, max exponent {:e} 1/s), {} samples at {} Hz",
        args.out.display(),
        bytes.len(),
        all.iter().position(|x| std::ptr::eq(x, s)).unwrap_or(0) + 1,
        sol.omega1,
        sol.r_h,
        sol.r_l,
        if s.stable { "stable" } else { "unstable" },
        s.max_exponent,
        args.samples,
        args.fs
    )
    .map_err(HostError::Output)
}
