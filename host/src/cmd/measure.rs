//! `dualrub measure --signal FILE.csv [--fs HZ] --omega1 W [--omega2 W2]
//! [--params FILE.toml] [--json]`: the core's `measure` (orbit maxima,
//! every harmonic k1 ω1 + k2 ω2 of the set, rub indicator) on a recorded
//! probe signal.

use std::io::Write;
use std::path::PathBuf;

use crate::cmd::ModelArgs;
use crate::error::HostError;
use crate::measure::{measure_samples, read_signal, MeasureRecord};

/// Fewest samples per channel.
pub const MIN_SAMPLES: usize = 16_384;

/// A shaft speed > 0 in rad/s, rpm or Hz (see [`crate::units::speed_arg`]).
fn positive_speed(s: &str) -> Result<f64, String> {
    let v = crate::units::speed_arg(s)?;
    if v <= 0.0 {
        return Err(format!("must be > 0, got `{s}`"));
    }
    Ok(v)
}

/// Arguments of `dualrub measure`.
#[derive(Debug, Clone, clap::Args)]
pub struct Args {
    /// Probe signal CSV with a header: columns `x_l,y_l,x_h,y_h` in m and
    /// optionally `t` in s (uniform), at least 16384 rows.
    #[arg(long, value_name = "FILE.csv")]
    pub signal: PathBuf,
    /// Sample rate in Hz; default: from the `t` column.
    #[arg(long, value_name = "HZ", value_parser = parse_positive)]
    pub fs: Option<f64>,
    /// LP speed omega1 (> 0) in rad/s, or with a unit (10000rpm, 175Hz).
    #[arg(long, value_name = "SPEED", value_parser = positive_speed)]
    pub omega1: f64,
    /// HP speed omega2 (> 0) in rad/s, or with a unit (10000rpm, 175Hz);
    /// default: lam * omega1 of the rotor.
    #[arg(long, value_name = "SPEED", value_parser = positive_speed)]
    pub omega2: Option<f64>,
    /// The rotor (for lam when --omega2 is not given).
    #[command(flatten)]
    pub model: ModelArgs,
    /// Print one JSON object (keys: r_l, r_h, rub_indicator, components
    /// [{k1, k2, dof, amplitude, phase}], r_bias_l, r_bias_h, samples, fs,
    /// omega1, omega2, t0, min_separation_bins, leakage, noise_gain).
    #[arg(long)]
    pub json: bool,
}

fn parse_positive(s: &str) -> Result<f64, String> {
    let v: f64 = s
        .trim()
        .parse()
        .map_err(|_| format!("expected a number, got `{s}`"))?;
    if !(v.is_finite() && v > 0.0) {
        return Err(format!("must be finite and > 0, got {v}"));
    }
    Ok(v)
}

/// Runs `dualrub measure`.
pub fn run(args: &Args, out: &mut dyn Write) -> Result<(), HostError> {
    let sig = read_signal(&args.signal)?;
    let bad = |option, message: String| HostError::InvalidOption { option, message };
    let n = sig.x.len();
    if n < MIN_SAMPLES {
        return Err(bad(
            "--signal",
            format!(
                "`{}` has {n} samples per channel, at least {MIN_SAMPLES} are needed",
                args.signal.display()
            ),
        ));
    }
    let (fs, t0) = match (&sig.t, args.fs) {
        (None, Some(fs)) => (fs, 0.0),
        (None, None) => {
            return Err(bad(
                "--fs",
                "the signal has no `t` column: give the sample rate with --fs".into(),
            ))
        }
        (Some(t), fs) => {
            let span = t[n - 1] - t[0];
            let from_t = (n - 1) as f64 / span;
            if span.is_nan() || span <= 0.0 {
                return Err(bad("--signal", "the `t` column does not increase".into()));
            }
            let fs = fs.unwrap_or(from_t);
            // Uniform sampling at fs: every t within 1e-3 of a sample period.
            if let Some(k) = (0..n).find(|&k| ((t[k] - t[0]) * fs - k as f64).abs() > 1e-3) {
                return Err(bad(
                    "--signal",
                    format!(
                        "row {} has t = {} s, not t0 + {k}/fs with fs = {fs} Hz (t must be uniform)",
                        k + 2,
                        t[k]
                    ),
                ));
            }
            (fs, t[0])
        }
    };
    let omega2 = match args.omega2 {
        Some(w) => w,
        None => args.model.load()?.lambda() * args.omega1,
    };
    let (s, m) = measure_samples(&sig.x, fs, args.omega1, omega2, t0).map_err(|e| {
        let option = match e {
            dualrub_core::measure::MeasureError::InvalidConfig { name: "fs", .. } => "--fs",
            dualrub_core::measure::MeasureError::InvalidConfig { name: "omega1", .. } => "--omega1",
            dualrub_core::measure::MeasureError::SpeedRatio { .. } => "--omega2",
            _ => "--signal",
        };
        bad(option, e.to_string())
    })?;
    let rec = MeasureRecord::new(&s, &m);
    if args.json {
        let text = serde_json::to_string(&rec).map_err(HostError::Json)?;
        return writeln!(out, "{text}").map_err(HostError::Output);
    }
    let w = |out: &mut dyn Write, s: String| writeln!(out, "{s}").map_err(HostError::Output);
    w(
        out,
        format!(
            "measure `{}`: {n} samples at fs = {fs} Hz, omega1 = {} rad/s, omega2 = {omega2} rad/s",
            args.signal.display(),
            args.omega1
        ),
    )?;
    w(
        out,
        format!(
            "  r_l = {:.6e} m (sampling bias <= {:.1e} m)",
            rec.r_l, rec.r_bias_l
        ),
    )?;
    w(
        out,
        format!(
            "  r_h = {:.6e} m (sampling bias <= {:.1e} m)",
            rec.r_h, rec.r_bias_h
        ),
    )?;
    w(
        out,
        format!(
            "  rub indicator = {:.4e} (threshold 3e-7, see README); closest tones {:.1} bins apart, leakage <= {:.1e}",
            rec.rub_indicator, rec.min_separation_bins, rec.leakage
        ),
    )?;
    let mut comps: Vec<_> = rec
        .components
        .iter()
        .filter(|c| c.dof.ends_with("_h") && (c.k1, c.k2) != (0, 0))
        .collect();
    comps.sort_by(|a, b| b.amplitude.total_cmp(&a.amplitude));
    w(
        out,
        "  largest HP components (k1, k2, dof, amplitude m, phase rad):".into(),
    )?;
    for c in comps.iter().take(8) {
        w(
            out,
            format!(
                "    ({:>2}, {:>2}) {}  {:.4e}  {:+.4}",
                c.k1, c.k2, c.dof, c.amplitude, c.phase
            ),
        )?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use crate::cmd::run_cli;
    use crate::measure::{hb_coefficients, signal_csv, synthesize, MeasureRecord};
    use dualrub_core::RotorModel;

    #[test]
    fn json_of_a_synthesised_hb_signal() {
        let model = RotorModel::reference();
        let c = hb_coefficients(&model, 1065.0).unwrap();
        let (fs, n) = (10_000.0, 16_384);
        let x = synthesize(&c, 1065.0, 1278.0, fs, n, 0.5);
        let t: Vec<f64> = (0..n).map(|k| 0.5 + k as f64 / fs).collect();
        let dir = std::env::temp_dir().join(format!("dualrub-measure-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("sig.csv");
        std::fs::write(&path, signal_csv(&t, &x)).unwrap();
        let p = path.to_str().unwrap();
        let (r, out) = run_cli(&[
            "dualrub", "measure", "--signal", p, "--omega1", "1065", "--json",
        ]);
        r.unwrap();
        let rec: MeasureRecord = serde_json::from_str(out.trim()).unwrap();
        assert_eq!(rec.components.len(), 31 * 4);
        assert!((rec.fs - fs).abs() < 1e-6 && rec.t0 == 0.5 && rec.samples == n as u32);
        // (1, 0) on x_h: the HB coefficient (a, b) = A (cos φ, −sin φ).
        let c10 = rec
            .components
            .iter()
            .find(|c| (c.k1, c.k2) == (1, 0) && c.dof == "x_h")
            .unwrap();
        let (a, b) = (c[2][1], c[2][2]);
        assert!((c10.amplitude - a.hypot(b)).abs() < 1e-9 * a.hypot(b));
        assert!((c10.phase - (-b).atan2(a)).abs() < 1e-8);
        assert!(rec.rub_indicator > 1e-3);
        let v: serde_json::Value = serde_json::from_str(out.trim()).unwrap();
        for k in ["r_l", "r_h", "rub_indicator", "components"] {
            assert!(v.get(k).is_some(), "{k}");
        }
        // Too short, no fs, bad omega2: errors naming the option.
        std::fs::write(&path, signal_csv(&t[..1000], &x[..1000])).unwrap();
        let (r, _) = run_cli(&["dualrub", "measure", "--signal", p, "--omega1", "1065"]);
        assert!(r.unwrap_err().to_string().contains("16384"));
        let nt = "x_l,y_l,x_h,y_h\n".to_string() + &"0,0,0,0\n".repeat(16_384);
        std::fs::write(&path, nt).unwrap();
        let (r, _) = run_cli(&["dualrub", "measure", "--signal", p, "--omega1", "1065"]);
        assert!(r.unwrap_err().to_string().contains("--fs"));
        let (r, _) = run_cli(&[
            "dualrub", "measure", "--signal", p, "--omega1", "1065", "--fs", "1e4", "--omega2",
            "1065",
        ]);
        assert!(r.unwrap_err().to_string().contains("--omega2"));
        std::fs::remove_dir_all(&dir).ok();
    }
}
