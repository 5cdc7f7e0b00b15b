//! Tests of the plot module (rendered pixels, layout, clipping); the
//! legend checks are shared with the figures' own tests.

use super::*;

fn decode(png_data: &[u8]) -> (u32, u32, Vec<u8>) {
    let dec = png::Decoder::new(std::io::Cursor::new(png_data));
    let mut reader = dec.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size().unwrap()];
    let info = reader.next_frame(&mut buf).unwrap();
    assert_eq!(info.color_type, png::ColorType::Rgb);
    buf.truncate(info.buffer_size());
    (info.width, info.height, buf)
}

/// Non-white pixels in rows y0..y1.
fn ink(rgb: &[u8], w: u32, y0: u32, y1: u32) -> usize {
    let row = 3 * w as usize;
    rgb[y0 as usize * row..y1 as usize * row]
        .chunks(3)
        .filter(|p| p != &[255, 255, 255])
        .count()
}

fn sample() -> LinePlot {
    let mut p = LinePlot::new("Sweep: HP amplitude", "ω₁ [rad/s]", "r [m]");
    let rh: Vec<(f64, f64)> = (0..=200)
        .map(|i| {
            let w = 700.0 + 3.0 * i as f64;
            (w, 3e-4 / (1.0 + ((w - 1000.0) / 60.0).powi(2)) + 2e-5)
        })
        .collect();
    p.series.push(Series::line("r_h", rh, Color::palette(0)));
    p.series.push(Series::dashed(
        "r_l",
        vec![
            (700.0, 1e-5),
            (1000.0, 1.5e-4),
            (f64::NAN, 0.0),
            (1300.0, 2e-5),
        ],
        Color::palette(1),
    ));
    p.series
        .push(Series::markers("folds", vec![(990.0, 2.9e-4)], Color::RED));
    p.hlines
        .push(RefLine::new(2.8e-4, "clearance δ", Color::GREY));
    p.vlines.push(RefLine::new(885.8, "886", Color::palette(2)));
    p.annotations
        .push(Annotation::new(990.0, 2.9e-4, "fold", Color::RED));
    p.legend = LegendPosition::UpperRight;
    p
}

#[test]
fn png_has_the_size_and_readable_text() {
    let p = sample();
    let (w, h, rgb) = decode(&p.png_bytes().unwrap());
    assert_eq!((w, h), (1000, 700));
    // The caption band (top 45 px) holds only the title text: glyphs
    // must have been rasterised from the bundled font.
    let with_title = ink(&rgb, w, 0, 45);
    let mut q = p.clone();
    q.title.clear();
    let (_, _, rgb2) = decode(&q.png_bytes().unwrap());
    let without = ink(&rgb2, w, 0, 45);
    assert!(with_title > 500 + without, "{with_title} vs {without}");
    if std::env::var_os("DUALRUB_PLOT_DEMO").is_some() {
        p.render_png(Path::new("/tmp/dualrub-plot-demo.png"))
            .unwrap();
        p.render_svg(Path::new("/tmp/dualrub-plot-demo.svg"))
            .unwrap();
    }
}

#[test]
fn svg_has_the_text_elements() {
    let svg = sample().svg_string().unwrap();
    assert!(svg.starts_with("<svg") && svg.trim_end().ends_with("</svg>"));
    for t in [
        "Sweep: HP amplitude",
        "ω₁ [rad/s]",
        "clearance δ",
        "r_h",
        "folds",
    ] {
        assert!(svg.contains(t), "{t}");
    }
    assert!(svg.contains("<text") && svg.contains("sans-serif"));
}

#[test]
fn files_are_written_atomically_or_not_at_all() {
    let dir = std::env::temp_dir().join(format!("dualrub-plot-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let p = sample();
    p.render_svg(&dir.join("a.svg")).unwrap();
    p.render_png(&dir.join("a.png")).unwrap();
    assert!(std::fs::metadata(dir.join("a.svg")).unwrap().len() > 1000);
    assert!(std::fs::metadata(dir.join("a.png")).unwrap().len() > 1000);
    // An invalid plot fails before writing.
    let mut bad = p.clone();
    bad.x_range = Some((1.0, 1.0));
    assert!(matches!(
        bad.render_png(&dir.join("b.png")),
        Err(HostError::Plot(_))
    ));
    assert!(bad.render_svg(&dir.join("b.svg")).is_err());
    bad.x_range = None;
    bad.size = (0, 10);
    assert!(bad.png_bytes().is_err());
    let mut names: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    assert_eq!(names, ["a.png", "a.svg"]);
    assert!(p.render_png(&dir.join("missing").join("c.png")).is_err());
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn empty_plot_renders() {
    let p = LinePlot::new("", "", "");
    assert_eq!(p.ranges().unwrap(), ((0.0, 1.0), (0.0, 1.0)));
    assert!(p.png_bytes().is_ok() && p.svg_string().is_ok());
}

#[test]
fn ranges() {
    assert_eq!(auto_range([1.0, 3.0].into_iter(), 0.5), (0.0, 4.0));
    assert_eq!(auto_range([f64::NAN, 2.0].into_iter(), 0.1), (1.8, 2.2));
    assert_eq!(auto_range([0.0].into_iter(), 0.1), (-1.0, 1.0));
    assert_eq!(auto_range(std::iter::empty(), 0.1), (0.0, 1.0));
}

#[test]
fn clipping() {
    let r = ((0.0, 10.0), (0.0, 10.0));
    // Leaves and re-enters: two runs with the crossing points.
    let runs = clip_polyline(&[(1.0, 1.0), (1.0, 20.0), (5.0, 20.0), (5.0, 5.0)], r);
    assert_eq!(
        runs,
        vec![vec![(1.0, 1.0), (1.0, 10.0)], vec![(5.0, 10.0), (5.0, 5.0)]]
    );
    // A segment crossing the whole rectangle.
    let runs = clip_polyline(&[(-5.0, 5.0), (15.0, 5.0)], r);
    assert_eq!(runs, vec![vec![(0.0, 5.0), (10.0, 5.0)]]);
    // NaN breaks a line; outside segments vanish.
    let runs = clip_polyline(
        &[
            (1.0, 1.0),
            (2.0, 2.0),
            (f64::NAN, 0.0),
            (3.0, 3.0),
            (4.0, 4.0),
        ],
        r,
    );
    assert_eq!(runs.len(), 2);
    assert!(clip_polyline(&[(20.0, 20.0), (30.0, 20.0)], r).is_empty());
    assert_eq!(clip_polyline(&[(2.0, 2.0)], r), vec![vec![(2.0, 2.0)]]);
}

#[test]
fn tick_labels() {
    assert_eq!(tick_label(1500.0, 3500.0), "1500");
    assert_eq!(tick_label(0.5, 3.0), "0.5");
    assert_eq!(tick_label(0.25, 0.9), "0.25");
    assert_eq!(tick_label(2.5e-4, 3e-4), "2.5e-4");
    assert_eq!(tick_label(1e-20, 3e-4), "0");
    assert_eq!(tick_label(2e6, 5e6), "2.0e6");
}

/// Pixels in `b` (shrunk by `inset`) that are neither white nor a light
/// neutral grey (the grid): curve, marker, fill or text ink.
pub(crate) fn ink_in_box(png_data: &[u8], b: &PixelBox, inset: i32) -> usize {
    let (w, h, rgb) = decode(png_data);
    let mut n = 0;
    for y in (b.y0 + inset).max(0)..(b.y1 - inset).min(h as i32) {
        for x in (b.x0 + inset).max(0)..(b.x1 - inset).min(w as i32) {
            let i = 3 * (y as usize * w as usize + x as usize);
            let (r, g, bl) = (rgb[i], rgb[i + 1], rgb[i + 2]);
            let grey = r.abs_diff(g) <= 2 && g.abs_diff(bl) <= 2 && r >= 195;
            if !grey {
                n += 1;
            }
        }
    }
    n
}

/// The plot drawn without its legend and labels, on the ranges of
/// `lay`: what the legend and labels would cover.
fn data_only(p: &LinePlot, lay: &Layout) -> Vec<u8> {
    let mut q = p.clone();
    for s in &mut q.series {
        s.name.clear();
    }
    q.annotations.clear();
    // Reference-line labels are placed around the legend; without one
    // they would take its place.
    for l in &mut q.hlines {
        l.label.clear();
    }
    q.x_range = Some(lay.ranges.0);
    q.y_range = Some(lay.ranges.1);
    assert_eq!(q.layout().unwrap().plot_area, lay.plot_area);
    q.png_bytes().unwrap()
}

/// Asserts, on rendered pixels, that the legend and labels of `p`
/// cover no data.
pub(crate) fn assert_legend_clear(p: &LinePlot) {
    let lay = p.layout().unwrap();
    let bare = data_only(p, &lay);
    if let Some(legend) = lay.legend {
        assert_eq!(ink_in_box(&bare, &legend, 2), 0, "{}: {legend:?}", p.title);
    }
    for place in lay.labels.iter().flatten() {
        assert_eq!(
            ink_in_box(&bare, &place.bbox, 1),
            0,
            "{}: {place:?}",
            p.title
        );
    }
}

#[test]
fn legend_and_labels_cover_no_data() {
    let p = sample();
    let lay = p.layout().unwrap();
    let legend = lay.legend.expect("named series give a legend");
    assert!(lay.plot_area.contains_box(&legend));
    let bare = data_only(&p, &lay);
    // Independent of the layout's geometry: the rendered data under
    // the legend box and under every label box is blank (2 px inset
    // for anti-aliased neighbours).
    assert_eq!(ink_in_box(&bare, &legend, 2), 0, "{legend:?}");
    for place in lay.labels.iter().flatten() {
        assert_eq!(ink_in_box(&bare, &place.bbox, 1), 0, "{place:?}");
    }
    // The legend itself is drawn where the layout says.
    let full = p.png_bytes().unwrap();
    assert!(ink_in_box(&full, &legend, 2) > 200);
}

#[test]
fn legend_moves_and_makes_room_when_corners_are_taken() {
    // Horizontal lines every 0.5 from 0 to 11: every corner of the
    // data range is covered, so the range must grow at the top until
    // an upper corner is free.
    let mut p = LinePlot::new("crowded", "x", "y");
    let mut hatch = Vec::new();
    for k in 0..=22 {
        hatch.extend([
            (0.0, 0.5 * k as f64),
            (100.0, 0.5 * k as f64),
            (f64::NAN, 0.0),
        ]);
    }
    p.series
        .push(Series::line("hatch", hatch, Color::palette(4)));
    let xs: Vec<f64> = (0..=100).map(|i| i as f64).collect();
    p.series.push(Series::line(
        "top",
        xs.iter().map(|&x| (x, 10.0 + 0.01 * x)).collect(),
        Color::palette(0),
    ));
    p.series.push(Series::line(
        "bottom",
        xs.iter().map(|&x| (x, 0.01 * x)).collect(),
        Color::palette(1),
    ));
    p.series.push(Series::line(
        "middle",
        xs.iter().map(|&x| (x, 5.0)).collect(),
        Color::palette(2),
    ));
    let lay = p.layout().unwrap();
    assert_eq!(lay.legend_hits, 0);
    assert!(
        lay.ranges.1 .1 > p.ranges().unwrap().1 .1,
        "{:?}",
        lay.ranges
    );
    let legend = lay.legend.unwrap();
    assert_eq!(ink_in_box(&data_only(&p, &lay), &legend, 2), 0);
    // Without headroom the range stays: the least-covered corner is
    // used and the count of what it covers is reported.
    p.y_range = Some((0.0, 11.0));
    p.headroom = false;
    let fixed = p.layout().unwrap();
    assert_eq!(fixed.ranges.1, (0.0, 11.0));
    assert!(fixed.legend_hits > 0);
    assert!(matches!(
        lay.legend_corner,
        Some(LegendPosition::UpperLeft | LegendPosition::UpperRight)
    ));
}

#[test]
fn png_lines_are_anti_aliased() {
    // One black diagonal: a supersampled line has intermediate greys
    // along its edges, an aliased one only black and white.
    let mut p = LinePlot::new("", "", "");
    p.series.push(Series::line(
        "",
        vec![(0.0, 0.0), (1.0, 0.37)],
        Color::BLACK,
    ));
    p.x_range = Some((0.0, 1.0));
    p.y_range = Some((0.0, 1.0));
    let lay = p.layout().unwrap();
    let (w, _, rgb) = decode(&p.png_bytes().unwrap());
    let a = lay.plot_area;
    let mut levels = std::collections::BTreeSet::new();
    for y in a.y0 + 5..a.y1 - 5 {
        for x in a.x0 + 5..a.x1 - 5 {
            let i = 3 * (y as usize * w as usize + x as usize);
            if rgb[i] < 150 {
                levels.insert(rgb[i]);
            }
        }
    }
    assert!(levels.len() >= 8, "{levels:?}");
}

#[test]
fn fills_are_polygons_clipped_to_the_plot() {
    let mut p = LinePlot::new("", "", "");
    // A steep band (a flank): one polygon, drawn solid.
    p.series.push(Series::fill(
        "band",
        vec![
            (0.4, 0.0),
            (0.45, 1.0),
            (0.55, 1.0),
            (0.5, 0.0),
            (f64::NAN, 0.0),
        ],
        Color::RED,
    ));
    p.x_range = Some((0.0, 1.0));
    p.y_range = Some((0.0, 0.5));
    assert_eq!(p.series[0].polygons().len(), 1);
    let lay = p.layout().unwrap();
    // The centre of the flank at y = 0.25 (edges at x = 0.4125 and
    // 0.5125) is solid red.
    let (px, py) = lay.to_pixel((0.4625, 0.25));
    let (w, _, rgb) = decode(&p.png_bytes().unwrap());
    let i = 3 * (py as usize * w as usize + px as usize);
    assert_eq!(&rgb[i..i + 3], &[214, 39, 40]);
    // Sutherland–Hodgman: a square half outside keeps the inside half.
    let c = layout::clip_polygon(
        &[(0.5, 0.5), (1.5, 0.5), (1.5, 1.5), (0.5, 1.5)],
        ((0.0, 1.0), (0.0, 1.0)),
    );
    let area: f64 = (0..c.len())
        .map(|i| {
            let (a, b) = (c[i], c[(i + 1) % c.len()]);
            a.0 * b.1 - b.0 * a.1
        })
        .sum::<f64>()
        / 2.0;
    assert!((area.abs() - 0.25).abs() < 1e-12, "{c:?}");
}

#[test]
fn figure_stacks_panels() {
    let mut f = Figure::new(sample());
    f.panels.push(sample());
    f.panels.push(sample());
    f.panels.push(sample());
    assert_eq!(f.size(), (1000, 700 + 2 * 460));
    let areas = f.areas();
    assert_eq!(areas.len(), 4);
    assert_eq!(areas[3], ((0, 700 + 460), (500, 460)));
    let (w, h, _) = decode(&f.png_bytes().unwrap());
    assert_eq!((w, h), f.size());
    assert!(
        f.svg_string()
            .unwrap()
            .matches("Sweep: HP amplitude")
            .count()
            == 4
    );
}
