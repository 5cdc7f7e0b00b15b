//! `measure` against the harmonic balance: on a simulated time history it
//! recovers the HB coefficients of `solve`; the rub indicator separates
//! rubbing from healthy at every point of both rub bands of the reference
//! rotor, without and with 1 % measurement noise.

use dualrub::continuation::{sweep, Silent, SweepSettings};
use dualrub::measure::{
    coefficients_from_condensed, hb_coefficients, linear_coefficients, measure_samples,
    measured_coefficients, synthesize, ProbeCoefficients,
};
use dualrub::simulate::record::record;
use dualrub::simulate::SimulateOptions;
use dualrub_core::measure::CHANNEL_NAMES;
use dualrub_core::RotorModel;

/// max_j |c_j − ĉ_j| / max_j |c_j| over the harmonics of one channel
/// (complex a − i b; the constant term as a real number).
fn channel_error(hb: &[f64], m: &[f64]) -> f64 {
    let nx = hb.len();
    let mut err = (hb[0] - m[0]).abs();
    let mut top = hb[0].abs();
    for j in 1..=(nx - 1) / 2 {
        let (a, b) = (hb[2 * j - 1], hb[2 * j]);
        let (ma, mb) = (m[2 * j - 1], m[2 * j]);
        err = err.max((a - ma).hypot(b - mb));
        top = top.max(a.hypot(b));
    }
    err / top
}

#[test]
fn measure_on_simulation_recovers_hb_coefficients_at_three_contact_speeds() {
    let model = RotorModel::reference();
    let delta = model.params().delta;
    let fs = 40_000.0;
    for omega1 in [885.0, 1065.0, 1100.0] {
        let hb = hb_coefficients(&model, omega1).unwrap();
        let rec = record(&model, omega1, &SimulateOptions::default(), fs).unwrap();
        assert!(rec.x.len() >= 16_384, "{}", rec.x.len());
        let (s, m) = measure_samples(&rec.x, fs, rec.omega1, rec.omega2, rec.t[0]).unwrap();
        let c = measured_coefficients(&m);
        assert!(s.r_h > delta, "{omega1}: not in contact, r_h = {}", s.r_h);
        let mut worst = 0.0f64;
        for ch in 0..4 {
            let e = channel_error(&hb[ch], &c[ch]);
            worst = worst.max(e);
            // The HB-vs-simulation difference measured in
            // tests/simulate_validation.rs is ≤ 1 % (amplitudes); the
            // coefficients agree to the same 1 %.
            assert!(e <= 0.01, "{omega1} rad/s {}: {e:.3e}", CHANNEL_NAMES[ch]);
        }
        let ind_hb = indicator(&hb);
        eprintln!(
            "omega1 {omega1}: {} samples, worst coefficient error {worst:.2e} (of the largest), r_h {:.5e}, rub indicator measured {:.4e} / HB {:.4e}",
            rec.x.len(),
            s.r_h,
            s.rub_indicator,
            ind_hb
        );
        // The indicator of the simulation matches the HB one to 10 % (it is a
        // ratio of the small combination tones, each within 1 % of the
        // largest coefficient).
        assert!((s.rub_indicator / ind_hb - 1.0).abs() < 0.1);
    }
}

mod common;
use common::hb_rub_indicator as indicator;

/// Deterministic xorshift64* normal deviates.
struct Rng(u64);
impl Rng {
    fn normal(&mut self) -> f64 {
        let mut u = || {
            self.0 ^= self.0 >> 12;
            self.0 ^= self.0 << 25;
            self.0 ^= self.0 >> 27;
            ((self.0.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11) as f64 + 0.5) / (1u64 << 53) as f64
        };
        let (u1, u2) = (u(), u());
        (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
    }
}

/// Documented threshold of the rub indicator (README, `measure`).
const THRESHOLD: f64 = 3e-7;

/// Documented detection limit (README, `measure`): the indicator vanishes
/// at grazing (it grows like the penetration (r_h − δ)/δ to the power
/// ≈ 3.6), so rub is guaranteed to be flagged from this penetration on.
/// The sweep locates the band edges exactly and inserts them, so points
/// closer to grazing than this exist on the path.
const PENETRATION_MIN: f64 = 0.01;

#[test]
fn rub_indicator_separates_rub_from_healthy_in_both_rub_bands() {
    let model = RotorModel::reference();
    let branch = sweep(&model, &SweepSettings::paper(), &mut Silent);
    assert_eq!(branch.rub_bands.len(), 2);
    // 1 % noise needs the longer window at the grazing ends of the bands.
    let fs = 10_000.0;
    let mut rng = Rng(0x1234_5678_9ABC_DEF1);
    let (mut min_rub, mut max_healthy) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    let mut min_at = [(0.0, 0.0); 2];
    let (mut count, mut grazing) = (0, 0);
    for (bi, band) in branch.rub_bands.iter().enumerate() {
        for p in &branch.points[band.first_point..=band.last_point] {
            if !p.in_contact {
                continue;
            }
            let penetration = p.r_h / model.params().delta - 1.0;
            let detectable = penetration >= PENETRATION_MIN;
            if detectable {
                count += 1;
            } else {
                grazing += 1;
            }
            let rub = coefficients_from_condensed(&model, p.omega1, &p.u).unwrap();
            let healthy = linear_coefficients(&model, p.omega1).unwrap();
            for (noisy, n) in [(false, 0usize), (true, 1)] {
                let len = if noisy { 65_536 } else { 16_384 };
                let mut run = |c: &ProbeCoefficients| {
                    let mut x = synthesize(c, p.omega1, p.omega2, fs, len, 0.0);
                    if noisy {
                        // 1 % of each rotor's orbit maximum, white, per channel.
                        let r = [p.r_l, p.r_l, p.r_h, p.r_h];
                        for s in x.iter_mut() {
                            for ch in 0..4 {
                                s[ch] += 0.01 * r[ch] * rng.normal();
                            }
                        }
                    }
                    measure_samples(&x, fs, p.omega1, p.omega2, 0.0)
                        .unwrap()
                        .0
                        .rub_indicator
                };
                let (ir, ih) = (run(&rub), run(&healthy));
                // Healthy is never flagged, at any penetration.
                assert!(
                    ih < THRESHOLD,
                    "band {bi} omega1 {} (noise {noisy}): healthy {ih:e}",
                    p.omega1
                );
                if !detectable {
                    continue;
                }
                if ir < min_rub[n] {
                    min_at[n] = (p.omega1, p.r_h);
                }
                min_rub[n] = min_rub[n].min(ir);
                max_healthy[n] = max_healthy[n].max(ih);
                eprintln!(
                    "band {bi} omega1 {:.3} penetration {:.4} noise {noisy}: rub {ir:.3e} healthy {ih:.3e}",
                    p.omega1,
                    p.r_h / model.params().delta - 1.0
                );
                // Threshold 3e-7 (README): rub above it from 1 % penetration
                // on; the largest healthy value with 1 % noise is 9.9e-8
                // (noise-free 5e-26).
                assert!(
                    ir > THRESHOLD,
                    "band {bi} omega1 {} (r_h {:e}, noise {noisy}): rub {ir:e}, healthy {ih:e}",
                    p.omega1,
                    p.r_h
                );
            }
        }
    }
    eprintln!(
        "{count} contact points of both bands with penetration >= {PENETRATION_MIN} ({grazing} closer to grazing): min rub indicator {:.3e} at {:?} (noise-free) / {:.3e} at {:?} (1 % noise); max healthy {:.3e} / {:.3e}; threshold {THRESHOLD:e}",
        min_rub[0], min_at[0], min_rub[1], min_at[1], max_healthy[0], max_healthy[1]
    );
    assert!(count >= 20);
    // Margins of the threshold at the hardest points (factor ≥ 2 each side).
    assert!(min_rub[0].min(min_rub[1]) > 2.0 * THRESHOLD);
    assert!(max_healthy[0].max(max_healthy[1]) < 0.5 * THRESHOLD);
}
