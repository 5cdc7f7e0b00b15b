//! Unit tests of the Campbell module.

use dualrub_core::RotorModel;

use super::modes::{split_pair, whirl_measure, TILT_PAIRS, TRANSLATION_PAIRS};
use super::tracking::greedy_match;
use super::*;

fn vec_with(pairs: &[(usize, C64)]) -> CVec8 {
    let mut u = CVec8::zeros();
    for &(i, v) in pairs {
        u[i] = v;
    }
    u
}

#[test]
fn whirl_measure_of_circles() {
    let i = C64::i();
    let one = C64::from(1.0);
    // x = cos, y = sin: counter-clockwise, forward.
    let f = vec_with(&[(0, one), (1, -i)]);
    assert!((whirl_measure(&f, &TRANSLATION_PAIRS) - 1.0).abs() < 1e-15);
    let b = vec_with(&[(4, one), (5, i)]);
    assert!((whirl_measure(&b, &TRANSLATION_PAIRS) + 1.0).abs() < 1e-15);
    // Planar motion: no whirl.
    let p = vec_with(&[(0, one), (1, one)]);
    assert_eq!(whirl_measure(&p, &TRANSLATION_PAIRS), 0.0);
    assert_eq!(whirl_measure(&CVec8::zeros(), &TRANSLATION_PAIRS), 0.0);
    // Tilts: (θy, −θx) = (1, −i) ⇔ θx = i.
    let t = vec_with(&[(3, one), (2, i)]);
    assert!((whirl_measure(&t, &TILT_PAIRS) - 1.0).abs() < 1e-15);
}

#[test]
fn split_pair_finds_the_circular_directions() {
    let i = C64::i();
    let one = C64::from(1.0);
    // Two planar (x and y) motions span forward and backward circles.
    let q = [vec_with(&[(0, one)]), vec_with(&[(1, one)])];
    let (f, b) = split_pair(&q, &TRANSLATION_PAIRS).unwrap();
    assert!((whirl_measure(&f, &TRANSLATION_PAIRS) - 1.0).abs() < 1e-12);
    assert!((whirl_measure(&b, &TRANSLATION_PAIRS) + 1.0).abs() < 1e-12);
    assert!(((f[1] / f[0]) + i).norm() < 1e-12, "{f:?}");
    assert!((f.norm() - 1.0).abs() < 1e-12 && (b.norm() - 1.0).abs() < 1e-12);
    // No translation in the span: no split on the translations.
    let q = [vec_with(&[(2, one)]), vec_with(&[(3, one)])];
    assert!(split_pair(&q, &TRANSLATION_PAIRS).is_none());
    assert!(split_pair(&q, &TILT_PAIRS).is_some());
}

#[test]
fn greedy_matching_is_one_to_one() {
    let c = |re: f64| C64::new(re, 0.0);
    let m = greedy_match(&[c(0.0), c(1.0), c(5.0)], &[c(1.1), c(0.2)]);
    assert_eq!(m, vec![Some(1), Some(0), None]);
    assert!(greedy_match(&[], &[c(1.0)]).is_empty());
}

#[test]
fn options() {
    let o = CampbellOptions::up_to(3500.0);
    assert_eq!(o.steps, 1400);
    o.validate().unwrap();
    assert_eq!(CampbellOptions::up_to(10.0).steps, 200);
    assert!(CampbellOptions::up_to(-1.0).validate().is_err());
    let mut o = CampbellOptions::up_to(100.0);
    o.tolerance = 0.0;
    assert!(o.validate().is_err());
}

#[test]
fn plot_has_the_expected_layers() {
    let d = campbell(&RotorModel::reference(), &CampbellOptions::up_to(1500.0)).unwrap();
    let p = plot(&d);
    let names: Vec<&str> = p
        .series
        .iter()
        .map(|s| s.name.as_str())
        .filter(|n| !n.is_empty())
        .collect();
    assert_eq!(names.len(), 6, "{names:?}");
    assert_eq!(p.annotations.len(), 2);
    assert_eq!(p.x_range, Some((0.0, 1500.0)));
}

#[test]
fn plot_shows_every_mode_below_the_limit_and_names_the_rest() {
    let model = RotorModel::reference();
    let d = campbell(&model, &CampbellOptions::up_to(3500.0)).unwrap();
    let p = plot(&d);
    let (_, (_, top)) = p.ranges().unwrap();
    let limit = SHOWN_MODES_FACTOR * d.lambda * d.omega_max;
    let hidden = modes_not_shown(&d);
    for t in &d.tracks {
        let fmax = t.points.iter().map(|q| q.frequency).fold(0.0, f64::max);
        if fmax <= limit {
            // Drawn whole: the axis reaches above its highest point.
            assert!(fmax < top, "{} at {fmax} above {top}", t.label);
            assert!(!hidden.contains(&t.label.as_str()));
        } else {
            assert!(hidden.contains(&t.label.as_str()));
            assert!(p.title.contains(&t.label), "{}", p.title);
        }
    }
    // The reference rotor: F3/B3 (≈ 6400–8800 rad/s) shown, F4/B4
    // (≈ 3.5e4 rad/s) named.
    assert!(top > 8814.0 && top < 1e4, "{top}");
    assert!(hidden.contains(&"F4") && hidden.contains(&"B4"));
    // The rpm/Hz axes are the same figure rescaled.
    let q = plot_in(&d, PlotUnits::RpmHz);
    let (qx, qy) = q.ranges().unwrap();
    assert!((qx.1 - 3500.0 * 30.0 / std::f64::consts::PI).abs() < 1e-9);
    assert!((qy.1 - top / (2.0 * std::f64::consts::PI)).abs() < 1e-9);
    assert!(q.x_label.contains("rpm") && q.y_label.contains("Hz"));
    let lay = p.layout().unwrap();
    assert_eq!(lay.legend_hits, 0);
    crate::plot::tests::assert_legend_clear(&p);
    crate::plot::tests::assert_legend_clear(&q);
}
