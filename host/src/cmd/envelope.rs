//! `dualrub envelope …`: response envelopes for condition monitoring.
//!
//! * `dualrub envelope export (--from-sweep [--margin 5%] | --case N | --from-uq DIR) -o env.bin
//!   [--samples 256] [--precision f64|f32] [--a-scale 5e5] [--rotor both|hp|lp]
//!   [--from 0] [--to 1500] [--params FILE.toml]` — writes an envelope file
//!   (format: [`dualrub_core::envelope::format`]) with, per rotor, the rub
//!   envelope and the healthy (no-rub) band.
//! * `dualrub envelope check env.bin --omega W --amp R [--rotor hp|lp] [--json]`
//!   — the verdicts of a measured point against both bands of one rotor and
//!   the combined condition.
//! * `dualrub envelope info env.bin [--json]` — what a file holds.

use std::io::Write;
use std::path::PathBuf;

use dualrub_core::envelope::{self as env, BandSource, Precision, Rotor, SectorSource};
use serde::Serialize;

use crate::cmd::args::parse_positive;
use crate::cmd::probe_record::ProbeRecordArgs;
use crate::cmd::ModelArgs;
use crate::envelope::{
    from_sweep, from_uq_case, from_uq_dir, EnvelopeSet, SweepEnvelopeOptions, UqEnvelopeOptions,
    DEFAULT_A_SCALE,
};
use crate::error::HostError;
use crate::units::{parse_amplitude, parse_finite, parse_fraction};

/// Arguments of `dualrub envelope`.
#[derive(Debug, Clone, clap::Args)]
pub struct Args {
    /// What to do.
    #[command(subcommand)]
    pub action: Action,
}

/// The `envelope` subcommands.
#[derive(Debug, Clone, clap::Subcommand)]
pub enum Action {
    /// Write an envelope file (rub envelope and healthy band per rotor).
    Export(ExportArgs),
    /// Check a measured (omega1, amplitude) against an envelope file.
    Check(CheckArgs),
    /// List the bands and sectors of an envelope file.
    Info(InfoArgs),
    /// Write a probe record synthesised from a harmonic-balance steady
    /// state (any branch, also an unstable one) for the firmware.
    ProbeRecord(ProbeRecordArgs),
}

/// Rotor selection of `export`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum RotorChoice {
    /// Both rotors.
    Both,
    /// HP rotor (r_h).
    Hp,
    /// LP rotor (r_l).
    Lp,
}

/// One rotor.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum RotorArg {
    /// HP rotor (r_h).
    Hp,
    /// LP rotor (r_l).
    Lp,
}

impl From<RotorArg> for Rotor {
    fn from(r: RotorArg) -> Rotor {
        match r {
            RotorArg::Hp => Rotor::Hp,
            RotorArg::Lp => Rotor::Lp,
        }
    }
}

/// Value width of the file.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum PrecisionArg {
    /// 4-byte floats (half the size; ~7 digits).
    F32,
    /// 8-byte floats.
    F64,
}

impl From<PrecisionArg> for Precision {
    fn from(p: PrecisionArg) -> Precision {
        match p {
            PrecisionArg::F32 => Precision::F32,
            PrecisionArg::F64 => Precision::F64,
        }
    }
}

/// Arguments of `dualrub envelope export`.
#[derive(Debug, Clone, clap::Args)]
#[command(group(clap::ArgGroup::new("source").required(true).args(["from_sweep", "case", "from_uq"])))]
pub struct ExportArgs {
    /// Build the bands from the deterministic sweep (rub model and no-rub
    /// linear model) ± `--margin`.
    #[arg(long)]
    pub from_sweep: bool,
    /// Build the bands from the output directory of a `dualrub uq` run
    /// (`bounds.csv`, `uq.json`): the rub envelope from its bounds widened
    /// by the verified guard band (stored per band), the healthy band as
    /// for `--case` (`--samples` per sector), and the predicted
    /// rub-indicator table from `indicator.csv` when the run wrote one.
    #[arg(long, value_name = "DIR")]
    pub from_uq: Option<PathBuf>,
    /// Build the bands from the UQ case N (1..=9) of the paper: the rub
    /// envelope from the surrogate bounds on the PAI grid, the
    /// healthy band from the no-rub responses at the interval box's vertices
    /// and centre (`--samples` per sector; `--margin`, `--a-scale`,
    /// `--from/--to` do not apply).
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u8).range(1..=9))]
    pub case: Option<u8>,
    /// With --from-sweep: put the unstable solutions of the rub model (the
    /// middle branch of a hysteresis loop, …) into the rub envelope too. By
    /// default the rub envelope covers the stable solutions only (Hill
    /// exponents, as `dualrub sweep` reports them).
    #[arg(long, requires = "from_sweep")]
    pub include_unstable: bool,
    /// With --from-sweep: do not store the predicted rub-indicator table
    /// (format v2) — the file is then format v1.
    #[arg(long, requires = "from_sweep")]
    pub no_indicator: bool,
    /// Relative half-width of the band with --from-sweep: `5%` or `0.05`.
    #[arg(long, default_value = "5%", value_parser = parse_fraction)]
    pub margin: f64,
    /// Angle samples per sector (4..=65536).
    #[arg(long, default_value_t = 256,
          value_parser = clap::value_parser!(u32).range(4..=65536))]
    pub samples: u32,
    /// Value width in the file.
    #[arg(long, value_enum, default_value_t = PrecisionArg::F64)]
    pub precision: PrecisionArg,
    /// Amplitude factor A of the polar plane [rad/s per m].
    #[arg(long, default_value_t = DEFAULT_A_SCALE, value_parser = parse_positive)]
    pub a_scale: f64,
    /// Which rotors.
    #[arg(long, value_enum, default_value_t = RotorChoice::Both)]
    pub rotor: RotorChoice,
    /// Sweep start speed in rad/s, or with a unit (600rpm, 10Hz).
    #[arg(long, value_name = "SPEED", default_value_t = 0.0, allow_negative_numbers = true,
          value_parser = crate::units::speed_arg)]
    pub from: f64,
    /// Sweep end speed in rad/s, or with a unit (14000rpm, 230Hz).
    #[arg(long, value_name = "SPEED", default_value_t = 1500.0, allow_negative_numbers = true,
          value_parser = crate::units::speed_arg)]
    pub to: f64,
    /// Output file.
    #[arg(short = 'o', long = "out", value_name = "FILE")]
    pub out: PathBuf,
    /// The rotor model.
    #[command(flatten)]
    pub model: ModelArgs,
}

/// Arguments of `dualrub envelope check`.
#[derive(Debug, Clone, clap::Args)]
pub struct CheckArgs {
    /// The envelope file.
    pub file: PathBuf,
    /// Measured LP speed omega1 in rad/s, or with a unit (10000rpm, 175Hz).
    #[arg(long, value_name = "SPEED", allow_negative_numbers = true,
          value_parser = crate::units::speed_arg,
          required_unless_present = "csv", conflicts_with = "csv")]
    pub omega: Option<f64>,
    /// Measured amplitude of the chosen rotor (finite, ≥ 0) in m, or with a
    /// unit (290um, 0.29mm).
    #[arg(long, value_name = "LENGTH", allow_negative_numbers = true,
          value_parser = parse_amplitude,
          required_unless_present = "csv", conflicts_with = "csv")]
    pub amp: Option<f64>,
    /// Check a whole run-up instead of one point: CSV with a header and
    /// columns `omega1,r_h` and optionally `r_l`, `rub_indicator`; per-row
    /// verdicts to stdout, or to DIR/runup.csv with --out.
    #[arg(long, value_name = "RUN.csv")]
    pub csv: Option<PathBuf>,
    /// With --csv: write DIR/runup.csv (per-row verdicts) and DIR/runup.png
    /// (the run-up over the envelope).
    #[arg(long, value_name = "DIR", requires = "csv")]
    pub out: Option<PathBuf>,
    /// Measured rub indicator (`dualrub measure`'s `rub_indicator`; HP
    /// rotor): adds the spectral check (keys `indicator`, `diagnosis`,
    /// `diagnosis_text`): `rub_spectral` where the amplitude looks healthy
    /// but the spectrum shows rub.
    #[arg(long, value_name = "I", allow_negative_numbers = true,
          value_parser = parse_finite, conflicts_with = "csv")]
    pub indicator: Option<f64>,
    /// Whose amplitude.
    #[arg(long, value_enum, default_value_t = RotorArg::Hp)]
    pub rotor: RotorArg,
    /// Clearance δ in m at which the HP healthy band is clipped (an HP
    /// amplitude above δ is never healthy); default: δ of the rotor
    /// (`--params`, or the reference rotor).
    #[arg(long, value_name = "M", value_parser = parse_positive)]
    pub delta: Option<f64>,
    /// The rotor whose clearance applies (when `--delta` is not given).
    #[command(flatten)]
    pub model: ModelArgs,
    /// Print one JSON object (keys: omega1, amplitude, rotor, rub, healthy,
    /// condition, condition_text; rub/healthy: verdict, above, below,
    /// sector, alpha; indicator {value, threshold, spectrum, predicted
    /// {verdict, above, below}}, diagnosis, diagnosis_text: null without
    /// --indicator).
    #[arg(long)]
    pub json: bool,
    /// For scripts: exit with status 3 (after the report) when the
    /// condition is `anomalous` (`--fail-on anomalous`), or `rub` or
    /// `anomalous` (`--fail-on rub`); a speed no band covers
    /// (`out_of_range`) exits 3 with either.
    #[arg(long, value_enum, value_name = "anomalous|rub")]
    pub fail_on: Option<FailOn>,
}

/// The conditions `envelope check --fail-on` turns into exit status 3.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum FailOn {
    /// `anomalous` (and `out_of_range`).
    Anomalous,
    /// `rub` or `anomalous` (and `out_of_range`).
    Rub,
}

impl FailOn {
    /// Whether the condition code (`CheckReport::condition`) fails.
    pub fn fails(self, condition: &str) -> bool {
        match self {
            FailOn::Anomalous => matches!(condition, "anomalous" | "out_of_range"),
            FailOn::Rub => matches!(condition, "rub" | "anomalous" | "out_of_range"),
        }
    }

    fn name(self) -> &'static str {
        match self {
            FailOn::Anomalous => "anomalous",
            FailOn::Rub => "rub",
        }
    }
}

/// Arguments of `dualrub envelope info`.
#[derive(Debug, Clone, clap::Args)]
pub struct InfoArgs {
    /// The envelope file.
    pub file: PathBuf,
    /// Print JSON.
    #[arg(long)]
    pub json: bool,
}

/// Runs `dualrub envelope …`.
pub fn run(args: &Args, out: &mut dyn Write) -> Result<(), HostError> {
    match &args.action {
        Action::Export(a) => export(a, out),
        Action::Check(a) => check(a, out),
        Action::Info(a) => info(a, out),
        Action::ProbeRecord(a) => super::probe_record::run(a, out),
    }
}

fn export(args: &ExportArgs, out: &mut dyn Write) -> Result<(), HostError> {
    // A device node, FIFO or symbolic link is refused before the work.
    crate::output::check_output_file(&args.out)?;
    let model = args.model.load()?;
    let rotors = match args.rotor {
        RotorChoice::Both => vec![Rotor::Hp, Rotor::Lp],
        RotorChoice::Hp => vec![Rotor::Hp],
        RotorChoice::Lp => vec![Rotor::Lp],
    };
    let uq_opts = UqEnvelopeOptions {
        precision: args.precision.into(),
        rotors: rotors.clone(),
        samples: args.samples as usize,
    };
    let set = if let Some(case) = args.case {
        from_uq_case(&model, case as u32, &uq_opts)?
    } else if let Some(dir) = &args.from_uq {
        from_uq_dir(dir, &uq_opts)?
    } else {
        let opts = SweepEnvelopeOptions {
            margin: args.margin,
            samples: args.samples as usize,
            a_scale: args.a_scale,
            precision: args.precision.into(),
            rotors,
            from: args.from,
            to: args.to,
            include_unstable: args.include_unstable,
            indicator: !args.no_indicator,
            ..SweepEnvelopeOptions::default()
        };
        from_sweep(&model, &opts)?
    };
    let bytes = set.write(&args.out)?;
    let crc = u32::from_le_bytes(bytes[bytes.len() - 4..].try_into().unwrap_or([0; 4]));
    writeln!(
        out,
        "wrote {} ({} bytes, {}, {} bands, {} sectors, {} samples, CRC-32 {crc:#010x})",
        args.out.display(),
        bytes.len(),
        set.precision.name(),
        set.bands.len(),
        set.bands.iter().map(|b| b.sectors.len()).sum::<usize>(),
        set.bands.iter().map(|b| b.sample_count()).sum::<usize>(),
    )
    .map_err(HostError::Output)
}

fn check(args: &CheckArgs, out: &mut dyn Write) -> Result<(), HostError> {
    let set = EnvelopeSet::read(&args.file)?;
    let rotor: Rotor = args.rotor.into();
    if set.bands.iter().all(|b| b.id.rotor != rotor) {
        return Err(HostError::InvalidOption {
            option: "--rotor",
            message: format!(
                "`{}` has no band for rotor {} (it has: {})",
                args.file.display(),
                rotor.name(),
                set.bands
                    .iter()
                    .map(|b| b.id.rotor.name())
                    .collect::<std::collections::BTreeSet<_>>()
                    .into_iter()
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
        });
    }
    let delta = match args.delta {
        Some(d) => d,
        None => args.model.load()?.params().delta,
    };
    let (Some(omega), Some(amp)) = (args.omega, args.amp) else {
        return super::runup::run(args.csv.as_deref(), args.out.as_deref(), &set, delta, out);
    };
    let mut report = set.check_with_clearance(rotor, omega, amp, delta);
    if let Some(i) = args.indicator {
        if rotor != Rotor::Hp {
            return Err(HostError::InvalidOption {
                option: "--indicator",
                message: "the rub indicator is an HP quantity: use it with --rotor hp".into(),
            });
        }
        report = set.with_indicator(report, i);
    }
    let verdict = || match args.fail_on {
        Some(f) if f.fails(&report.condition) => Err(HostError::CheckFailed {
            condition: report.condition.clone(),
            fail_on: f.name(),
        }),
        _ => Ok(()),
    };
    if args.json {
        let text = serde_json::to_string(&report).map_err(HostError::Json)?;
        writeln!(out, "{text}").map_err(HostError::Output)?;
        return verdict();
    }
    let rotor: Rotor = args.rotor.into();
    let w = |out: &mut dyn Write, s: String| writeln!(out, "{s}").map_err(HostError::Output);
    w(
        out,
        format!(
            "envelope `{}`: rotor {}, omega1 = {} rad/s, amplitude = {:e} m",
            args.file.display(),
            rotor.name(),
            omega,
            amp
        ),
    )?;
    for (name, kind) in [
        ("rub envelope", env::Kind::Rub),
        ("healthy band", env::Kind::Healthy),
    ] {
        let line = match set.band(env::BandId { rotor, kind }) {
            None => "(not in the file)".to_string(),
            Some(b) => {
                let v = b.check(omega, amp);
                match env::locate(b, omega, amp) {
                    Some(l) => format!(
                        "{v} (sector {}, alpha = {:.6} rad, rho = {:.4} in [{:.4}, {:.4}])",
                        l.sector, l.alpha, l.rho, l.rho_lo, l.rho_hi
                    ),
                    None => v.to_string(),
                }
            }
        };
        w(out, format!("  {name}: {line}"))?;
    }
    if rotor == Rotor::Hp && amp > delta {
        w(
            out,
            format!("  clearance: r_h > delta = {delta:e} m: the healthy band is clipped at delta"),
        )?;
    }
    w(out, format!("  condition: {}", report.condition_text))?;
    if let (Some(i), Some(d)) = (&report.indicator, &report.diagnosis_text) {
        let pred = i
            .predicted
            .as_ref()
            .map_or("no predicted table in the file".into(), |p| {
                format!(
                    "{} the predicted interval (above by {:e}, below by {:e})",
                    p.verdict, p.above, p.below
                )
            });
        w(
            out,
            format!(
                "  rub indicator {:e}: spectrum {} (threshold {:e}); {pred}",
                i.value, i.spectrum, i.threshold
            ),
        )?;
        w(out, format!("  diagnosis: {d}"))?;
    }
    verdict()
}

#[derive(Serialize)]
struct SectorInfo {
    omega0: f64,
    r0: f64,
    a_scale: f64,
    samples: usize,
    alpha_first: f64,
    alpha_last: f64,
}

#[derive(Serialize)]
struct BandInfo {
    id: String,
    sectors: Vec<SectorInfo>,
    samples: usize,
    omega_min: Option<f64>,
    omega_max: Option<f64>,
    /// Guard band \[m\] (format v2; 0 if none).
    guard_band: f64,
}

#[derive(Serialize)]
struct IndicatorInfo {
    threshold: f64,
    cells: usize,
    omega_min: f64,
    omega_max: f64,
    max_hi: f64,
    edges: Vec<f64>,
    lo: Vec<f64>,
    hi: Vec<f64>,
}

#[derive(Serialize)]
struct FileInfo {
    bytes: usize,
    version: u16,
    precision: &'static str,
    crc32: String,
    bands: Vec<BandInfo>,
    /// The predicted rub-indicator table (format v2), `null` if none.
    indicator: Option<IndicatorInfo>,
}

fn info(args: &InfoArgs, out: &mut dyn Write) -> Result<(), HostError> {
    let set = EnvelopeSet::read(&args.file)?;
    let bytes = crate::input::read_capped(&args.file, env::format::MAX_FILE_LEN as u64)?;
    let crc = u32::from_le_bytes(bytes[bytes.len() - 4..].try_into().unwrap_or([0; 4]));
    let info = FileInfo {
        bytes: bytes.len(),
        version: u16::from_le_bytes([bytes[4], bytes[5]]),
        precision: set.precision.name(),
        crc32: format!("{crc:#010x}"),
        bands: set
            .bands
            .iter()
            .map(|b| {
                let range = env::omega_range(b);
                BandInfo {
                    id: b.id.to_string(),
                    sectors: (0..b.sector_count())
                        .filter_map(|k| b.sector(k))
                        .map(|s| SectorInfo {
                            omega0: s.omega0,
                            r0: s.r0,
                            a_scale: s.a_scale,
                            samples: s.len(),
                            alpha_first: s.alpha.first().copied().unwrap_or(f64::NAN),
                            alpha_last: s.alpha.last().copied().unwrap_or(f64::NAN),
                        })
                        .collect(),
                    samples: b.sample_count(),
                    omega_min: range.map(|r| r.0),
                    omega_max: range.map(|r| r.1),
                    guard_band: set.guard_band(b.id),
                }
            })
            .collect(),
        indicator: set.indicator.as_ref().map(|t| IndicatorInfo {
            threshold: t.threshold,
            cells: t.lo.len(),
            omega_min: t.edges.first().copied().unwrap_or(f64::NAN),
            omega_max: t.edges.last().copied().unwrap_or(f64::NAN),
            max_hi: t.hi.iter().copied().fold(0.0, f64::max),
            edges: t.edges.clone(),
            lo: t.lo.clone(),
            hi: t.hi.clone(),
        }),
    };
    if args.json {
        let text = serde_json::to_string_pretty(&info).map_err(HostError::Json)?;
        return writeln!(out, "{text}").map_err(HostError::Output);
    }
    let mut s = format!(
        "envelope `{}`: {} bytes, format v{}, {}, CRC-32 {}\n",
        args.file.display(),
        info.bytes,
        info.version,
        info.precision,
        info.crc32
    );
    for b in &info.bands {
        s += &format!(
            "band {}: {} sectors, {} samples, omega1 {:.3} .. {:.3} rad/s, guard band {:.4e} m\n",
            b.id,
            b.sectors.len(),
            b.samples,
            b.omega_min.unwrap_or(f64::NAN),
            b.omega_max.unwrap_or(f64::NAN),
            b.guard_band
        );
        for (k, sec) in b.sectors.iter().enumerate() {
            s += &format!(
                "  sector {k}: origin ({} rad/s, {:e} m), A = {:e}, {} samples, alpha {:.6} .. {:.6} rad\n",
                sec.omega0, sec.r0, sec.a_scale, sec.samples, sec.alpha_first, sec.alpha_last
            );
        }
    }
    match &info.indicator {
        Some(t) => {
            s += &format!(
                "rub indicator: {} cells over omega1 {:.3} .. {:.3} rad/s, largest predicted {:e}, healthy threshold {:e}\n",
                t.cells, t.omega_min, t.omega_max, t.max_hi, t.threshold
            );
        }
        None => s += "rub indicator: no predicted table\n",
    }
    write!(out, "{s}").map_err(HostError::Output)
}
