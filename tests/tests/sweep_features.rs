//! Reported features of a sweep are exact (issue 8): rub-band edges are the
//! grazing speeds of an independent route (exact linear steady state +
//! bisection on its torus maximum), independent of `--from` and of the step
//! settings; every sign change of dω1/ds along the path is a reported fold,
//! checked by a fine independent scan of the path (its own points, corrected
//! here by a separate pseudo-arc-length Newton with nalgebra).

mod common;

use common::{grazing_speed, variant};
use dualrub::continuation::{sweep, Branch, FoldKind, Silent, SweepSettings};
use dualrub_core::newton::NewtonSystem;
use dualrub_core::{Dims, Nh5, RotorModel, Workspace64};
use nalgebra::{DMatrix, DVector};

const NQ: usize = <Nh5 as Dims>::NQ;

fn run(model: &RotorModel, s: SweepSettings) -> Branch {
    let b = sweep(model, &s, &mut Silent);
    assert!(b.termination.is_success(), "{}", b.termination);
    b
}

fn range(from: f64, to: f64) -> SweepSettings {
    SweepSettings::new(from, to).unwrap()
}

/// Edges of every band vs the independent grazing speeds (≤ 1e-6 rad/s).
fn check_edges(model: &RotorModel, b: &Branch) -> f64 {
    let mut worst = 0.0f64;
    for band in &b.rub_bands {
        for (grazing, w) in [
            (band.enter_grazing, band.omega_enter),
            (band.exit_grazing, band.omega_exit),
        ] {
            if !grazing {
                continue;
            }
            let want = grazing_speed(model, w - 0.5, w + 0.5);
            println!("edge {w:.10} vs independent {want:.10}: {:.1e}", w - want);
            // The bound; the bisection is converged to 1e-9 rad/s.
            assert!((w - want).abs() <= 1e-6, "edge {w} vs {want}");
            worst = worst.max((w - want).abs());
        }
        // Extreme speeds bound the edges and every point of the band.
        assert!(band.omega_min <= band.omega_enter.min(band.omega_exit));
        assert!(band.omega_max >= band.omega_enter.max(band.omega_exit));
        for p in &b.points[band.first_point..=band.last_point] {
            assert!(p.omega1 >= band.omega_min && p.omega1 <= band.omega_max);
        }
    }
    worst
}

#[test]
fn band_edges_are_the_grazing_speeds_reference_and_v26() {
    let reference = RotorModel::reference();
    let b = run(&reference, range(0.0, 1500.0));
    assert_eq!(b.rub_bands.len(), 2);
    assert!(b
        .rub_bands
        .iter()
        .all(|r| r.enter_grazing && r.exit_grazing));
    let w1 = check_edges(&reference, &b);
    // The second band ends in a fold: its top speed is the fold.
    let back = b
        .folds
        .iter()
        .find(|f| f.kind == FoldKind::TurnsBack)
        .unwrap();
    assert_eq!(b.rub_bands[1].omega_max, back.omega1);

    let v26 = variant(0.0, 2.6e-4);
    let b = run(&v26, range(300.0, 1500.0));
    assert_eq!(b.rub_bands.len(), 1);
    let w2 = check_edges(&v26, &b);
    let back = b
        .folds
        .iter()
        .find(|f| f.kind == FoldKind::TurnsBack)
        .unwrap();
    assert_eq!(b.rub_bands[0].omega_max, back.omega1);
    // Issue: the band tops out at the fold ≈ 1119.07, not 1118.81.
    assert!((back.omega1 - 1119.07).abs() < 0.01, "{}", back.omega1);
    println!("worst edge error: reference {w1:.1e}, V26 {w2:.1e} rad/s");
}

#[test]
fn band_edges_and_folds_do_not_depend_on_from_or_steps() {
    let model = RotorModel::reference();
    let base = run(&model, range(0.0, 1500.0));
    let others = [
        run(&model, range(1000.0, 1500.0)),
        run(&model, range(300.0, 1500.0).with_linear_step(7.0).unwrap()),
        run(
            &model,
            range(0.0, 1500.0).with_steps(0.02, 1e-6, 0.1).unwrap(),
        ),
    ];
    let last = base.rub_bands.last().unwrap();
    for o in &others {
        let band = o.rub_bands.last().unwrap();
        // Both are root solves converged far below this (1e-10 rad/s).
        assert!((band.omega_enter - last.omega_enter).abs() <= 1e-6);
        assert!((band.omega_exit - last.omega_exit).abs() <= 1e-6);
        assert!((band.omega_max - last.omega_max).abs() <= 1e-6);
        assert_eq!(o.folds.len(), base.folds.len());
        for (f, g) in o.folds.iter().zip(&base.folds) {
            assert_eq!(f.kind, g.kind);
            assert!(
                (f.omega1 - g.omega1).abs() <= 1e-6,
                "{} vs {}",
                f.omega1,
                g.omega1
            );
        }
    }
    let first = run(&model, range(300.0, 1500.0).with_linear_step(7.0).unwrap());
    let (a, b) = (&first.rub_bands[0], &base.rub_bands[0]);
    assert!((a.omega_enter - b.omega_enter).abs() <= 1e-6);
    assert!((a.omega_exit - b.omega_exit).abs() <= 1e-6);
}

/// A separate pseudo-arc-length corrector in scaled variables
/// y = (u/δ, ω/100), from the core's residual, Jacobian and ∂g/∂ω.
struct Scan<'m> {
    model: &'m RotorModel,
    ws: Box<Workspace64>,
    delta: f64,
}

impl Scan<'_> {
    /// Bordered matrix [J δ, g_ω 100; dᵀ] and residual g at y.
    fn system(&mut self, y: &DVector<f64>, d: &DVector<f64>) -> (DMatrix<f64>, DVector<f64>) {
        let u: Vec<f64> = (0..NQ).map(|i| y[i] * self.delta).collect();
        self.ws.prepare(self.model, y[NQ] * 100.0).unwrap();
        let (mut g, mut jac, mut gw) = (vec![0.0; NQ], vec![0.0; NQ * NQ], vec![0.0; NQ]);
        let mut sys = self.ws.condensed_system();
        sys.residual_jacobian(&u, &mut g, &mut jac);
        sys.omega_derivative(&u, &mut gw);
        let a = DMatrix::from_fn(NQ + 1, NQ + 1, |r, c| {
            if r == NQ {
                d[c]
            } else if c == NQ {
                gw[r] * 100.0
            } else {
                jac[r * NQ + c] * self.delta
            }
        });
        (a, DVector::from_vec(g))
    }

    /// The path point on the hyperplane ⟂ d through yp, and dω/ds of the
    /// unit tangent there (oriented along d).
    fn point(&mut self, yp: &DVector<f64>, d: &DVector<f64>) -> (f64, f64) {
        let mut y = yp.clone();
        for it in 0.. {
            assert!(it < 40, "independent corrector did not converge");
            let (a, g) = self.system(&y, d);
            let mut rhs = DVector::zeros(NQ + 1);
            rhs.rows_mut(0, NQ).copy_from(&(-g));
            rhs[NQ] = -d.dot(&(&y - yp));
            let step = a.lu().solve(&rhs).unwrap();
            y += &step;
            if step.amax() <= 1e-13 * (1.0 + y.amax()) {
                break;
            }
        }
        let (a, _) = self.system(&y, d);
        let mut e = DVector::zeros(NQ + 1);
        e[NQ] = 1.0;
        let t = a.lu().solve(&e).unwrap().normalize();
        (y[NQ] * 100.0, t[NQ])
    }
}

/// Fine scan (`k` sub-points per segment) of every path segment touching
/// contact: each sign change of dω/ds found must be a reported fold on that
/// segment; each fold is the extreme speed of its segment
/// (no scanned point beyond it); every fold has |dω1/ds| ≤ 1e-8.
fn check_folds(model: &RotorModel, b: &Branch, k: usize) -> usize {
    let delta = model.params().delta;
    let mut scan = Scan {
        model,
        ws: Box::new(Workspace64::new()),
        delta,
    };
    let scaled = |i: usize| {
        let p = &b.points[i];
        let mut v: Vec<f64> = p.u.iter().map(|x| x / delta).collect();
        v.push(p.omega1 / 100.0);
        DVector::from_vec(v)
    };
    let mut changes = 0;
    for i in 0..b.points.len() - 1 {
        let (p, q) = (&b.points[i], &b.points[i + 1]);
        if p.contact_points == 0 && q.contact_points == 0 {
            continue; // linear response: ω increases, no fold
        }
        let (y0, y1) = (scaled(i), scaled(i + 1));
        let len = (&y1 - &y0).norm();
        let d = (&y1 - &y0) / len;
        let mut samples = Vec::with_capacity(k + 1);
        for j in 0..=k {
            let yp = &y0 + &d * (len * j as f64 / k as f64);
            samples.push(scan.point(&yp, &d));
        }
        let found = samples
            .windows(2)
            .filter(|w| (w[0].1 > 0.0) != (w[1].1 > 0.0))
            .count();
        let on_segment: Vec<_> = b
            .folds
            .iter()
            .filter(|f| f.arc_length >= p.arc_length && f.arc_length <= q.arc_length)
            .collect();
        // None missed: every sign change of the scan is a reported fold. The
        // sweep resolves every contact event, so it may also report a pair
        // narrower than the scan's spacing (then the counts differ by an
        // even number).
        assert!(
            found <= on_segment.len() && (on_segment.len() - found) % 2 == 0,
            "segment {:.6}..{:.6} rad/s: {found} sign changes of dω/ds, {} folds",
            p.omega1,
            q.omega1,
            on_segment.len()
        );
        if found < on_segment.len() {
            println!(
                "segment {:.6}..{:.6}: {} folds, scan resolves {found}",
                p.omega1,
                q.omega1,
                on_segment.len()
            );
            changes += on_segment.len();
            continue;
        }
        // The k-th sign change of the scan is the k-th fold of the segment;
        // the fold is the extreme speed there: not below (turning back) or
        // above (turning forward) the two scanned points around the sign
        // change; 1e-9 rad/s covers the corrector tolerances of both routes.
        let around: Vec<(f64, f64)> = samples
            .windows(2)
            .filter(|w| (w[0].1 > 0.0) != (w[1].1 > 0.0))
            .map(|w| (w[0].0.min(w[1].0), w[0].0.max(w[1].0)))
            .collect();
        let mut on_segment = on_segment;
        on_segment.sort_by(|a, b| a.arc_length.total_cmp(&b.arc_length));
        for (f, (lo, hi)) in on_segment.into_iter().zip(around) {
            match f.kind {
                FoldKind::TurnsBack => assert!(f.omega1 >= hi - 1e-9, "{} < {hi}", f.omega1),
                FoldKind::TurnsForward => assert!(f.omega1 <= lo + 1e-9, "{} > {lo}", f.omega1),
            }
            // Every fold is a zero of dω1/ds (issue bound 1e-8): with the
            // C¹ contact onset (core `rub`) no grid point entering contact
            // puts a corner into the path, so no fold is a corner.
            assert!(!f.corner && f.residual_slope <= 1e-8, "{f:?}");
            println!(
                "fold {:?} {:.9} rad/s: |dω/ds| {:.1e}{}",
                f.kind,
                f.omega1,
                f.residual_slope,
                if f.corner { " (corner)" } else { "" }
            );
        }
        changes += found;
    }
    changes
}

#[test]
fn every_fold_is_found_reference_0_1500() {
    let model = RotorModel::reference();
    let b = run(&model, range(0.0, 1500.0));
    assert_eq!(b.folds.len(), 2);
    assert_eq!(check_folds(&model, &b, 40), 2);
}

#[test]
fn every_fold_is_found_v26_and_v25() {
    for (delta, want) in [(2.6e-4, [1119.07, 1103.74]), (2.5e-4, [1126.17, 1107.05])] {
        let model = variant(0.0, delta);
        let b = run(&model, range(300.0, 1500.0));
        assert_eq!(b.folds.len(), 2, "δ = {delta}");
        assert_eq!(check_folds(&model, &b, 40), 2);
        for (f, w) in b.folds.iter().zip(want) {
            // The independent continuation gives these to ~0.05 rad/s
            // (its AFT grid differs; the fold positions depend on the grid).
            assert!(
                (f.omega1 - w).abs() < 0.06,
                "δ = {delta}: {} vs {w}",
                f.omega1
            );
        }
    }
}

#[test]
fn every_fold_is_found_reference_high_band() {
    let model = RotorModel::reference();
    let b = run(&model, range(1500.0, 3400.0));
    let n = check_folds(&model, &b, 40);
    assert_eq!(n, b.folds.len());
    assert!(n >= 4);
}
