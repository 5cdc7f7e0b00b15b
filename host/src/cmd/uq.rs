//! `dualrub uq (--case N | --uncertain NAME=BETA …) [--order q] [--out DIR]`:
//! interval bounds of the response curves by the Chebyshev collocation
//! surrogate with polar angle interpolation (paper Sections 4–6).
//!
//! Writes, all-or-nothing, into DIR (default `out`):
//! * `bounds.csv` — per rotor and angle sample: sector (origin index), α,
//!   ρ_lo, ρ_hi and the Cartesian (ω, r) of both bounds (columns in
//!   [`crate::uq::output::bounds_csv`]);
//! * `uq.json` — parameters, case, surrogate order, sample count, origins,
//!   band widths, timings;
//! * `uq_r_h`, `uq_r_l` (.svg, .png) — red band = surrogate range, blue line
//!   = deterministic response, clearance line (Figs. 13–21);
//! * `uq_polar_r_h_<sector>` (.svg, .png) — the polar view of every sector
//!   above r0 (Fig. 10).

use std::io::Write;
use std::path::PathBuf;

use dualrub_core::RotorModel;

use crate::cmd::ModelArgs;
use crate::error::HostError;
use crate::output::OutputSet;
use crate::pai::{OriginChoice, PaiSettings};
use crate::uq::{interval, IntervalModel, Uncertain, UqSettings};

/// The uncertain parameters and surrogate options shared by `uq` and `ism`.
#[derive(Debug, Clone, clap::Args)]
pub struct UqArgs {
    /// One of the paper's nine cases (Table 2; listed in docs/model.md,
    /// section 6), 1..=9.
    #[arg(
        long,
        value_name = "N",
        conflicts_with = "uncertain",
        required_unless_present = "uncertain"
    )]
    pub case: Option<u32>,
    /// An uncertain parameter NAME=BETA (e.g. e1=10%); repeatable. Names:
    /// e1, e2, C1, C2, C3, K1, K2, K3, Khl, lam, Kc, delta, mu, ml, mh.
    #[arg(long, value_name = "NAME=BETA")]
    pub uncertain: Vec<String>,
    /// Surrogate order q (default 4 for up to three variables, 3 for more).
    #[arg(long, value_name = "Q")]
    pub order: Option<usize>,
    /// Seed of the collocation point choice.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Polar origins: `paper` (0, 887, 967, 1068, 1500 rad/s, r0 = δ),
    /// `auto`, or a comma-separated list of speeds (rad/s, or with a unit:
    /// 0,8470rpm,…). Default: the paper's, replaced by automatic ones if a
    /// sample's curve does not fit them.
    #[arg(long, value_name = "paper|auto|W0,W1,…")]
    pub origins: Option<String>,
    /// The rotor.
    #[command(flatten)]
    pub model: ModelArgs,
}

impl UqArgs {
    /// The interval model and settings.
    pub fn load(&self) -> Result<(IntervalModel, UqSettings), HostError> {
        let vars = self.variables()?;
        let model = self.model.load()?;
        self.with_model(vars, &model)
    }

    /// The interval model and settings for a given rotor (`self.model` is
    /// ignored): for library callers that hold a validated model.
    pub fn load_for(&self, model: &RotorModel) -> Result<(IntervalModel, UqSettings), HostError> {
        self.with_model(self.variables()?, model)
    }

    /// The uncertain parameters: the case's, or the parsed `--uncertain`s.
    pub fn variables(&self) -> Result<Vec<Uncertain>, HostError> {
        match self.case {
            Some(n) => interval::case(n),
            None => self.uncertain.iter().map(|s| Uncertain::parse(s)).collect(),
        }
    }

    fn with_model(
        &self,
        vars: Vec<Uncertain>,
        model: &RotorModel,
    ) -> Result<(IntervalModel, UqSettings), HostError> {
        let space = IntervalModel::new(*model.params(), vars)?;
        let mut settings = UqSettings {
            order: self.order,
            seed: self.seed,
            ..UqSettings::default()
        };
        if let Some(q) = self.order {
            if !(1..=8).contains(&q) {
                return Err(HostError::InvalidOption {
                    option: "--order",
                    message: format!("the surrogate order must be in 1..=8, got {q}"),
                });
            }
        }
        if let Some(o) = &self.origins {
            settings.origin_fallback = false;
            settings.pai = PaiSettings {
                origins: parse_origins(o)?,
                ..PaiSettings::default()
            };
        }
        Ok((space, settings))
    }
}

/// Parses `--origins`.
pub fn parse_origins(s: &str) -> Result<OriginChoice, HostError> {
    match s.trim() {
        "paper" => Ok(OriginChoice::Paper),
        "auto" => Ok(OriginChoice::Auto),
        list => list
            .split(',')
            .map(|w| crate::units::parse_speed(w).map(|(v, _)| v))
            .collect::<Result<Vec<_>, _>>()
            .map(OriginChoice::Speeds)
            .map_err(|_| HostError::InvalidOption {
                option: "--origins",
                message: format!(
                    "expected paper, auto or a list of speeds like 0,887,967,1068,1500; got `{s}`"
                ),
            }),
    }
}

/// Arguments of `dualrub uq`.
#[derive(Debug, Clone, clap::Args)]
pub struct Args {
    /// Uncertain parameters and surrogate options.
    #[command(flatten)]
    pub uq: UqArgs,
    /// Output directory (created if missing).
    #[arg(long, value_name = "DIR", default_value = "out")]
    pub out: PathBuf,
    /// Skip the SVG/PNG plots.
    #[arg(long)]
    pub no_plots: bool,
    /// Interior (Halton) points of the verification set: after the
    /// surrogate is built, real sweeps run at all 2^n box corners plus N
    /// interior points, and the surrogate's error there is reported (in
    /// uq.json and on the plots).
    #[arg(long, value_name = "N", default_value_t = crate::uq::verify::DEFAULT_VERIFY)]
    pub verify: usize,
    /// Skip the verification set.
    #[arg(long, conflicts_with = "verify")]
    pub no_verify: bool,
    /// Root-solve the nominal curve on the model at every angle sample
    /// (`rho_nominal` in bounds.csv; slow: one Newton solve per sample)
    /// and widen the bounds to hold it.
    #[arg(long)]
    pub exact_nominal: bool,
    /// Take the bounds over every steady state, stable or unstable
    /// (default: over stable solutions only; the Hill verdict of every
    /// sample path, see README).
    #[arg(long)]
    pub include_unstable: bool,
    /// Tolerance on the verified error, in percent (e.g. 0.1 or 0.1%):
    /// while the largest verified error (eta or the amplitude error, either
    /// rotor) exceeds it, the element holding the worst point is split in
    /// two (or, with --no-split or when a split does not fit, its order is
    /// raised) and the new collocation points are swept, within --budget. The run ends with the
    /// most accurate surrogate; uq.json reports every round and whether the
    /// budget ran out.
    #[arg(long, value_name = "PERCENT", default_value = "0.1")]
    pub tol: String,
    /// Most collocation sweeps over all rounds (default: 4 times the first
    /// round's, at least 120; 0: one round, no refinement).
    #[arg(long, value_name = "SWEEPS")]
    pub budget: Option<usize>,
    /// Refine by order only: do not split the box into elements
    /// (multi-element Chebyshev, the default refinement of --tol).
    #[arg(long)]
    pub no_split: bool,
    /// Node family of the collocation grids: gauss (zeros of T_m, the
    /// paper's; default) or lobatto (Chebyshev-Lobatto, the ends +-1
    /// included).
    #[arg(long, value_name = "gauss|lobatto")]
    pub nodes: Option<String>,
}

/// The adaptive options of `dualrub ism`: those of `uq` (same names and
/// meanings), but off by default (one round, as before), so that an ISM run
/// can measure the surrogate `uq` builds by default (`--tol 0.1`).
#[derive(Debug, Clone, Default, clap::Args)]
pub struct AdaptArgs {
    /// Tolerance on the verified error of the surrogate, in percent, as
    /// `uq --tol` (adaptive rounds within --budget). Default: one round
    /// (`uq`'s default is 0.1).
    #[arg(long, value_name = "PERCENT")]
    pub tol: Option<String>,
    /// Most collocation sweeps over all rounds, as `uq --budget`.
    #[arg(long, value_name = "SWEEPS", requires = "tol")]
    pub budget: Option<usize>,
    /// Refine by order only, as `uq --no-split`.
    #[arg(long, requires = "tol")]
    pub no_split: bool,
    /// Node family of the collocation grids, as `uq --nodes`.
    #[arg(long, value_name = "gauss|lobatto")]
    pub nodes: Option<String>,
}

impl AdaptArgs {
    /// Sets the adaptive options of `settings`.
    pub fn apply(&self, settings: &mut UqSettings) -> Result<(), HostError> {
        if let Some(t) = &self.tol {
            settings.tol = Some(parse_tol(t)?);
            settings.budget = self.budget;
            settings.split = !self.no_split;
        }
        if let Some(n) = &self.nodes {
            settings.nodes = crate::uq::chebyshev::Nodes::parse(n)?;
        }
        Ok(())
    }
}

/// Parses `--tol`: a positive percentage, with or without `%`.
pub fn parse_tol(s: &str) -> Result<f64, HostError> {
    let t = s.trim();
    let v = t.strip_suffix('%').unwrap_or(t).trim().parse::<f64>();
    match v {
        Ok(v) if v > 0.0 && v.is_finite() && v < 100.0 => Ok(v),
        _ => Err(HostError::InvalidOption {
            option: "--tol",
            message: format!(
                "expected a percentage between 0 and 100 (exclusive), like 0.1 or 0.1%; got `{s}`"
            ),
        }),
    }
}

// The orchestration lives in `crate::uq::run`; re-exported here for the
// library callers of the old paths (python/src).
use crate::uq::run::{report, run_surrogate, stage_uq, UQ_FILES};

/// Runs `dualrub uq`.
pub fn run(args: &Args, out: &mut dyn Write) -> Result<(), HostError> {
    let (space, mut settings) = args.uq.load()?;
    if args.verify > 1000 {
        return Err(HostError::InvalidOption {
            option: "--verify",
            message: format!(
                "the verification set takes 0..=1000 interior points, got {}",
                args.verify
            ),
        });
    }
    settings.verify = (!args.no_verify).then_some(args.verify);
    settings.exact_nominal = args.exact_nominal;
    settings.include_unstable = args.include_unstable;
    settings.tol = Some(parse_tol(&args.tol)?);
    settings.budget = args.budget;
    settings.split = !args.no_split;
    if let Some(n) = &args.nodes {
        settings.nodes = crate::uq::chebyshev::Nodes::parse(n)?;
    }
    let mut files = OutputSet::new(&args.out)?;
    files.owns(UQ_FILES);
    let res = run_surrogate(&space, &settings)?;
    stage_uq(
        &mut files,
        &res,
        args.uq.case,
        settings.seed,
        !args.no_plots,
    )?;
    let written = files.commit()?;
    writeln!(out, "{}", report(&res)).map_err(HostError::Output)?;
    for p in &written {
        writeln!(out, "wrote {}", p.display()).map_err(HostError::Output)?;
    }
    Ok(())
}
