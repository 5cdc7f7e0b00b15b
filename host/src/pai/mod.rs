//! Polar angle interpolation (PAI), paper Eq. 27–31 (docs/model.md §4).
//!
//! A response curve (ω̃_i, r̃_i) of a sweep is multi-valued in ω1 near the
//! folds, and every parameter sample of a UQ study has its own, unevenly
//! spaced speeds. PAI maps the curve to polar coordinates about origins
//! P0 = (ω0, r0),
//!
//! ```text
//! α = atan2(A (r − r0), ω − ω0),   ρ = sqrt((ω − ω0)² + (A (r − r0))²)      (Eq. 28)
//! ```
//!
//! splits it into *parts* (sectors) that are single-valued in α, and samples
//! ρ at angles α(j) that are the same for every parameter sample (Eq. 29).
//! The back-transform is ω = ω0 + ρ cos α, r = r0 + ρ sin α / A (Eq. 31 with
//! the origin shift the paper omits).
//!
//! ## Units
//! ω in rad/s, r in metres, so the amplification `a_scale` is in **rad/s per
//! metre**: [`A_SCALE_PAPER`] = 5·10⁵ rad/s/m is the paper's 500 with r in mm.
//!
//! ## Parts and angle ranges
//! Parts are delimited where the curve crosses r = r0 (one r0 per rotor
//! curve). A crossing has α = 0 seen from an origin on its left and ±π from
//! one on its right, whatever the parameters, so every sample's part starts
//! and ends at the same angles. The first origin must sit at the sweep's
//! start speed and the last at its end speed (the curve's ends then have
//! α = ±π/2 exactly). With the paper's five origins and r0 = δ the parts span
//! π/2, π, π, π, π/2; at the step π/2000 that is 1000 + 2000 + 2000 + 2000 +
//! 1000 = 8000 samples. Each part is sampled half-open, α(j) = α_start +
//! j (α_end − α_start)/N_k for j = 0 … N_k − 1, so a crossing appears once
//! (as the first sample of the next part) and the sweep's very last point
//! (ω = to) is not a sample.
//!
//! ## Interpolation (beyond the paper)
//! The curve is not splined blindly across the whole part:
//! * on **contact segments** (r_h > δ, from the continuation's dense
//!   points) ρ(α) is a not-a-knot cubic spline through the nodes (Eq. 30);
//! * on **linear segments** (no contact) the response is the linear one,
//!   r(ω) single-valued in ω; it is a not-a-knot spline r_lin(ω) through
//!   every contact-free point of the sweep (plus the exact exit grazing
//!   points), and ρ(α) is the intersection of the ray at α with that curve.
//!
//! The response has a slope discontinuity at every grazing point, so
//! segments meet there with C⁰ only (no spline rings across the kink).
//! When the uncertain parameters cannot change the linear response (K_c, δ,
//! μ only), every sample shares one [`LinearResponse`] computed once on a
//! fixed speed grid, which makes those samples identical, to the last bit,
//! wherever they are contact-free.
//!
//! ## Single-valuedness
//! Every part is checked: the polar angle must advance strictly along the
//! path (contact nodes and linear spline knots). A curve that turns back is
//! an error naming the rotor, the sector and the place, never a silent wrong
//! interpolation; so is a sample curve with a different number of crossings
//! or an origin outside its sector.
//!
//! ## The r_l curve
//! r_l never touches the casing; with r0 = δ its crossings lie in the linear
//! bands at other speeds than r_h's (≈ 862, 925, 1003, 1127 rad/s for the
//! reference rotor against r_h's ≈ 869, 912, 1022, 1112), so the paper's
//! origin speeds still lie inside its sectors and its humps (peaks ≈ 1.24 δ
//! and 1.43 δ) and dip (≈ 0.88 δ) stay clear of r0. The default is therefore
//! r0 = δ for both curves ([`PaiSettings::r0_l`] changes it).

//!
//! ## Modules
//! * [`curve`]: the response curve of a sweep (contact and linear segments);
//! * [`curve_data`]: its typed serde form and the flat checkpoint encoding;
//! * [`linear`]: the linear (contact-free) response r_lin(ω);
//! * [`parts`]: splitting one rotor's curve at the crossings of r = r0, and
//!   the side-aware polar angle on top of the core's transform
//!   ([`dualrub_core::envelope::SectorParams::to_polar`]);
//! * [`layout`]: origins and shared angle samples, sampling ρ(α(j));
//! * [`origins`]: the automatic r0 and origin speeds, from the
//!   deterministic curve or from every sample of the box at once
//!   ([`auto_layout_over`], for topology changes inside the box);
//! * [`polyline`]: the same transform for plain polylines (deterministic
//!   curve and band edges) with the rays intersected by the core's
//!   [`chord_radius`](dualrub_core::envelope::chord_radius): the sectors of
//!   the envelope files;
//! * [`spline`]: the not-a-knot cubic spline.
//!
//! ## Rotors
//! The rotor is the core's [`Rotor`] (one enum for PAI, envelopes and
//! files). The PAI's own order and names are [`CURVES`] (r_h first: index 0
//! of layouts and bounds) and [`curve_name`] (`"r_h"`, `"r_l"`: the names in
//! `uq.json`, `bounds.csv` and the plots).

pub mod curve;
pub mod curve_data;
pub mod layout;
pub mod linear;
pub mod origins;
pub mod parts;
pub mod polyline;
pub mod spline;

use std::f64::consts::PI;

use dualrub_core::envelope::Rotor;

use crate::error::HostError;

pub use curve::{Curve, Segment};
pub use curve_data::CurveData;
pub use layout::{PaiLayout, PartLayout};
pub use linear::LinearResponse;
pub use origins::{auto_layout_over, auto_r0};
pub use parts::crossings;
pub use polyline::{origin_speeds, polar_sectors, split_at_level, Part, PolarSector};

/// The paper's amplification, 500 with r in mm: 5·10⁵ rad/s per metre.
pub const A_SCALE_PAPER: f64 = 5.0e5;

/// The paper's origin speeds ω0 [rad/s] (all with r0 = δ).
pub const PAPER_ORIGINS: [f64; 5] = [0.0, 887.0, 967.0, 1068.0, 1500.0];

/// The paper's angle step, π/2000 rad.
pub const PAPER_STEP: f64 = PI / 2000.0;

/// Both rotors in the PAI's order, r_h first (index 0 of
/// [`crate::uq::UqResult::bounds`], of the nominal layouts and of
/// `bounds.csv`).
pub const CURVES: [Rotor; 2] = [Rotor::Hp, Rotor::Lp];

/// The name of a rotor's amplitude curve: `"r_h"` or `"r_l"` (as in
/// `uq.json`, `bounds.csv` and the plots; the envelope files use
/// [`Rotor::name`], `"hp"`/`"lp"`).
pub fn curve_name(rotor: Rotor) -> &'static str {
    match rotor {
        Rotor::Hp => "r_h",
        Rotor::Lp => "r_l",
    }
}

/// The rotor of a curve name (`"r_h"`, `"r_l"`), the inverse of
/// [`curve_name`].
pub fn rotor_of_curve(name: &str) -> Option<Rotor> {
    CURVES.into_iter().find(|&r| curve_name(r) == name)
}

/// The position of `rotor` in [`CURVES`].
pub fn curve_index(rotor: Rotor) -> usize {
    match rotor {
        Rotor::Hp => 0,
        Rotor::Lp => 1,
    }
}

/// Serde form of a rotor as its curve name (`"r_h"`, `"r_l"`).
pub mod curve_name_serde {
    use super::*;
    use serde::{Deserialize, Deserializer, Serializer};

    /// Writes [`curve_name`].
    pub fn serialize<S: Serializer>(rotor: &Rotor, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(curve_name(*rotor))
    }

    /// Reads [`curve_name`] back.
    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Rotor, D::Error> {
        let name = String::deserialize(d)?;
        rotor_of_curve(&name).ok_or_else(|| {
            serde::de::Error::custom(format!("unknown rotor `{name}` (expected r_h or r_l)"))
        })
    }
}

/// Bracketed root of an infallible `f` on `[a, b]` given `fa = f(a)`,
/// `fb = f(b)` of opposite signs (or zero), to `tol` in x: a thin adapter
/// (tolerance and infallible closure) around the one Illinois solver,
/// [`dualrub_core::root::illinois`]. Returns its best point.
pub(crate) fn root_in(
    f: impl FnMut(f64) -> f64,
    a: f64,
    b: f64,
    fa: f64,
    fb: f64,
    tol: f64,
) -> f64 {
    let mut f = f;
    let tol = dualrub_core::root::RootTolerance {
        x: tol,
        f: 0.0,
        max_evaluations: 100,
    };
    match dualrub_core::root::illinois(
        |x| Ok::<f64, std::convert::Infallible>(f(x)),
        a,
        b,
        fa,
        fb,
        tol,
    ) {
        Ok(br) => br.best,
        Err(never) => match never {},
    }
}

/// How the origin speeds ω0 are chosen.
#[derive(Debug, Clone, PartialEq)]
pub enum OriginChoice {
    /// The paper's [`PAPER_ORIGINS`] (for both rotors).
    Paper,
    /// From the deterministic curve (beyond the paper): r0, unless set
    /// explicitly, from [`auto_r0`] (halfway between the lowest hump peak
    /// and the highest dip floor, so that samples keep the crossings); the
    /// first and last origins at the sweep's start and end speeds; for every
    /// part between two crossings the speed, scanned over 10–90 % of the gap
    /// between its crossings in 5 % steps, with the largest transversality
    /// margin (the smallest sine of the angle between ray and curve over the
    /// part's nodes) — the origin most robust to the parameter samples.
    Auto,
    /// Explicit speeds [rad/s], increasing, first = sweep start, last =
    /// sweep end (for both rotors).
    Speeds(Vec<f64>),
}

/// Settings of the transform.
#[derive(Debug, Clone, PartialEq)]
pub struct PaiSettings {
    /// Amplification A_scale of the amplitudes [rad/s per metre];
    /// default [`A_SCALE_PAPER`].
    pub a_scale: f64,
    /// Angle step \[rad\]; default [`PAPER_STEP`]. Each part gets
    /// ⌈span/step⌉ samples.
    pub step: f64,
    /// Origin speeds.
    pub origins: OriginChoice,
    /// r0 of the r_h origins \[m\]; `None`: the clearance δ.
    pub r0_h: Option<f64>,
    /// r0 of the r_l origins \[m\]; `None`: the clearance δ.
    pub r0_l: Option<f64>,
}

impl Default for PaiSettings {
    fn default() -> Self {
        PaiSettings {
            a_scale: A_SCALE_PAPER,
            step: PAPER_STEP,
            origins: OriginChoice::Paper,
            r0_h: None,
            r0_l: None,
        }
    }
}

impl PaiSettings {
    pub(crate) fn validate(&self) -> Result<(), HostError> {
        let bad =
            |option: &'static str, message: String| HostError::InvalidOption { option, message };
        if !(self.a_scale.is_finite() && self.a_scale > 0.0) {
            return Err(bad(
                "A_scale",
                format!("must be > 0 rad/s per metre, got {}", self.a_scale),
            ));
        }
        if !(self.step.is_finite() && self.step > 0.0 && self.step <= PI / 4.0) {
            return Err(bad(
                "angle step",
                format!("must be in (0, pi/4] rad, got {}", self.step),
            ));
        }
        for r0 in [self.r0_h, self.r0_l].into_iter().flatten() {
            if !(r0.is_finite() && r0 > 0.0) {
                return Err(bad("r0", format!("must be > 0 m, got {r0}")));
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn illinois_finds_roots() {
        let r = root_in(|x| x * x - 2.0, 0.0, 2.0, -2.0, 2.0, 1e-14);
        assert!((r - 2f64.sqrt()).abs() < 1e-12);
    }

    #[test]
    fn curve_names_round_trip() {
        for r in CURVES {
            assert_eq!(rotor_of_curve(curve_name(r)), Some(r));
            assert_eq!(CURVES[curve_index(r)], r);
        }
        assert_eq!(rotor_of_curve("hp"), None);
    }
}
