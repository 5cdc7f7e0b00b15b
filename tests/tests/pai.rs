//! Polar angle interpolation (paper Eq. 27–31): round trip of the
//! deterministic sweep curve through the angle samples, fold regions
//! included; single-valuedness errors.

use dualrub::continuation::{sweep, Silent, SweepSettings};
use dualrub::core::envelope::Rotor;
use dualrub::core::RotorModel;
use dualrub::pai::{
    curve_name, Curve, OriginChoice, PaiLayout, PaiSettings, CURVES, PAPER_ORIGINS,
};
use dualrub::HostError;

fn reference_curve() -> (RotorModel, dualrub::continuation::Branch, Curve) {
    let model = RotorModel::reference();
    let branch = sweep(&model, &SweepSettings::paper(), &mut Silent);
    assert!(branch.termination.is_success());
    let curve = Curve::from_branch(&model, &branch, None).unwrap();
    (model, branch, curve)
}

/// A dense reference sweep: linear steps of 1 rad/s, arc steps ≤ 0.03.
fn fine_branch(model: &RotorModel) -> dualrub::continuation::Branch {
    let s = SweepSettings::paper()
        .with_linear_step(1.0)
        .unwrap()
        .with_steps(0.01, 1e-6, 0.03)
        .unwrap();
    let b = sweep(model, &s, &mut Silent);
    assert!(b.termination.is_success());
    b
}

/// The PAI representation of the default sweep, sampled at every point of
/// a much denser sweep: the r deviation (along the ray from the sector's
/// origin) against the angle distance from the sector's ends.
fn deviations(
    layout: &PaiLayout,
    curve: &Curve,
    fine: &dualrub::continuation::Branch,
) -> Vec<(f64, f64, f64)> {
    let rho = layout.sample(curve).unwrap();
    let rotor = layout.rotor;
    // Sector of each fine point: by path order between crossings.
    let fine_curve = Curve::from_branch(&RotorModel::reference(), fine, None).unwrap();
    let c = dualrub::pai::crossings(&fine_curve, rotor, layout.r0);
    assert_eq!(c.len() + 1, layout.parts.len());
    let mut out = Vec::new();
    let mut k = 0;
    let r_of = |p: &dualrub::continuation::BranchPoint| match rotor {
        Rotor::Hp => p.r_h,
        Rotor::Lp => p.r_l,
    };
    let mut prev_above = r_of(&fine.points[0]) > layout.r0;
    for p in &fine.points {
        let r = r_of(p);
        let above = r > layout.r0;
        if above != prev_above {
            k += 1;
            prev_above = above;
        }
        let part = &layout.parts[k];
        let (alpha, rho_true) = layout.to_polar(k, p.omega1, r);
        // Linear interpolation of the sampled radii in α (samples are
        // π/2000 apart: the interpolation error is far below the tolerance).
        let t =
            (alpha - part.alpha_start) / (part.alpha_end - part.alpha_start) * part.samples as f64;
        let i = (t.floor() as isize).clamp(0, part.samples as isize - 1) as usize;
        let f = t - i as f64;
        let j = part.offset + i;
        let next = if i + 1 < part.samples {
            rho[j + 1]
        } else {
            rho[j]
        };
        let rho_pai = rho[j] + f * (next - rho[j]);
        let dr = (rho_pai - rho_true) * alpha.sin().abs() / layout.a_scale;
        let dist = (t / part.samples as f64).min(1.0 - t / part.samples as f64);
        out.push((p.omega1, dr.abs(), dist));
    }
    out
}

#[test]
fn round_trip_reproduces_the_sweep_curve_both_rotors() {
    let (model, _branch, curve) = reference_curve();
    let fine = fine_branch(&model);
    let delta = model.params().delta;
    for rotor in CURVES {
        let layout = PaiLayout::new(&curve, rotor, delta, &PaiSettings::default()).unwrap();
        assert_eq!(layout.len(), 8000, "{rotor:?}");
        let origins: Vec<f64> = layout.parts.iter().map(|p| p.omega0).collect();
        assert_eq!(origins, PAPER_ORIGINS.to_vec());
        let dev = deviations(&layout, &curve, &fine);
        // Away from part ends (1 % of the sector's angle span).
        let (mut worst, mut at) = (0.0f64, 0.0);
        let mut fold_checked = 0;
        for &(w, d, dist) in &dev {
            if dist > 0.01 {
                if d > worst {
                    worst = d;
                    at = w;
                }
                if (1105.0..1116.0).contains(&w) {
                    fold_checked += 1;
                }
            }
        }
        eprintln!(
            "{}: max |dr| = {:.3e} delta at omega1 = {at:.2}",
            curve_name(rotor),
            worst / delta
        );
        assert!(worst <= 1e-3 * delta, "{rotor:?}: {worst:e} at {at}");
        assert!(fold_checked > 20, "fold region sampled: {fold_checked}");
        // Near the ends too, a looser bound.
        let all = dev.iter().map(|d| d.1).fold(0.0, f64::max);
        assert!(all <= 1e-2 * delta, "{rotor:?}: {all:e}");
    }
}

#[test]
fn round_trip_at_the_sweep_points_and_back_transform() {
    let (model, branch, curve) = reference_curve();
    let delta = model.params().delta;
    let layout = PaiLayout::new(&curve, Rotor::Hp, delta, &PaiSettings::default()).unwrap();
    let rho = layout.sample(&curve).unwrap();
    let pts = layout.curve_points(&rho);
    // Back-transform then forward transform is the identity.
    for (j, &(w, r)) in pts.iter().enumerate().step_by(97) {
        let (k, a) = layout.angle(j);
        let (a2, rho2) = layout.to_polar(k, w, r);
        assert!(
            (a2 - a).abs() < 1e-9 && (rho2 - rho[j]).abs() < 1e-9 * rho[j].max(1.0),
            "{j}"
        );
    }
    // The sampled curve passes within 1e-3 delta of every sweep point
    // (linear interpolation between the two nearest samples in ω–r). The
    // sweep's last point (ω = 1500, the open end α_end = −π/2 of the last
    // sector) is not a sample.
    let mut worst = 0.0f64;
    for p in branch.points.iter().filter(|p| p.omega1 < 1500.0) {
        let d = pts
            .windows(2)
            .map(|s| seg_dist(s[0], s[1], (p.omega1, p.r_h), layout.a_scale))
            .fold(f64::INFINITY, f64::min);
        worst = worst.max(d);
    }
    eprintln!(
        "sampled polyline vs sweep points: {:.3e} delta",
        worst / delta
    );
    assert!(worst <= 1e-3 * delta, "{:e}", worst / delta);
}

/// Distance (in metres, ω scaled by 1/A) from `p` to the segment a–b.
fn seg_dist(a: (f64, f64), b: (f64, f64), p: (f64, f64), s: f64) -> f64 {
    let (ax, ay, bx, by, px, py) = (a.0 / s, a.1, b.0 / s, b.1, p.0 / s, p.1);
    let (dx, dy) = (bx - ax, by - ay);
    let l2 = dx * dx + dy * dy;
    let t = if l2 > 0.0 {
        (((px - ax) * dx + (py - ay) * dy) / l2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    ((ax + t * dx - px).powi(2) + (ay + t * dy - py).powi(2)).sqrt()
}

#[test]
fn automatic_origins_and_r0() {
    let (model, _b, curve) = reference_curve();
    let delta = model.params().delta;
    for (r0, rotor) in [
        (Some(delta), Rotor::Hp),
        (None, Rotor::Hp),
        (None, Rotor::Lp),
    ] {
        let s = PaiSettings {
            origins: OriginChoice::Auto,
            r0_h: r0,
            r0_l: r0,
            ..PaiSettings::default()
        };
        let l = PaiLayout::new(&curve, rotor, delta, &s).unwrap();
        let o: Vec<f64> = l.parts.iter().map(|p| p.omega0).collect();
        eprintln!(
            "{}: auto r0 = {:.4} delta, origins {o:?}",
            curve_name(rotor),
            l.r0 / delta
        );
        assert_eq!(o.len(), 5);
        assert_eq!((o[0], o[4]), (0.0, 1500.0));
        // Each middle origin lies between its sector's crossings.
        let c = dualrub::pai::crossings(&curve, rotor, l.r0);
        for k in 1..4 {
            assert!(o[k] > c[k - 1] && o[k] < c[k], "{o:?} {c:?}");
        }
        assert_eq!(l.len(), 8000);
        if r0.is_none() {
            assert!(l.r0 > 0.5 * delta && l.r0 < 1.5 * delta);
        }
    }
}

#[test]
fn a_curve_that_is_not_single_valued_is_an_error_naming_the_sector() {
    let (model, _b, curve) = reference_curve();
    let delta = model.params().delta;
    // An origin for the second hump inside the fold region (1107.8–1114.2
    // rad/s): seen from there, the folded path turns the polar angle back.
    let s = PaiSettings {
        origins: OriginChoice::Speeds(vec![0.0, 887.0, 967.0, 1110.0, 1500.0]),
        ..PaiSettings::default()
    };
    let e = PaiLayout::new(&curve, Rotor::Hp, delta, &s).unwrap_err();
    let msg = e.to_string();
    eprintln!("{msg}");
    assert!(
        matches!(e, HostError::NotSingleValued { sector: 3, .. }),
        "{msg}"
    );
    assert!(msg.contains("sector 3") && msg.contains("r_h"), "{msg}");
    // An origin outside its sector.
    let s = PaiSettings {
        origins: OriginChoice::Speeds(vec![0.0, 850.0, 967.0, 1068.0, 1500.0]),
        ..PaiSettings::default()
    };
    let e = PaiLayout::new(&curve, Rotor::Hp, delta, &s).unwrap_err();
    assert!(e.to_string().contains("sector 1"), "{e}");
    // Wrong number of origins.
    let s = PaiSettings {
        origins: OriginChoice::Speeds(vec![0.0, 967.0, 1500.0]),
        ..PaiSettings::default()
    };
    let e = PaiLayout::new(&curve, Rotor::Hp, delta, &s).unwrap_err();
    assert!(e.to_string().contains("4 times"), "{e}");
}

/// The typed form of a curve (`CurveData`, JSON) and the flat checkpoint
/// encoding give back a curve that samples to the same radii, bit for bit;
/// the flat layout is the one checkpoints written before the typed form
/// hold (built here by hand from its documented layout, not by `encode`).
#[test]
fn curve_typed_form_and_flat_checkpoint_layout() {
    use dualrub::pai::{CurveData, Segment};
    let (model, _, curve) = reference_curve();
    let delta = model.params().delta;
    let layouts: Vec<PaiLayout> = CURVES
        .iter()
        .map(|&r| PaiLayout::new(&curve, r, delta, &PaiSettings::default()).unwrap())
        .collect();
    let radii = |c: &Curve| -> Vec<Vec<u64>> {
        layouts
            .iter()
            .map(|l| l.sample(c).unwrap().iter().map(|x| x.to_bits()).collect())
            .collect()
    };
    let want = radii(&curve);
    let data = curve.to_data(false);
    assert!(data.segments.len() >= 3, "{}", data.segments.len());
    // JSON round trip of the typed form.
    let json = serde_json::to_string(&data).unwrap();
    assert!(json.contains("\"kind\":\"contact\"") && json.contains("\"kind\":\"linear\""));
    let back: CurveData = serde_json::from_str(&json).unwrap();
    assert_eq!(back, data);
    assert_eq!(radii(&Curve::from_data(back, None).unwrap()), want);
    // The flat layout, written out by hand.
    let mut flat = vec![data.from, data.to, data.segments.len() as f64];
    for s in &data.segments {
        match s {
            Segment::Linear { w_a, w_b } => flat.extend([0.0, *w_a, *w_b]),
            Segment::Contact { pts } => {
                flat.extend([1.0, pts.len() as f64]);
                flat.extend(pts.iter().flat_map(|p| [p.0, p.1, p.2]));
            }
        }
    }
    let knots = data.linear.as_ref().unwrap();
    flat.push(knots.len() as f64);
    flat.extend(knots.iter().flat_map(|p| [p.0, p.1, p.2]));
    assert_eq!(curve.encode(false), flat);
    assert_eq!(radii(&Curve::decode(&flat, None).unwrap()), want);
    // Shared linear response: marker −1, the response given on decoding.
    let shared =
        std::sync::Arc::new(dualrub::pai::LinearResponse::from_points(knots.clone()).unwrap());
    let enc = curve.encode(true);
    assert_eq!(enc[enc.len() - 1], -1.0);
    assert_eq!(enc[..enc.len() - 1], flat[..enc.len() - 1]);
    assert_eq!(radii(&Curve::decode(&enc, Some(&shared)).unwrap()), want);
    assert!(Curve::decode(&enc, None).is_err());
    // Malformed: a segment tag other than 0 or 1, a count past the end.
    let mut bad = flat.clone();
    bad[3] = 0.5;
    let e = Curve::decode(&bad, None).unwrap_err().to_string();
    assert!(e.contains("segment tag 0.5"), "{e}");
    let e = Curve::decode(&flat[..flat.len() - 2], None)
        .unwrap_err()
        .to_string();
    assert!(e.contains("linear knot count"), "{e}");
}
