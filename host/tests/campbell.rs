//! The Campbell diagram against independent computations done here:
//!
//! * critical speeds from the **synchronous determinant** on the forward
//!   subspace (undamped, and the damped minimum of the smallest singular
//!   value), never touching the 16×16 state matrix, its eigenvalues or the
//!   whirl classification of `dualrub::campbell`;
//! * whirl directions from the orbit itself (time samples of
//!   `Re(u e^{st})`) and from membership of the forward subspace;
//! * the physics of the gyroscopic split (pairs at rest, forward up,
//!   backward down).

use dualrub::campbell::{campbell, modes, state_matrix, CampbellOptions, Whirl, C64};
use dualrub::core::RotorModel;
use nalgebra::{SMatrix, SVector};

type CMat8 = SMatrix<C64, 8, 8>;
type CMat8x4 = SMatrix<C64, 8, 4>;
type CMat4 = SMatrix<C64, 4, 4>;

/// Basis of the forward-whirl subspace: per rotor, (x, y) = (1, −i)
/// (x = cos Ωt, y = sin Ωt for the factor e^{iΩt}) and (θy, θx) = (1, i)
/// (θy = cos Ωt, θx = −sin Ωt: the tilt pair (θy, −θx) that the bearing
/// matrices couple with (x, y)). Columns have norm √2, PᴴP = 2I.
fn forward_basis() -> CMat8x4 {
    let i = C64::i();
    let one = C64::from(1.0);
    let mut p = CMat8x4::zeros();
    for (rotor, base) in [(0, 0), (1, 4)] {
        p[(base, 2 * rotor)] = one; // x
        p[(base + 1, 2 * rotor)] = -i; // y
        p[(base + 3, 2 * rotor + 1)] = one; // θy
        p[(base + 2, 2 * rotor + 1)] = i; // θx
    }
    p
}

/// Dynamic stiffness `K̃ − Ω² M + iΩ (C_damp + G(ω1))` (damping optional).
fn dynamic_stiffness(model: &RotorModel, omega1: f64, big_omega: f64, damped: bool) -> CMat8 {
    let k = model.k_total();
    let g = model.c_total(omega1) - model.c; // ω1 G1 + λ ω1 G2
    let c = if damped { g + model.c } else { g };
    CMat8::from_fn(|r, s| {
        C64::new(
            k[(r, s)] - big_omega * big_omega * model.m[(r, s)],
            big_omega * c[(r, s)],
        )
    })
}

/// The 4×4 forward block `Pᴴ D P / 2`.
fn forward_block(model: &RotorModel, omega1: f64, ratio: f64, damped: bool) -> CMat4 {
    let p = forward_basis();
    p.adjoint() * dynamic_stiffness(model, omega1, ratio * omega1, damped) * p * C64::from(0.5)
}

/// Real determinant of the (Hermitian) undamped forward block on the
/// excitation line Ω = ratio·ω1, scaled to O(1).
fn undamped_det(model: &RotorModel, omega1: f64, ratio: f64) -> f64 {
    let b = forward_block(model, omega1, ratio, false);
    let d = b.determinant();
    // Hermitian: the determinant is real (imaginary part is rounding).
    assert!(d.im.abs() <= 1e-9 * d.norm() + 1e-300, "{d}");
    d.re / 1e30
}

/// Zeros of the undamped synchronous determinant in (0, to]: scan + bisection.
fn undamped_criticals(model: &RotorModel, ratio: f64, to: f64) -> Vec<f64> {
    let n = 4000;
    let mut out = Vec::new();
    let f = |w: f64| undamped_det(model, w, ratio);
    let mut a = 1e-3;
    let mut fa = f(a);
    for k in 1..=n {
        let b = to * k as f64 / n as f64;
        let fb = f(b);
        if fa.signum() != fb.signum() {
            let (mut lo, mut hi, mut flo) = (a, b, fa);
            for _ in 0..200 {
                let mid = 0.5 * (lo + hi);
                let fm = f(mid);
                if fm.signum() == flo.signum() {
                    lo = mid;
                    flo = fm;
                } else {
                    hi = mid;
                }
                if hi - lo < 1e-12 * hi {
                    break;
                }
            }
            out.push(0.5 * (lo + hi));
        }
        a = b;
        fa = fb;
    }
    out
}

/// Smallest singular value of the damped forward block on the line.
fn damped_sigma_min(model: &RotorModel, omega1: f64, ratio: f64) -> f64 {
    forward_block(model, omega1, ratio, true)
        .singular_values()
        .iter()
        .copied()
        .fold(f64::INFINITY, f64::min)
}

/// Golden-section minimum of the damped σ_min in [lo, hi].
fn damped_critical(model: &RotorModel, ratio: f64, lo: f64, hi: f64) -> f64 {
    let g = 0.5 * (5f64.sqrt() - 1.0);
    let (mut a, mut b) = (lo, hi);
    let f = |w: f64| damped_sigma_min(model, w, ratio);
    let mut c = b - g * (b - a);
    let mut d = a + g * (b - a);
    let (mut fc, mut fd) = (f(c), f(d));
    while b - a > 1e-9 * b {
        if fc < fd {
            b = d;
            d = c;
            fd = fc;
            c = b - g * (b - a);
            fc = f(c);
        } else {
            a = c;
            c = d;
            fc = fd;
            d = a + g * (b - a);
            fd = f(d);
        }
    }
    0.5 * (a + b)
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

#[test]
fn forward_subspace_is_invariant() {
    // Justifies the projection used by the independent method: the model is
    // axisymmetric, so D P = P B for the dynamic stiffness D (damped, with
    // gyroscopic terms) and B = PᴴDP/2.
    let model = RotorModel::reference();
    let p = forward_basis();
    for (w, r) in [(0.0, 1.0), (900.0, 1.2), (3000.0, 1.0)] {
        let d = dynamic_stiffness(&model, w, r * w + 100.0, true);
        let b = p.adjoint() * d * p * C64::from(0.5);
        let err = (d * p - p * b).norm();
        // Rounding only: ‖D‖ ~ 1e8, tolerance 1e-6 relative.
        assert!(err <= 1e-6 * d.norm(), "omega1 = {w}: {err}");
    }
}

#[test]
fn critical_speeds_match_the_synchronous_determinant() {
    let model = RotorModel::reference();
    let lam = model.lambda();
    let to = 3500.0;
    let d = campbell(&model, &CampbellOptions::up_to(to)).unwrap();
    let lp: Vec<f64> = d.critical_lp.iter().map(|c| c.omega1).collect();
    let hp: Vec<f64> = d.critical_hp.iter().map(|c| c.omega1).collect();
    println!("campbell: LP {lp:?}, HP {hp:?}");

    for (ratio, got) in [(1.0, &lp), (lam, &hp)] {
        let want = undamped_criticals(&model, ratio, to);
        println!("undamped synchronous determinant, ratio {ratio}: {want:?}");
        assert_eq!(got.len(), want.len(), "ratio {ratio}: {got:?} vs {want:?}");
        for (g, w) in got.iter().zip(&want) {
            // 0.5 %: the damped critical speed differs from the undamped one
            // by O(ζ²) (ζ ≈ 2–3.5 %, ζ² ≲ 0.12 %; observed 0.02 %).
            assert!(rel(*g, *w) < 5e-3, "ratio {ratio}: {g} vs undamped {w}");
            // Damped: minimum of σ_min of the damped dynamic stiffness on the
            // line, searched ±5 % around the undamped root. 0.5 % again:
            // a resonance minimum and ω_d = rω1 differ by O(ζ²) (observed
            // 0.2 %).
            let wd = damped_critical(&model, ratio, 0.95 * w, 1.05 * w);
            println!("  damped sigma_min minimum near {w}: {wd}");
            assert!(rel(*g, wd) < 5e-3, "ratio {ratio}: {g} vs damped {wd}");
        }
    }
    // The values quoted in host/data/rotor.toml (885.8, 1065.2, 2787, 3349):
    // 0.03 % covers their 4–5 significant figures.
    for (g, w) in hp.iter().zip([885.8, 2787.0]) {
        assert!(rel(*g, w) < 3e-4, "HP {g} vs {w}");
    }
    for (g, w) in lp.iter().zip([1065.2, 3349.0]) {
        assert!(rel(*g, w) < 3e-4, "LP {g} vs {w}");
    }
}

#[test]
fn critical_speeds_are_self_consistent() {
    let model = RotorModel::reference();
    let lam = model.lambda();
    let d = campbell(&model, &CampbellOptions::up_to(3500.0)).unwrap();
    for c in d.critical_lp.iter().chain(&d.critical_hp) {
        let r = c.excitation.ratio(lam);
        // Refined to 1e-10 relative in ω1; the frequency follows to ~1e-9.
        assert!(rel(c.frequency, r * c.omega1) < 1e-8, "{c:?}");
        assert!(rel(c.omega2, lam * c.omega1) < 1e-14, "{c:?}");
        assert!(c.whirl_ratio > 0.999, "{c:?}");
        assert_eq!(d.tracks[c.track].whirl, Whirl::Forward);
        // A forward mode of the re-solved eigenproblem sits there.
        let m = modes(&model, c.omega1).unwrap();
        let best = m
            .iter()
            .filter(|m| m.whirl() == Whirl::Forward)
            .map(|m| rel(m.frequency(), r * c.omega1))
            .fold(f64::INFINITY, f64::min);
        assert!(best < 1e-8, "{c:?}: {best}");
    }
}

#[test]
fn range_limit_is_respected() {
    let model = RotorModel::reference();
    let d = campbell(&model, &CampbellOptions::up_to(1000.0)).unwrap();
    assert_eq!(d.critical_lp.len(), 0, "{:?}", d.critical_lp);
    assert_eq!(d.critical_hp.len(), 1);
    assert!(rel(d.critical_hp[0].omega1, 885.8) < 3e-4);
    // Up to 6000 rad/s nothing new crosses (F3 starts at 7504 rad/s and its
    // gyroscopic slope is below λ).
    let d6 = campbell(&model, &CampbellOptions::up_to(6000.0)).unwrap();
    assert_eq!((d6.critical_lp.len(), d6.critical_hp.len()), (2, 2));
}

#[test]
fn eigenvalues_are_those_of_the_state_matrix() {
    // `modes` balances the matrix and splits degenerate pairs: its
    // eigenvalues must still be the unscaled state matrix's (which satisfy
    // det Z(s) = 0 with the mode shape as null vector).
    let model = RotorModel::reference();
    for w in [0.0, 700.0, 2500.0] {
        let a = state_matrix(&model, w);
        let ev = a.complex_eigenvalues();
        let ms = modes(&model, w).unwrap();
        assert_eq!(ms.len(), 8);
        for m in &ms {
            let nearest = ev
                .iter()
                .map(|e| (e - m.eigenvalue).norm())
                .fold(f64::INFINITY, f64::min);
            // The unbalanced 16×16 Schur form is accurate to ~eps ‖A‖ ≈ 1e-6.
            assert!(nearest < 1e-6 * m.eigenvalue.norm(), "{w}: {nearest}");
            // Residual of the 8×8 quadratic with the shape: ~eps ‖Z‖.
            let s = m.eigenvalue;
            let z = dualrub::campbell::pencil(&model, w, s);
            let res = (z * m.shape).norm() / z.norm();
            assert!(res < 1e-9, "{w}: residual {res}");
            assert!((m.shape.norm() - 1.0).abs() < 1e-12);
            assert!(m.damping_ratio() > 0.0 && m.damping_ratio() < 0.2);
        }
    }
}

/// The orbit of DOF pair (a, b) of mode (s, u): the signed area swept by
/// (x, y)(t) = Re(u e^{st}) over a quarter period, from time samples.
fn swept_area(s: C64, u: &SVector<C64, 8>, a: usize, b: usize) -> f64 {
    let period = 2.0 * std::f64::consts::PI / s.im;
    let n = 200;
    let pos = |t: f64| {
        let e = (s * t).exp();
        ((u[a] * e).re, (u[b] * e).re)
    };
    let mut area = 0.0;
    let mut p = pos(0.0);
    for k in 1..=n {
        let q = pos(0.25 * period * k as f64 / n as f64);
        area += p.0 * q.1 - p.1 * q.0; // > 0: counter-clockwise
        p = q;
    }
    area
}

#[test]
fn whirl_direction_from_the_orbit() {
    let model = RotorModel::reference();
    let p = forward_basis();
    for w in [0.0, 400.0, 1500.0, 3500.0] {
        for m in modes(&model, w).unwrap() {
            let fwd = m.whirl() == Whirl::Forward;
            for (a, b) in [(0, 1), (4, 5)] {
                let area = swept_area(m.eigenvalue, &m.shape, a, b);
                let scale = m.shape[a].norm_sqr() + m.shape[b].norm_sqr();
                if scale > 1e-8 {
                    assert_eq!(area > 0.0, fwd, "omega1 = {w}, {m:?}");
                }
            }
            // Circular and in the right subspace: u = P Pᴴ u / 2 for forward.
            let proj = p * (p.adjoint() * m.shape) * C64::from(0.5);
            let off = (m.shape - proj).norm();
            if fwd {
                assert!(off < 1e-6, "forward mode off the forward subspace: {off}");
            } else {
                assert!(off > 1.0 - 1e-6, "backward mode in the forward subspace");
            }
            // Axisymmetric rotor: circular orbits, ratio ±1; tilts agree.
            assert!((m.whirl_ratio.abs() - 1.0).abs() < 1e-6, "{m:?}");
            assert!(m.whirl_ratio * m.tilt_whirl_ratio > 0.0, "{m:?}");
        }
    }
}

#[test]
fn gyroscopic_split() {
    let model = RotorModel::reference();
    // At rest: eight modes, in four coincident forward/backward pairs.
    let m0 = modes(&model, 0.0).unwrap();
    assert_eq!(m0.len(), 8);
    for pair in m0.chunks(2) {
        // Coincident to rounding (the Schur form separates a double
        // eigenvalue by ~eps ‖A‖ at most).
        assert!(rel(pair[0].frequency(), pair[1].frequency()) < 1e-9);
        assert!((pair[0].eigenvalue - pair[1].eigenvalue).norm() < 1e-6 * pair[0].frequency());
        let mut whirls = [pair[0].whirl(), pair[1].whirl()];
        whirls.sort_by_key(|w| *w == Whirl::Backward);
        assert_eq!(whirls, [Whirl::Forward, Whirl::Backward]);
    }
    // With speed, every pair splits: forward above backward, forward rising,
    // backward falling (all modes carry disc tilt, so all are gyroscopically
    // stiffened forward and softened backward).
    let d = campbell(&model, &CampbellOptions::up_to(3500.0)).unwrap();
    assert_eq!(d.tracks.len(), 8);
    let fwd: Vec<_> = d
        .tracks
        .iter()
        .filter(|t| t.whirl == Whirl::Forward)
        .collect();
    let bwd: Vec<_> = d
        .tracks
        .iter()
        .filter(|t| t.whirl == Whirl::Backward)
        .collect();
    assert_eq!((fwd.len(), bwd.len()), (4, 4));
    for (f, b) in fwd.iter().zip(&bwd) {
        assert_eq!(f.points.len(), b.points.len());
        assert!(rel(f.points[0].frequency, b.points[0].frequency) < 1e-9);
        for (pf, pb) in f.points.iter().zip(&b.points).skip(1) {
            assert!(pf.frequency > pb.frequency, "{} vs {}", f.label, b.label);
        }
        for w in f.points.windows(2) {
            assert!(w[1].frequency > w[0].frequency, "{} not rising", f.label);
        }
        for w in b.points.windows(2) {
            assert!(w[1].frequency < w[0].frequency, "{} not falling", b.label);
        }
        // Every point of a track has its track's whirl (from ω1 = 0 on).
        for t in [f, b] {
            for q in &t.points {
                assert_eq!(Whirl::of_ratio(q.whirl_ratio), t.whirl, "{}", t.label);
            }
        }
    }
    // Continuity: no jumps between 2.5 rad/s steps (slopes are < 1).
    for t in &d.tracks {
        for w in t.points.windows(2) {
            let dw = w[1].omega1 - w[0].omega1;
            assert!(
                (w[1].frequency - w[0].frequency).abs() < 1.0 * dw,
                "{}",
                t.label
            );
        }
    }
}

#[test]
fn bad_options_are_rejected() {
    let model = RotorModel::reference();
    for to in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        let e = campbell(&model, &CampbellOptions::up_to(to)).unwrap_err();
        assert!(e.to_string().contains("--to"), "{e}");
    }
    let mut o = CampbellOptions::up_to(1000.0);
    o.steps = 3;
    assert!(campbell(&model, &o).is_err());
    assert!(modes(&model, f64::NAN).is_err());
}
