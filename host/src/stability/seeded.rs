//! The Hill verdict of a steady state with its families started from a
//! nearby steady state's tracker (the same segment of the nominal's path,
//! for a UQ sample) instead of the contact homotopy.

use dualrub_core::RotorModel;
use num_complex::Complex64 as C64;

use super::{operator_at, Family, Tracker, STEP_WINDOW};
use crate::error::HostError;

/// [`is_stable`](super::is_stable) with the families started from `seed`, the tracker of a
/// nearby steady state (the same segment of the nominal's path, for a UQ
/// sample): the families are followed to this point ([`Tracker::follow`])
/// instead of through the contact homotopy from the linear eigenvalues. The
/// start is accepted only if every family converges, none moves by more
/// than the homotopy's own step window (0.05 ω1) and no two merge;
/// otherwise the homotopy decides as in [`is_stable`](super::is_stable).
pub fn is_stable_from(
    model: &RotorModel,
    omega1: f64,
    u: &[f64],
    seed: Option<&Tracker>,
) -> Result<SeededVerdict, HostError> {
    let op = operator_at(model, omega1, u)?;
    if op.kernel_norm() > 0.0 && op.det_sign(0.0, 1.0).is_some_and(|(sign, _)| sign < 0.0) {
        return Ok(SeededVerdict {
            stable: false,
            tracker: None,
            seeded: false,
        });
    }
    let followed = seed.filter(|t| !t.families.is_empty()).and_then(|t| {
        let mut t = t.clone();
        t.drop_duplicates(op.omega1().max(1.0));
        let before: Vec<C64> = t.families.iter().map(|f| f.s).collect();
        let window = STEP_WINDOW * op.omega1().max(1.0);
        let near = |t: &Tracker| {
            t.families
                .iter()
                .zip(&before)
                .all(|(f, s)| (f.s - s).norm() <= window)
        };
        (t.follow_by(&op, true) && near(&t)).then_some(t)
    });
    let seeded = followed.is_some();
    let mut t = match followed {
        Some(t) => t,
        None => Tracker::homotopy(model, &op)?,
    };
    let stable = t.stability(&op).stable;
    Ok(SeededVerdict {
        stable,
        tracker: Some(t),
        seeded,
    })
}

/// What [`is_stable_from`] decided.
#[derive(Debug, Clone)]
pub struct SeededVerdict {
    /// The verdict.
    pub stable: bool,
    /// The tracker it came from (`None` at a saddle, decided by det T(0) < 0
    /// alone): the seed for the next sample.
    pub tracker: Option<Tracker>,
    /// Whether the families were followed from the seed (`false`: the
    /// contact homotopy, or the saddle test).
    pub seeded: bool,
}

impl Tracker {
    /// Keeps one of every group of complex families on one exponent (or on
    /// conjugates), the merge test of [`Tracker::follow`]: the contact
    /// homotopy can end with two families on one exponent (the nominal's
    /// first peak, e1 ± 10 %: −57.90 ± 35.81i twice), and a copy carries
    /// nothing the verdict needs, but following both would fail the merge
    /// test at once.
    fn drop_duplicates(&mut self, w: f64) {
        let mut kept: Vec<Family> = Vec::with_capacity(self.families.len());
        for f in self.families.drain(..) {
            let real = |s: C64| s.im.abs() <= 1e-6 * w;
            let dup = kept.iter().any(|k| {
                !(real(k.s) && real(f.s))
                    && ((k.s - f.s).norm() <= 1e-6 * w || (k.s - f.s.conj()).norm() <= 1e-6 * w)
            });
            if !dup {
                kept.push(f);
            }
        }
        self.families = kept;
    }
}
