//! The unstable stretches of one sample's path: one Hill verdict per
//! segment between folds, the families optionally started from the
//! nominal's trackers of the same segment ([`SegmentSeeds`]).

use std::sync::Arc;

use dualrub_core::RotorModel;

use super::{PathPoint, Stretch};
use crate::continuation::{Branch, BranchPoint};
use crate::error::HostError;
use crate::stability::{is_stable_from, Tracker};

/// The Hill trackers of a path's segments (per contact run, per segment
/// between folds), recorded by [`unstable_stretches_from`] on the nominal
/// path and used as the starts of every sample's verdicts.
#[derive(Debug, Clone, Default)]
pub struct SegmentSeeds {
    runs: Vec<SeedRun>,
    seeded: usize,
}

#[derive(Debug, Clone)]
struct SeedRun {
    /// ω1 range of the contact run [rad/s].
    span: (f64, f64),
    /// Per segment: ω1 of the analysed point and its tracker (`None` at a
    /// saddle, decided by det T(0) alone, or without an inner point).
    segments: Vec<Option<(f64, Arc<Tracker>)>>,
}

impl SegmentSeeds {
    /// How many of the recorded path's verdicts followed the families from
    /// a seed (the others: the contact homotopy or the saddle test).
    pub fn seeded(&self) -> usize {
        self.seeded
    }

    /// The seed of segment `seg` of a run spanning `span` with `count`
    /// segments: from the nominal run that overlaps it most, when that run
    /// has as many segments, and only if the analysed points are within 5 %
    /// in ω1 (else the homotopy from the linear eigenvalues decides).
    fn seed(&self, span: (f64, f64), count: usize, seg: usize, omega1: f64) -> Option<&Tracker> {
        let overlap = |r: &SeedRun| span.1.min(r.span.1) - span.0.max(r.span.0);
        let run = self
            .runs
            .iter()
            .filter(|r| overlap(r) > 0.0)
            .max_by(|a, b| overlap(a).total_cmp(&overlap(b)))?;
        if run.segments.len() != count {
            return None;
        }
        let (w, t) = run.segments[seg].as_ref()?;
        ((w - omega1).abs() <= 0.05 * omega1.abs()).then_some(&**t)
    }
}

/// The unstable stretches of a complete sweep (module docs of
/// [`super`]), with every verdict by the contact homotopy.
pub fn unstable_stretches(model: &RotorModel, branch: &Branch) -> Result<Vec<Stretch>, HostError> {
    Ok(unstable_stretches_from(model, branch, None)?.0)
}

/// The unstable stretches of a complete sweep, and the trackers of its
/// segments.
///
/// Per run of contact points, the run is cut at the sweep's located folds
/// ([`Branch::folds`], root-solved on the path) into segments, and each
/// segment's verdict is the Hill verdict
/// ([`crate::stability::is_stable_from`]) at its middle path point (by arc
/// length); a segment without a path point strictly inside takes the
/// opposite verdict of the previous one (a fold turns one real exponent
/// through zero). An unstable segment is a stretch from fold to fold (or
/// run end). This assumes stability changes only at folds inside a contact
/// run, which is what the Hill analysis finds for the reference rotor over
/// 0–1500 rad/s (issue #12: unstable strictly between the two folds, stable
/// elsewhere); one Hill analysis per segment instead of one per point keeps
/// a UQ sample at a few tenths of a second. Points without contact are
/// stable (linear, damped).
///
/// With `seeds` (the nominal's), each verdict starts its families from the
/// nominal's tracker of the same segment instead of the contact homotopy,
/// when the segment structure matches and the followed families stay
/// within the homotopy's step window; the verdict is the same (tested
/// against the homotopy route in `tests/tests/uq_sample_routes.rs`), about a
/// third of a sample's cost less.
pub fn unstable_stretches_from(
    model: &RotorModel,
    branch: &Branch,
    seeds: Option<&SegmentSeeds>,
) -> Result<(Vec<Stretch>, SegmentSeeds), HostError> {
    let pts = &branch.points;
    let contact = |p: &BranchPoint| p.in_contact && p.contact_points > 0;
    let point = |p: &BranchPoint| (p.omega1, p.r_l, p.r_h);
    let mut out = Vec::new();
    let mut record = SegmentSeeds::default();
    let mut i = 0;
    while i < pts.len() {
        if !contact(&pts[i]) {
            i += 1;
            continue;
        }
        let i0 = i;
        while i < pts.len() && contact(&pts[i]) {
            i += 1;
        }
        let run = &pts[i0..i];
        let (s0, s1) = (run[0].arc_length, run[run.len() - 1].arc_length);
        let span = run
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
                (a.min(p.omega1), b.max(p.omega1))
            });
        // Segment ends: run start, folds, run end (arc length, point).
        let mut ends: Vec<(f64, PathPoint)> = vec![(s0, point(&run[0]))];
        ends.extend(
            branch
                .folds
                .iter()
                .filter(|f| f.arc_length > s0 && f.arc_length < s1)
                .map(|f| (f.arc_length, (f.omega1, f.r_l, f.r_h))),
        );
        ends.push((s1, point(&run[run.len() - 1])));
        let count = ends.len() - 1;
        let mut segments = Vec::with_capacity(count);
        let mut prev: Option<bool> = None;
        for (seg, w) in ends.windows(2).enumerate() {
            let (a, b) = (w[0].0, w[1].0);
            let mid = 0.5 * (a + b);
            let inner = run
                .iter()
                .filter(|p| p.arc_length > a && p.arc_length < b)
                .min_by(|p, q| {
                    (p.arc_length - mid)
                        .abs()
                        .total_cmp(&(q.arc_length - mid).abs())
                });
            let stable = match (inner, prev) {
                (Some(p), _) => {
                    let seed = seeds.and_then(|s| s.seed(span, count, seg, p.omega1));
                    let v = is_stable_from(model, p.omega1, &p.u, seed)?;
                    record.seeded += usize::from(v.seeded);
                    segments.push(v.tracker.map(|t| (p.omega1, Arc::new(t))));
                    v.stable
                }
                (None, Some(v)) => {
                    segments.push(None);
                    !v
                }
                (None, None) => {
                    segments.push(None);
                    true
                }
            };
            if !stable {
                match out.last_mut() {
                    // Two unstable segments in a row (a fold that does not
                    // restore stability): one stretch.
                    Some(Stretch { to, .. }) if prev == Some(false) => *to = w[1].1,
                    _ => out.push(Stretch {
                        from: w[0].1,
                        to: w[1].1,
                    }),
                }
            }
            prev = Some(stable);
        }
        record.runs.push(SeedRun { span, segments });
    }
    Ok((out, record))
}
