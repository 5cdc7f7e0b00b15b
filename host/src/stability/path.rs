//! Stability of every point of a continuation path: the Hill exponents
//! followed from point to point within a contact stretch
//! ([`super::Tracker`]), the linear eigenvalues elsewhere.

use dualrub_core::RotorModel;
use rayon::prelude::*;

use super::hill::HillOperator;
use super::{linear_stability, operator_at, Stability, Tracker};
use crate::error::HostError;

/// Stability of every path point (in order): linear points from the linear
/// eigenvalues; contact points by following the Hill exponents from point
/// to point within a contact stretch, re-seeded by the contact homotopy at
/// the start of a stretch or whenever a family is lost.
pub fn assess_path(
    model: &RotorModel,
    points: &[crate::continuation::BranchPoint],
) -> Result<Vec<Stability>, HostError> {
    Ok(assess_path_tracked(model, points)?.0)
}

/// [`assess_path`], also returning the followed families at each contact
/// point (to continue from them, e.g. in [`super::changes::locate_changes`]).
pub fn assess_path_tracked(
    model: &RotorModel,
    points: &[crate::continuation::BranchPoint],
) -> Result<(Vec<Stability>, Vec<Option<Tracker>>), HostError> {
    let contact = |p: &crate::continuation::BranchPoint| p.in_contact && p.contact_points > 0;
    // Runs of consecutive contact (or linear) points: the families are
    // re-seeded at the start of every contact run, so the runs are
    // independent and are assessed in parallel (rayon); within a run the
    // Hill operators are built in parallel, then the families followed in
    // path order. The verdicts do not depend on the thread count.
    let mut runs: Vec<std::ops::Range<usize>> = Vec::new();
    for (i, p) in points.iter().enumerate() {
        match runs.last_mut() {
            Some(r) if contact(&points[r.start]) == contact(p) => r.end = i + 1,
            _ => runs.push(i..i + 1),
        }
    }
    type Assessed = Vec<(Stability, Option<Tracker>)>;
    let assessed: Vec<Result<Assessed, HostError>> = runs
        .into_par_iter()
        .map(|r| {
            let run = &points[r];
            if !contact(&run[0]) {
                return run
                    .par_iter()
                    .map(|p| Ok((linear_stability(model, p.omega1)?, None)))
                    .collect::<Vec<_>>()
                    .into_iter()
                    .collect();
            }
            let ops: Vec<Result<HillOperator, HostError>> = run
                .par_iter()
                .map(|p| operator_at(model, p.omega1, &p.u))
                .collect();
            let mut tracker: Option<Tracker> = None;
            let mut out = Vec::with_capacity(run.len());
            for op in ops {
                let op = op?;
                let followed = match tracker.as_mut() {
                    Some(t) => t.follow(&op),
                    None => false,
                };
                if !followed {
                    tracker = Some(Tracker::homotopy(model, &op)?);
                }
                let t = tracker.as_mut().expect("set above");
                out.push((t.stability(&op), Some(t.clone())));
            }
            Ok(out)
        })
        .collect();
    let mut out = Vec::with_capacity(points.len());
    let mut kept = Vec::with_capacity(points.len());
    for run in assessed {
        for (s, t) in run? {
            out.push(s);
            kept.push(t);
        }
    }
    Ok((out, kept))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::continuation::{sweep, Branch, Silent, SweepSettings};
    use std::sync::OnceLock;

    /// The reference rotor 1000–1120 rad/s: the second rub band with both
    /// folds (≈ 20 contact points), shared by the tests below.
    fn band() -> &'static (Branch, Vec<Stability>, Vec<Option<Tracker>>) {
        static B: OnceLock<(Branch, Vec<Stability>, Vec<Option<Tracker>>)> = OnceLock::new();
        B.get_or_init(|| {
            let model = RotorModel::reference();
            let b = sweep(
                &model,
                &SweepSettings::new(1000.0, 1120.0).unwrap(),
                &mut Silent,
            );
            assert!(b.termination.is_success());
            let (st, kept) = assess_path_tracked(&model, &b.points).unwrap();
            (b, st, kept)
        })
    }

    /// The verdicts, every exponent and the located changes are the same,
    /// bit for bit, on one rayon thread as on several (the families, the
    /// contact runs and the changes run in parallel, each computed alone).
    #[test]
    fn verdicts_do_not_depend_on_the_thread_count() {
        let model = RotorModel::reference();
        let (b, st, kept) = band();
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(1)
            .build()
            .unwrap();
        let (st1, kept1) = pool.install(|| assess_path_tracked(&model, &b.points).unwrap());
        assert!(st1.len() == st.len() && st.iter().filter(|s| !s.stable).count() >= 2);
        for (a, c) in st.iter().zip(&st1) {
            assert_eq!(a, c, "omega1 verdict differs between thread counts");
        }
        let changes = |st: &[Stability], kept: &[Option<Tracker>]| {
            super::super::changes::locate_changes_from(&model, &b.points, st, kept).unwrap()
        };
        let one = pool.install(|| changes(&st1, &kept1));
        assert_eq!(one.len(), 2, "{one:?}");
        assert_eq!(one, changes(st, kept));
    }

    /// The verdict-only route ([`super::super::is_stable`]: det T(0) < 0
    /// decides a saddle without the contact homotopy) against the verdicts
    /// followed point by point ([`assess_path`]): the same at every
    /// unstable contact point of the band (the middle branch of the
    /// hysteresis loop, all decided by det T(0)) and at the stable contact
    /// points next to it (full analysis).
    #[test]
    fn verdict_only_route_agrees_with_the_followed_verdicts() {
        let model = RotorModel::reference();
        let (b, st, _) = band();
        let contact: Vec<usize> = (0..b.points.len())
            .filter(|&i| b.points[i].in_contact && b.points[i].contact_points > 0)
            .collect();
        let unstable: Vec<usize> = contact.iter().copied().filter(|&i| !st[i].stable).collect();
        assert!(unstable.len() >= 2, "{} unstable points", unstable.len());
        // The stable neighbours of the first and the last unstable point.
        let (first, last) = (unstable[0], unstable[unstable.len() - 1]);
        let mut check = unstable.clone();
        check.extend(
            [first - 1, last + 1]
                .into_iter()
                .filter(|i| contact.contains(i)),
        );
        assert!(check.len() > unstable.len(), "no stable contact neighbour");
        for i in check {
            let p = &b.points[i];
            if !st[i].stable {
                // A saddle: decided by det T(0) alone.
                let op = operator_at(&model, p.omega1, &p.u).unwrap();
                let (sign, _) = op.det_sign(0.0, 1.0).unwrap();
                assert!(sign < 0.0, "omega1 = {}: det T(0) > 0", p.omega1);
            }
            let v = super::super::is_stable(&model, p.omega1, &p.u).unwrap();
            assert_eq!(v, st[i].stable, "omega1 = {}", p.omega1);
        }
    }

    /// The centred copies followed from the previous path point by
    /// residual inverse iteration ([`super::super::centred`]) against
    /// Newton's method from the shifted followed copy (the route of a
    /// fresh point) at every contact point: the same exponent to 10 × the
    /// solver tolerance (both converge to it).
    #[test]
    fn followed_centred_copies_equal_the_newton_ones() {
        let model = RotorModel::reference();
        let (b, st, kept) = band();
        let mut followed = 0;
        for (i, p) in b.points.iter().enumerate() {
            let Some(t) = &kept[i] else { continue };
            let op = operator_at(&model, p.omega1, &p.u).unwrap();
            let tol = super::super::NEWTON_TOL * p.omega1;
            for (k, f) in t.families.iter().enumerate() {
                let Some(c) = f.centre else { continue };
                let (s0, x0) = op.recentre(f.s, &f.x).unwrap();
                let newton = op.refine_newton(s0, &x0, 1.0, tol, 20).unwrap().0;
                let got = st[i].exponents[k];
                assert!(
                    (got - newton).norm() <= 10.0 * tol,
                    "omega1 {}: family {k}: {got} vs Newton {newton}",
                    p.omega1
                );
                let before = i
                    .checked_sub(1)
                    .and_then(|j| kept[j].as_ref())
                    .and_then(|t| t.families.get(k))
                    .and_then(|f| f.centre);
                followed += before.is_some_and(|b| b.shift == c.shift) as usize;
            }
        }
        assert!(followed >= 10, "{followed} centred copies followed");
    }
}
