//! Validated settings of the speed sweep (pseudo-arc-length continuation).

use crate::speed;

/// A setting outside its documented range.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("sweep setting `{name}` = {value}: {requirement}")]
pub struct SettingError {
    /// The setting's name (as the CLI flag without dashes where one exists).
    pub name: &'static str,
    /// The rejected value.
    pub value: f64,
    /// What it must satisfy.
    pub requirement: &'static str,
}

/// Settings of [`crate::continuation::sweep`]. Build with
/// [`SweepSettings::new`] (validated) and adjust with the `with_*` methods;
/// each method's doc gives range and default.
#[derive(Debug, Clone, PartialEq)]
pub struct SweepSettings {
    pub(crate) from: f64,
    pub(crate) to: f64,
    pub(crate) linear_step: f64,
    pub(crate) initial_step: f64,
    pub(crate) min_step: f64,
    pub(crate) max_step: f64,
    pub(crate) omega_scale: f64,
    pub(crate) max_points: usize,
    pub(crate) corrector_iterations: u16,
    pub(crate) tolerance: f64,
    pub(crate) max_turn: f64,
    pub(crate) amplitude_grid: usize,
    pub(crate) fold_scan: FoldScan,
}

/// How a segment near a fold is searched for sign changes of dω1/ds
/// ([`SweepSettings::with_fold_scan`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum FoldScan {
    /// Sample points that separate every contact event of the segment (an
    /// AFT grid point crossing r = δ), so that fold pairs narrower than a
    /// step, made by the jumps of dω1/ds at single events, are found too.
    /// The default, and what `dualrub sweep` reports.
    #[default]
    Events,
    /// Only the accepted path points: every sign change of dω1/ds between
    /// two neighbouring path points is located (by the same root solve, to
    /// the same precision); a fold pair that begins and ends inside one
    /// step is not looked for. What UQ and ISM samples use
    /// ([`crate::uq::uq_sweep_settings`], whose step cap is 0.05): about
    /// half the sweep's instructions near the folds of the second peak.
    PathPoints,
}

fn check(
    name: &'static str,
    value: f64,
    ok: bool,
    requirement: &'static str,
) -> Result<(), SettingError> {
    if ok && value.is_finite() {
        Ok(())
    } else {
        Err(SettingError {
            name,
            value,
            requirement,
        })
    }
}

impl SweepSettings {
    /// A sweep of the LP speed from `from` to `to` [rad/s]:
    /// 0 ≤ from < to ≤ 1e5 (`OMEGA_MAX`, checked by [`speed::in_range`]).
    /// Defaults otherwise.
    pub fn new(from: f64, to: f64) -> Result<Self, SettingError> {
        check("from", from, speed::in_range(from), speed::REQUIREMENT)?;
        check("to", to, speed::in_range(to), speed::REQUIREMENT)?;
        check("to", to, to > from, "must be greater than `from`")?;
        Ok(SweepSettings {
            from,
            to,
            linear_step: 20.0,
            initial_step: 0.05,
            min_step: 1e-6,
            max_step: 0.3,
            omega_scale: 100.0,
            max_points: 20_000,
            corrector_iterations: 12,
            tolerance: 1e-9,
            max_turn: 0.5,
            amplitude_grid: dualrub_core::amplitude::DEFAULT_GRID,
            fold_scan: FoldScan::Events,
        })
    }

    /// The reference sweep of the paper: 0–1500 rad/s.
    pub fn paper() -> Self {
        // Constant arguments in range: cannot fail.
        Self::new(0.0, 1500.0).unwrap_or_else(|_| unreachable!("0 < 1500 is a valid range"))
    }

    /// Largest speed step of the linear (no-contact) march [rad/s],
    /// (0, 100]; default 20. Steps shrink automatically near resonances.
    pub fn with_linear_step(mut self, v: f64) -> Result<Self, SettingError> {
        check(
            "linear_step",
            v,
            v > 0.0 && v <= 100.0,
            "must be in (0, 100] rad/s",
        )?;
        self.linear_step = v;
        Ok(self)
    }

    /// Initial, minimum and maximum arc-length step in scaled units
    /// (a unit is `omega_scale` rad/s or δ of HP coefficient change):
    /// 0 < min ≤ initial ≤ max ≤ 10; defaults 0.05, 1e-6, 0.3.
    pub fn with_steps(mut self, initial: f64, min: f64, max: f64) -> Result<Self, SettingError> {
        check("min_step", min, min > 0.0, "must be > 0")?;
        check(
            "max_step",
            max,
            max >= min && max <= 10.0,
            "must be in [min_step, 10]",
        )?;
        check(
            "initial_step",
            initial,
            initial >= min && initial <= max,
            "must be in [min_step, max_step]",
        )?;
        self.initial_step = initial;
        self.min_step = min;
        self.max_step = max;
        Ok(self)
    }

    /// Speed scale of the arc-length metric [rad/s per unit], (0, 1e4];
    /// default 100. The HP coefficients are scaled by the clearance δ.
    pub fn with_omega_scale(mut self, v: f64) -> Result<Self, SettingError> {
        check(
            "omega_scale",
            v,
            v > 0.0 && v <= 1e4,
            "must be in (0, 1e4] rad/s",
        )?;
        self.omega_scale = v;
        Ok(self)
    }

    /// Cap on accepted points, [10, 1e6]; default 20000.
    pub fn with_max_points(mut self, v: usize) -> Result<Self, SettingError> {
        check(
            "max_points",
            v as f64,
            (10..=1_000_000).contains(&v),
            "must be in [10, 1e6]",
        )?;
        self.max_points = v;
        Ok(self)
    }

    /// Corrector iteration cap per step, [2, 100]; default 12.
    pub fn with_corrector_iterations(mut self, v: u16) -> Result<Self, SettingError> {
        check(
            "corrector_iterations",
            v as f64,
            (2..=100).contains(&v),
            "must be in [2, 100]",
        )?;
        self.corrector_iterations = v;
        Ok(self)
    }

    /// Corrector tolerance on the scaled step ‖Δy‖∞ (relative to 1 + ‖y‖∞), (0, 1e-3]; default 1e-9.
    pub fn with_tolerance(mut self, v: f64) -> Result<Self, SettingError> {
        check("tolerance", v, v > 0.0 && v <= 1e-3, "must be in (0, 1e-3]")?;
        self.tolerance = v;
        Ok(self)
    }

    /// Largest accepted turn of the tangent between steps \[rad\], (0, π/2];
    /// default 0.5. Larger turns make the step shrink and retry.
    pub fn with_max_turn(mut self, v: f64) -> Result<Self, SettingError> {
        check(
            "max_turn",
            v,
            v > 0.0 && v <= core::f64::consts::FRAC_PI_2,
            "must be in (0, pi/2]",
        )?;
        self.max_turn = v;
        Ok(self)
    }

    /// How segments near a fold are searched for folds; default
    /// [`FoldScan::Events`].
    pub fn with_fold_scan(mut self, scan: FoldScan) -> Self {
        self.fold_scan = scan;
        self
    }

    /// The fold search of this sweep ([`Self::with_fold_scan`]).
    pub fn fold_scan(&self) -> FoldScan {
        self.fold_scan
    }

    /// Start speed [rad/s].
    pub fn from(&self) -> f64 {
        self.from
    }

    /// End speed [rad/s].
    pub fn to(&self) -> f64 {
        self.to
    }
}
