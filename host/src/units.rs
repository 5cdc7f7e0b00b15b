//! Units at the command line: every speed flag reads rad/s, rpm or Hz
//! ([`parse_speed`]); text output gives amplitudes in µm as well as m
//! ([`micrometres`]); likely unit mistakes get a warning on stderr
//! ([`speed_warning`]; parameter files get theirs from
//! `params_file::plausibility_warnings`).
//!
//! Internally everything stays SI (rad/s, m): the conversion happens once,
//! where the text is read.
//!
//! ```
//! use dualrub::units::{parse_speed, SpeedUnit};
//! let (w, unit) = parse_speed("10000rpm").unwrap();
//! assert!((w - 1047.1975511965977).abs() < 1e-9);
//! assert_eq!(unit, Some(SpeedUnit::Rpm));
//! assert_eq!(parse_speed("1100").unwrap(), (1100.0, None));
//! assert_eq!(parse_speed("50 Hz").unwrap().0, 100.0 * std::f64::consts::PI);
//! ```

use std::f64::consts::PI;

use dualrub_core::OMEGA_MAX;

/// rad/s per rpm (2π/60).
pub const RAD_PER_S_PER_RPM: f64 = 2.0 * PI / 60.0;
/// rad/s per Hz (2π).
pub const RAD_PER_S_PER_HZ: f64 = 2.0 * PI;

/// A bare speed (no unit written) above this many rad/s is probably meant
/// in rpm, and gets a warning: 5000 rad/s is 47 746 rpm, above the shaft
/// speeds of aero-engine rotors; the reference rotor's second critical
/// speeds are at 2787 and 3349 rad/s.
pub const SUSPICIOUS_RAD_PER_S: f64 = 5000.0;

/// The unit a speed was written in.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum SpeedUnit {
    /// rad/s (also the meaning of a bare number).
    RadPerS,
    /// Revolutions per minute.
    Rpm,
    /// Revolutions per second.
    Hz,
}

impl SpeedUnit {
    /// rad/s per unit.
    pub fn factor(self) -> f64 {
        match self {
            SpeedUnit::RadPerS => 1.0,
            SpeedUnit::Rpm => RAD_PER_S_PER_RPM,
            SpeedUnit::Hz => RAD_PER_S_PER_HZ,
        }
    }

    /// The unit's symbol.
    pub fn symbol(self) -> &'static str {
        match self {
            SpeedUnit::RadPerS => "rad/s",
            SpeedUnit::Rpm => "rpm",
            SpeedUnit::Hz => "Hz",
        }
    }

    /// The unit of a suffix (case-insensitive: `rad/s`, `rads`, `rpm`,
    /// `r/min`, `hz`); `None` for anything else.
    pub fn from_suffix(s: &str) -> Option<Self> {
        match s.trim().to_ascii_lowercase().as_str() {
            "rad/s" | "rads" | "rad/sec" => Some(SpeedUnit::RadPerS),
            "rpm" | "r/min" | "1/min" => Some(SpeedUnit::Rpm),
            "hz" | "1/s" => Some(SpeedUnit::Hz),
            _ => None,
        }
    }
}

/// Parses a speed: a number with an optional unit suffix (`1100`,
/// `1100rad/s`, `10000rpm`, `10000 rpm`, `175Hz`), returned in rad/s with
/// the unit written (`None` for a bare number, which means rad/s). Only
/// the syntax is checked here; the range is the caller's.
pub fn parse_speed(s: &str) -> Result<(f64, Option<SpeedUnit>), String> {
    let Some((value, rest)) = split_number(s) else {
        return Err(format!(
            "expected a speed such as 1100, 1100rad/s, 10000rpm or 175Hz, got `{s}`"
        ));
    };
    if rest.is_empty() {
        return Ok((value, None));
    }
    match SpeedUnit::from_suffix(rest) {
        Some(unit) => Ok((value * unit.factor(), Some(unit))),
        None => Err(format!(
            "unknown speed unit `{rest}` in `{s}` (use rad/s, rpm or Hz)"
        )),
    }
}

/// Splits `s` into its number (the longest prefix that parses as f64) and
/// the trimmed rest (the unit); `None` when no prefix is a number.
fn split_number(s: &str) -> Option<(f64, &str)> {
    let t = s.trim();
    t.char_indices()
        .map(|(i, _)| i)
        .chain(std::iter::once(t.len()))
        .filter(|&i| i > 0)
        .rev()
        .find_map(|i| {
            let v: f64 = t[..i].trim_end().parse().ok()?;
            Some((v, t[i..].trim()))
        })
}

/// The warning for a bare speed that is probably meant in rpm (see
/// [`SUSPICIOUS_RAD_PER_S`]); `None` when a unit was written or the value
/// is plausible.
pub fn speed_warning(text: &str, omega: f64, unit: Option<SpeedUnit>) -> Option<String> {
    if unit.is_some() || !omega.is_finite() || omega.abs() <= SUSPICIOUS_RAD_PER_S {
        return None;
    }
    Some(format!(
        "warning: speed `{}` is read as {omega} rad/s = {:.0} rpm, an implausibly high shaft speed; \
         if you meant rpm write `{}rpm`",
        text.trim(),
        omega / RAD_PER_S_PER_RPM,
        text.trim()
    ))
}

/// clap value parser for speed flags: [`parse_speed`], and the
/// [`speed_warning`] (if any) printed on stderr. Returns rad/s.
pub fn speed_arg(s: &str) -> Result<f64, String> {
    let (omega, unit) = parse_speed(s)?;
    if !omega.is_finite() {
        return Err(format!("the speed must be finite, got `{s}`"));
    }
    if let Some(w) = speed_warning(s, omega, unit) {
        eprintln!("{w}");
    }
    Ok(omega)
}

/// clap value parser for amplitudes: a number in m, or with a unit
/// (`290um`, `290µm`, `0.29mm`, `2.9e-4m`). Returns metres (finite).
pub fn length_arg(s: &str) -> Result<f64, String> {
    let (v, unit) = split_number(s).ok_or_else(|| {
        format!("expected an amplitude such as 2.9e-4, 290um or 0.29mm, got `{s}`")
    })?;
    let factor = match unit {
        "" | "m" => 1.0,
        "mm" => 1e-3,
        "um" | "µm" | "μm" => 1e-6,
        other => {
            return Err(format!(
                "unknown length unit `{other}` in `{s}` (use m, mm or um)"
            ))
        }
    };
    let m = v * factor;
    if !m.is_finite() {
        return Err(format!("the amplitude must be finite, got `{s}`"));
    }
    Ok(m)
}

/// An amplitude in metres as micrometres for text output, e.g.
/// `297.53 µm` (two decimals: 10 nm, far below the solver's and any
/// probe's resolution at these amplitudes).
pub fn micrometres(m: f64) -> String {
    format!("{:.2} µm", m * 1e6)
}

/// A speed in rad/s with its rpm value, e.g. `1100 rad/s (10504 rpm)`.
pub fn speed_with_rpm(omega: f64) -> String {
    format!("{omega} rad/s ({:.0} rpm)", omega / RAD_PER_S_PER_RPM)
}

/// A duration for people: `0.42 s`, `12.3 s`, `4 min 05 s`, `2 h 03 min`.
pub fn duration(seconds: f64) -> String {
    if !seconds.is_finite() || seconds < 0.0 {
        return "unknown".into();
    }
    if seconds < 10.0 {
        return format!("{seconds:.2} s");
    }
    if seconds < 60.0 {
        return format!("{seconds:.1} s");
    }
    let s = seconds.round() as u64;
    if s < 3600 {
        return format!("{} min {:02} s", s / 60, s % 60);
    }
    let m = (seconds / 60.0).round() as u64;
    format!("{} h {:02} min", m / 60, m % 60)
}

/// Parses an LP speed ω1 (rad/s, or with a unit: `10000rpm`, `175Hz`, see
/// [`parse_speed`]): finite and in `[0, OMEGA_MAX]` rad/s.
/// (clap value parser; the message is shown after clap's
/// "invalid value '…' for '--omega …'").
pub fn parse_omega(s: &str) -> Result<f64, String> {
    let omega = speed_arg(s).map_err(|e| format!("omega: {e}"))?;
    if !(omega.is_finite() && (0.0..=OMEGA_MAX).contains(&omega)) {
        return Err(format!(
            "omega must be finite and in [0, {OMEGA_MAX}] rad/s, got {omega}"
        ));
    }
    Ok(omega)
}

/// Parses `5%` or `0.05` into 0.05; must be in (0, 1).
pub fn parse_fraction(s: &str) -> Result<f64, String> {
    let t = s.trim();
    let (num, scale) = match t.strip_suffix('%') {
        Some(n) => (n.trim(), 0.01),
        None => (t, 1.0),
    };
    let v: f64 = num
        .parse()
        .map_err(|_| format!("expected a fraction like `5%` or `0.05`, got `{s}`"))?;
    let v = v * scale;
    if !(v.is_finite() && v > 0.0 && v < 1.0) {
        return Err(format!("must be in (0, 100%), got `{s}`"));
    }
    Ok(v)
}

/// Parses a finite number.
pub fn parse_finite(s: &str) -> Result<f64, String> {
    let v: f64 = s
        .trim()
        .parse()
        .map_err(|_| format!("expected a number, got `{s}`"))?;
    if !v.is_finite() {
        return Err(format!("must be finite, got `{s}`"));
    }
    Ok(v)
}

/// Parses an amplitude: finite and ≥ 0 \[m\].
pub fn parse_amplitude(s: &str) -> Result<f64, String> {
    let v = length_arg(s)?;
    if v < 0.0 {
        return Err(format!("an amplitude must be >= 0 m, got `{s}`"));
    }
    Ok(v)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn omega_parser() {
        assert_eq!(parse_omega("1100"), Ok(1100.0));
        assert_eq!(parse_omega("0"), Ok(0.0));
        assert_eq!(parse_omega("1e5"), Ok(OMEGA_MAX));
        // Units: 10000 rpm = 10000·2π/60 rad/s, 175 Hz = 175·2π rad/s.
        let rpm = parse_omega("10000rpm").unwrap();
        assert!((rpm - 10000.0 * std::f64::consts::PI / 30.0).abs() < 1e-12);
        let hz = parse_omega("175Hz").unwrap();
        assert!((hz - 350.0 * std::f64::consts::PI).abs() < 1e-12);
        // 1e5 rad/s is the limit in any unit: 1e6 rpm = 104720 rad/s.
        assert!(parse_omega("1e6rpm").unwrap_err().contains("omega"));
        for bad in ["-1", "nan", "NaN", "inf", "1e6", "fast", "", "1100 m/s"] {
            let e = parse_omega(bad).unwrap_err();
            assert!(e.contains("omega"), "{bad}: {e}");
        }
    }

    #[test]
    fn speeds_in_every_unit() {
        // Independent conversions: 1 rpm = 2π/60 rad/s, 1 Hz = 2π rad/s.
        let exact = |v: f64, f: f64| v * f;
        let cases = [
            ("1100", 1100.0, None),
            ("1100rad/s", 1100.0, Some(SpeedUnit::RadPerS)),
            (" 1100 rad/s ", 1100.0, Some(SpeedUnit::RadPerS)),
            ("10000rpm", exact(10000.0, PI / 30.0), Some(SpeedUnit::Rpm)),
            ("10000 RPM", exact(10000.0, PI / 30.0), Some(SpeedUnit::Rpm)),
            ("1.05e4rpm", exact(10500.0, PI / 30.0), Some(SpeedUnit::Rpm)),
            ("175Hz", exact(175.0, 2.0 * PI), Some(SpeedUnit::Hz)),
            ("175 hz", exact(175.0, 2.0 * PI), Some(SpeedUnit::Hz)),
            ("0rpm", 0.0, Some(SpeedUnit::Rpm)),
            ("-5", -5.0, None),
        ];
        for (text, want, unit) in cases {
            let (got, u) = parse_speed(text).unwrap();
            // One multiplication: within one rounding of the exact product.
            assert!((got - want).abs() <= 1e-15 * want.abs(), "{text}: {got}");
            assert_eq!(u, unit, "{text}");
        }
        // 10 000 rpm is the classic 1047.2 rad/s.
        assert!((parse_speed("10000rpm").unwrap().0 - 1_047.197_551_196_597_7).abs() < 1e-9);
    }

    #[test]
    fn bad_speeds_say_what_is_accepted() {
        for bad in ["", "fast", "rpm", "1100 rad", "1100 m/s", "10000rpmm"] {
            let e = parse_speed(bad).unwrap_err();
            assert!(
                e.contains("rpm") && (e.contains("rad/s") || e.contains("speed")),
                "{bad}: {e}"
            );
        }
        assert!(speed_arg("infrpm").is_err());
        assert!(speed_arg("nan").is_err());
    }

    #[test]
    fn implausible_bare_speeds_warn() {
        let w = speed_warning("10000", 10000.0, None).unwrap();
        assert!(w.contains("10000rpm") && w.contains("95493 rpm"), "{w}");
        // A unit written means the user knows: no warning.
        assert!(speed_warning("10000rad/s", 10000.0, Some(SpeedUnit::RadPerS)).is_none());
        assert!(speed_warning("1500", 1500.0, None).is_none());
        assert!(speed_warning("5000", 5000.0, None).is_none());
    }

    #[test]
    fn lengths_in_every_unit() {
        assert_eq!(length_arg("2.9e-4").unwrap(), 2.9e-4);
        assert_eq!(length_arg("2.9e-4m").unwrap(), 2.9e-4);
        // One multiplication: within one rounding of the exact value.
        for (t, want) in [("290um", 2.9e-4), ("290 µm", 2.9e-4), ("0.29mm", 2.9e-4)] {
            let got = length_arg(t).unwrap();
            assert!((got - want).abs() <= 1e-16 * want, "{t}: {got}");
        }
        for bad in ["", "big", "290 in", "infmm", "nan"] {
            assert!(length_arg(bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn durations() {
        assert_eq!(duration(0.421), "0.42 s");
        assert_eq!(duration(12.34), "12.3 s");
        assert_eq!(duration(245.0), "4 min 05 s");
        assert_eq!(duration(7380.0), "2 h 03 min");
        assert_eq!(duration(f64::NAN), "unknown");
    }

    #[test]
    fn micrometre_text() {
        assert_eq!(micrometres(2.9753e-4), "297.53 µm");
        assert_eq!(micrometres(0.0), "0.00 µm");
        assert_eq!(speed_with_rpm(1100.0), "1100 rad/s (10504 rpm)");
    }
}
