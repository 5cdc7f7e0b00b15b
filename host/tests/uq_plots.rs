//! The UQ figures of a real run (case 2, e1 ± 10 %): band fills as one
//! polygon per polar sector, lower/upper envelopes that do not swap in the
//! valley sector, no clearance line on the LP rotor, η against speed, and
//! legends that cover no data (checked on the rendered pixels).

use std::sync::OnceLock;

use dualrub::core::RotorParams;
use dualrub::plot::{LinePlot, PixelBox, Style};
use dualrub::uq::{self, ism, output, IntervalModel, UqResult, UqSettings};

fn case2() -> &'static UqResult {
    static RES: OnceLock<UqResult> = OnceLock::new();
    RES.get_or_init(|| {
        let space = IntervalModel::new(RotorParams::REFERENCE, uq::case(2).unwrap()).unwrap();
        uq::run_uq(&space, &UqSettings::default(), &|_, _| {}).unwrap()
    })
}

/// Pixels in `b` (inset 2 px) that are neither white nor light neutral
/// grey (the grid).
fn ink(png_data: &[u8], b: &PixelBox) -> usize {
    let dec = png::Decoder::new(std::io::Cursor::new(png_data));
    let mut reader = dec.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size().unwrap()];
    let info = reader.next_frame(&mut buf).unwrap();
    let w = info.width as usize;
    let mut n = 0;
    for y in (b.y0 + 2) as usize..(b.y1 - 2) as usize {
        for x in (b.x0 + 2) as usize..(b.x1 - 2) as usize {
            let p = &buf[3 * (y * w + x)..3 * (y * w + x) + 3];
            let grey = p[0].abs_diff(p[1]) <= 2 && p[1].abs_diff(p[2]) <= 2 && p[0] >= 195;
            n += usize::from(!grey);
        }
    }
    n
}

/// The legend box of `p` covers no rendered data: the plot drawn without
/// legend (and labels) on the same ranges is blank there.
fn assert_legend_clear(p: &LinePlot) {
    let lay = p.layout().unwrap();
    let legend = lay.legend.expect("a legend");
    let mut q = p.clone();
    for s in &mut q.series {
        s.name.clear();
    }
    q.annotations.clear();
    for l in &mut q.hlines {
        l.label.clear();
    }
    q.x_range = Some(lay.ranges.0);
    q.y_range = Some(lay.ranges.1);
    assert_eq!(ink(&q.png_bytes().unwrap(), &legend), 0, "{}", p.title);
}

#[test]
fn band_is_one_polygon_per_sector() {
    let res = case2();
    for k in 0..2 {
        let l = &res.nominal.layouts[k];
        let (lo, hi) = res.bounds[k].cartesian(l);
        let s = output::band_series(l, &lo, &hi);
        assert_eq!(s.style, Style::Fill);
        let polys = s.polygons();
        assert_eq!(polys.len(), l.parts.len());
        for (poly, part) in polys.iter().zip(&l.parts) {
            assert_eq!(poly.len(), 2 * part.samples);
        }
    }
}

#[test]
fn envelopes_keep_upper_above_lower_in_every_sector() {
    let res = case2();
    for k in 0..2 {
        let l = &res.nominal.layouts[k];
        let b = &res.bounds[k];
        let (lo, hi) = b.cartesian(l);
        let (lower, upper) = output::envelopes(l, b);
        let mut swapped = 0;
        for j in 0..lo.len() {
            // A per-sample permutation of the two bounds…
            assert!(
                (lower[j] == lo[j] && upper[j] == hi[j])
                    || (lower[j] == hi[j] && upper[j] == lo[j])
            );
            // …with the upper one never below the lower one (to rounding
            // of r = r0 + ρ sin α / A: 1e-15 m).
            assert!(
                upper[j].1 >= lower[j].1 - 1e-15,
                "{k} {j}: {:?} {:?}",
                lower[j],
                upper[j]
            );
            swapped += usize::from(lower[j] == hi[j] && lo[j] != hi[j]);
        }
        // The valley sector (below r0) is where ρ max is the lower curve:
        // without the swap the labels would invert there.
        assert!(swapped > 100, "rotor {k}: {swapped} samples swapped");
    }
}

#[test]
fn clearance_line_only_on_the_hp_rotor_and_legends_clear() {
    let res = case2();
    let hp = output::band_plot(res, 0, "case 2: r_h");
    let lp = output::band_plot(res, 1, "case 2: r_l");
    assert_eq!(hp.hlines.len(), 1);
    assert!(lp.hlines.is_empty());
    assert_legend_clear(&hp);
    assert_legend_clear(&lp);
    for (i, part) in res.nominal.layouts[0].parts.iter().enumerate() {
        if part.above {
            assert_legend_clear(&output::polar_plot(res, 0, i));
        }
    }
}

#[test]
fn eta_is_plotted_against_speed() {
    let res = case2();
    // η of the surrogate against itself: zero, on the real layout.
    let eta = [0, 1].map(|k| {
        let b = &res.bounds[k];
        ism::eta(["r_h", "r_l"][k], b, &b.rho_lo, &b.rho_hi)
    });
    let p = output::eta_plot(res, &eta);
    assert!(p.x_label.contains("rad/s"));
    assert_eq!(p.series.len(), 4);
    for (i, s) in p.series.iter().enumerate() {
        let k = i / 2;
        let l = &res.nominal.layouts[k];
        let omega: Vec<f64> = l
            .curve_points(&res.nominal.rho[k])
            .iter()
            .map(|q| q.0)
            .collect();
        assert_eq!(s.points.len(), omega.len());
        for (pt, w) in s.points.iter().zip(&omega) {
            assert_eq!(pt.0, *w);
            assert_eq!(pt.1, 0.0);
        }
        let (lo, hi) = omega
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), w| {
                (a.min(*w), b.max(*w))
            });
        // The sweep range 0..1500 rad/s (not 0..8000 samples).
        assert!(
            lo >= -1e-9 && hi <= 1500.0 + 1e-9 && hi > 1400.0,
            "{lo} {hi}"
        );
    }
}

#[test]
fn ism_plots_name_bounds_by_amplitude_and_keep_legends_clear() {
    let res = case2();
    let ir = ism::run_ism(
        &res.space,
        &res.nominal,
        &UqSettings::default().sweep,
        &ism::IsmSettings {
            samples: 3,
            checkpoint: None,
            max_new: None,
        },
        &|_, _| {},
    )
    .unwrap();
    for k in 0..2 {
        let p = output::ism_plot(res, &ir, k, "case 2: ISM");
        let names: Vec<&str> = p.series.iter().map(|s| s.name.as_str()).collect();
        assert!(
            names.contains(&"surrogate lower bound") && names.contains(&"surrogate upper bound")
        );
        // Distinct styles: the two bounds differ in colour.
        let colour = |n: &str| p.series.iter().find(|s| s.name == n).unwrap().color;
        assert_ne!(
            colour("surrogate lower bound"),
            colour("surrogate upper bound")
        );
        assert_eq!(p.hlines.len(), usize::from(k == 0), "clearance on r_h only");
        assert_legend_clear(&p);
    }
}
