//! The healthy band clipped at the clearance δ.
//!
//! The healthy (no-rub) band of the HP rotor comes from responses computed
//! without contact, so near the critical speeds it admits amplitudes above
//! the clearance (e.g. r_h = 0.40 mm at 1065 rad/s with δ = 0.28 mm). A real
//! HP rotor whose orbit exceeds δ touches the casing: such a point is never
//! "healthy". [`clip_healthy`] turns the verdict against the healthy band
//! into the verdict against the band ∩ {r ≤ δ} (for [`Rotor::Hp`], the rotor
//! that carries the rub; the LP verdict is returned unchanged), and
//! [`assess_with_clearance`] combines it with the rub verdict as
//! [`assess`] does.

use super::{assess, Condition, Rotor, Verdict};

/// The verdict of `amplitude` against the healthy band clipped at `delta`
/// (amplitudes above `delta` removed from the band), from the verdict
/// `healthy` against the unclipped band. HP only; `delta` must be finite
/// and positive (else [`Verdict::InvalidInput`]). Margins of `Above` are
/// measured to the clipped band's top, min(band top, δ).
pub fn clip_healthy(healthy: Verdict, rotor: Rotor, amplitude: f64, delta: f64) -> Verdict {
    if rotor != Rotor::Hp {
        return healthy;
    }
    if !(delta.is_finite() && delta > 0.0) {
        return Verdict::InvalidInput;
    }
    let r = amplitude;
    match healthy {
        Verdict::Inside if r > delta => Verdict::Above { margin: r - delta },
        Verdict::Above { margin } => Verdict::Above {
            margin: margin.max(r - delta),
        },
        // Nothing admissible below r; the part above r is above δ too.
        Verdict::Below { margin } if r + margin > delta => Verdict::OutOfRange,
        // The branch above r is clipped: the nearest admissible amplitude
        // left is below r, at min(r − above, δ).
        Verdict::Between { above, below } if r + below > delta => Verdict::Above {
            margin: above.max(r - delta),
        },
        v => v,
    }
}

/// [`assess`] with the healthy band clipped at `delta` ([`clip_healthy`]).
pub fn assess_with_clearance(
    rub: Verdict,
    healthy: Verdict,
    rotor: Rotor,
    amplitude: f64,
    delta: f64,
) -> Condition {
    assess(rub, clip_healthy(healthy, rotor, amplitude, delta))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn clipping_cases() {
        let d = 2.8e-4;
        let hp = Rotor::Hp;
        assert_eq!(
            clip_healthy(Verdict::Inside, hp, 2.0e-4, d),
            Verdict::Inside
        );
        assert_eq!(
            clip_healthy(Verdict::Inside, hp, 4.0e-4, d),
            Verdict::Above { margin: 4.0e-4 - d }
        );
        assert_eq!(
            clip_healthy(Verdict::Inside, Rotor::Lp, 4.0e-4, d),
            Verdict::Inside
        );
        assert_eq!(
            clip_healthy(Verdict::Below { margin: 1e-5 }, hp, 2.75e-4, d),
            Verdict::OutOfRange
        );
        assert_eq!(
            clip_healthy(Verdict::Below { margin: 1e-6 }, hp, 2.0e-4, d),
            Verdict::Below { margin: 1e-6 }
        );
        assert_eq!(
            clip_healthy(
                Verdict::Between {
                    above: 1e-5,
                    below: 2e-5
                },
                hp,
                3e-4,
                d
            ),
            Verdict::Above {
                margin: (3e-4 - d).max(1e-5)
            }
        );
        assert_eq!(
            clip_healthy(Verdict::Inside, hp, 3e-4, f64::NAN),
            Verdict::InvalidInput
        );
        assert_eq!(
            assess_with_clearance(Verdict::OutOfRange, Verdict::Inside, hp, 4.0e-4, d),
            Condition::Anomalous
        );
        assert_eq!(
            assess_with_clearance(Verdict::Inside, Verdict::Inside, hp, 3.0e-4, d),
            Condition::Rub
        );
    }
}
