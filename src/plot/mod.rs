//! Publication plots with plotters (SVG, no system fonts needed): points with error bars,
//! disks as circles and polygons as markers of their own shape, filled or open, lines solid
//! or dashed, linear or logarithmic y. Sized for a journal column: 480 px print 3.4 in wide
//! (see [`print_size`]), and every text is at least [`MIN_FONT_PX`] px, 8 pt at that size.
//! Legends sit in a strip below the axes, never on the data.

mod chart;

use plotters::prelude::*;

/// A marker drawn at every point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Marker {
    /// No marker.
    None,
    /// A circle (disks).
    Circle,
    /// A regular polygon with this many sides, one vertex up (polygons).
    Polygon(u32),
}

/// How points are joined.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Line {
    /// Not joined.
    None,
    /// A solid line.
    Solid,
    /// A dashed (dotted-looking) line.
    Dashed,
}

/// The distance between tick labels plotters puts on a linear axis over `range` with at most
/// `max` labels: the finest step of its 1-2-5 ladder whose labels, aligned on multiples of
/// the step, number at most `max`.
pub fn tick_step(range: (f64, f64), max: usize) -> f64 {
    let (lo, hi) = (range.0.min(range.1), range.0.max(range.1));
    let r = hi - lo;
    if r.is_nan() || r <= f64::EPSILON || max == 0 {
        return 1.0;
    }
    let rem = |a: f64, b: f64| {
        let x = a - (a / b).floor() * b;
        if (x - b).abs() < f64::EPSILON { 0.0 } else { x }
    };
    let mut scale = 10f64.powf(r.log10().floor());
    if 1 + (r / scale).floor() as usize > max {
        scale *= 10.0;
    }
    loop {
        let old = scale;
        for nxt in [2.0, 5.0, 10.0] {
            let step = old / nxt;
            let mut left = lo - rem(lo, step);
            if left < lo {
                left += step;
            }
            let right = hi - rem(hi, step);
            if (1.0 + (right - left) / step).round() as usize > max {
                return scale;
            }
            scale = step;
        }
        scale = old / 10.0;
    }
}

/// Labels of one linear axis printed with one number of decimals, the fewest that tell its
/// ticks apart (so `0.80` stands beside `0.78`, not `0.8`).
pub fn tick_formatter(range: (f64, f64), max: usize) -> impl Fn(&f64) -> String {
    let step = tick_step(range, max);
    // Nudged so that 0.01, whose logarithm is a hair below -2, keeps two decimals.
    let decimals = (-(step.log10() + 1e-9).floor()).max(0.0) as usize;
    move |x: &f64| {
        let s = format!("{:.*}", decimals, x);
        if s.starts_with('-') && s[1..].chars().all(|c| c == '0' || c == '.') {
            s[1..].to_string()
        } else {
            s
        }
    }
}

/// Labels of a logarithmic axis: powers of ten as `100`, `1`, `0.01`.
fn log_tick(y: f64) -> String {
    if y >= 1.0 {
        format!("{y:.0}")
    } else {
        let decimals = (-(y.log10() + 1e-9).floor()).max(0.0) as usize;
        format!("{:.*}", decimals, y)
    }
}

/// Tick labels on a y axis (plotters' default).
const Y_TICKS: usize = 11;

/// One data series.
#[derive(Clone, Debug)]
pub struct SeriesSpec {
    /// Legend text (empty: no legend entry).
    pub label: String,
    /// Points (x, y, error on y; 0 for none).
    pub points: Vec<(f64, f64, f64)>,
    /// Marker shape.
    pub marker: Marker,
    /// Filled (true) or open marker.
    pub filled: bool,
    /// Line style.
    pub line: Line,
    /// Colour, as RGB.
    pub color: (u8, u8, u8),
}

/// A whole plot.
#[derive(Clone, Debug)]
pub struct PlotSpec {
    /// Caption above the plot (empty: none).
    pub title: String,
    /// x axis label.
    pub x_label: String,
    /// y axis label.
    pub y_label: String,
    /// Logarithmic y axis.
    pub log_y: bool,
    /// The series.
    pub series: Vec<SeriesSpec>,
    /// Size in pixels (480 x 360 is a journal column, see [`print_size`]); a legend, when
    /// the series have labels, takes a strip at the bottom, below the axes and the data.
    pub size: (u32, u32),
    /// Text placed at data coordinates (x, y), just right of the point (labels of points).
    pub annotations: Vec<(f64, f64, String)>,
    /// Label x ticks at or beyond this value "∞" (disks plotted at the right end of an
    /// axis of polygon orders).
    pub x_infinity: Option<f64>,
    /// The y values cannot be negative (an absolute value): the axis stops at 0 however far
    /// the error bars reach below it.
    pub y_nonnegative: bool,
}

/// Colours of successive series (colour-blind friendly).
pub const PALETTE: [(u8, u8, u8); 8] = [
    (0, 114, 178),
    (213, 94, 0),
    (0, 158, 115),
    (204, 121, 167),
    (86, 180, 233),
    (230, 159, 0),
    (0, 0, 0),
    (240, 228, 66),
];

/// Fraction of the x range added on the right of a plot with annotations, so that a point
/// label at the right end is not clipped.
const ANNOTATION_ROOM: f64 = 0.22;

/// Anchors of [`sequential`]: viridis at 0, 1/4, 1/2, 3/4 and 1 (its yellow end darkened to
/// stay readable on white).
const SEQUENTIAL: [(f64, f64, f64); 5] = [
    (68.0, 1.0, 84.0),
    (59.0, 82.0, 139.0),
    (33.0, 145.0, 140.0),
    (94.0, 201.0, 98.0),
    (190.0, 190.0, 30.0),
];

/// The colour at `t` in [0, 1] of a sequential map (dark violet through teal to yellow-green),
/// for curves ordered along one parameter, such as the number of sides: neighbours in the
/// parameter get neighbouring colours, and no two curves share one.
pub fn sequential(t: f64) -> (u8, u8, u8) {
    let t = t.clamp(0.0, 1.0) * (SEQUENTIAL.len() - 1) as f64;
    let k = (t.floor() as usize).min(SEQUENTIAL.len() - 2);
    let f = t - k as f64;
    let (a, b) = (SEQUENTIAL[k], SEQUENTIAL[k + 1]);
    let mix = |x: f64, y: f64| (x + (y - x) * f).round() as u8;
    (mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
}

fn bounds(spec: &PlotSpec) -> ((f64, f64), (f64, f64)) {
    let pts = spec
        .series
        .iter()
        .flat_map(|s| s.points.iter())
        .filter(|p| p.0.is_finite() && p.1.is_finite());
    let (mut x0, mut x1, mut y0, mut y1) = (
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
    );
    for &(x, y, e) in pts {
        if spec.log_y && y <= 0.0 {
            continue;
        }
        x0 = x0.min(x);
        x1 = x1.max(x);
        y0 = y0.min(if spec.log_y { y } else { y - e });
        y1 = y1.max(y + e);
    }
    if !x0.is_finite() {
        return ((0.0, 1.0), (0.0, 1.0));
    }
    let pad = |a: f64, b: f64, f: f64| {
        let d = if b > a {
            (b - a) * f
        } else {
            a.abs().max(1.0) * 0.05
        };
        (a - d, b + d)
    };
    let mut xr = pad(x0, x1, 0.05);
    if !spec.annotations.is_empty() {
        // Room on the right for the labels of the rightmost points.
        xr.1 += (xr.1 - xr.0) * ANNOTATION_ROOM;
    }
    let yr = if spec.log_y {
        // From the power of ten at or below half the lowest point, so that the axis has a
        // labelled tick under the data (plotters labels powers of ten first).
        (10f64.powf((y0 / 2.0).log10().floor()), y1 * 2.0)
    } else {
        let (a, b) = pad(y0, y1, 0.08);
        (if spec.y_nonnegative { a.max(0.0) } else { a }, b)
    };
    (xr, yr)
}

/// The outline of marker `m`, `r` px from its centre to a vertex, point up (pixels, y down).
fn marker_points(m: Marker, r: f64) -> Vec<(i32, i32)> {
    match m {
        Marker::Polygon(n) => (0..=n)
            .map(|k| {
                let a = std::f64::consts::FRAC_PI_2 + std::f64::consts::TAU * k as f64 / n as f64;
                ((r * a.cos()).round() as i32, (-r * a.sin()).round() as i32)
            })
            .collect(),
        _ => Vec::new(),
    }
}

/// Pixels per inch at print size: 480 px make a 3.4 in journal column.
pub const PX_PER_INCH: f64 = 480.0 / 3.4;
/// The widest print size (a full page's text width), inches.
pub const PAGE_WIDTH_IN: f64 = 7.0;
/// The smallest text, in pixels: 8 pt at [`PX_PER_INCH`].
pub const MIN_FONT_PX: f64 = 8.0 / 72.0 * PX_PER_INCH;
/// The size plotters is asked for, giving [`MIN_FONT_PX`] once it scales fonts by 0.806.
const TICK_FONT: f64 = 20.0;
const DESC_FONT: f64 = 21.0;
const CAPTION_FONT: f64 = 21.0;
/// Legend text size (px, written as is).
const LEGEND_FONT: f64 = 16.0;
const LEGEND_ROW: f64 = 22.0;

/// Sets an SVG document's printed size: its root `width` and `height` become inches at
/// [`PX_PER_INCH`] (at most [`PAGE_WIDTH_IN`] wide, scaled down to fit), its drawing units
/// stay (a `viewBox` is added when missing).
pub fn print_size(svg: &str) -> String {
    let Some(start) = svg.find("<svg") else {
        return svg.to_string();
    };
    let end = start + svg[start..].find('>').unwrap_or(0);
    let head = &svg[start..end];
    let num = |name: &str| -> Option<f64> {
        let pat = format!(" {name}=\"");
        let i = head.find(&pat)? + pat.len();
        head[i..].split('"').next()?.parse().ok()
    };
    let (Some(w), Some(h)) = (num("width"), num("height")) else {
        return svg.to_string();
    };
    let scale = (1.0 / PX_PER_INCH).min(PAGE_WIDTH_IN / w);
    let mut new_head = strip_attr(&strip_attr(head, "width"), "height");
    if !new_head.contains("viewBox") {
        new_head.push_str(&format!(" viewBox=\"0 0 {w} {h}\""));
    }
    new_head.push_str(&format!(
        " width=\"{:.3}in\" height=\"{:.3}in\"",
        w * scale,
        h * scale
    ));
    format!("{}{new_head}{}", &svg[..start], &svg[end..])
}

fn xml_escape(t: &str) -> String {
    t.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

fn rgb(c: (u8, u8, u8)) -> String {
    format!("rgb({},{},{})", c.0, c.1, c.2)
}

/// Height of the legend strip of `spec` at width `w` (0 without labels), and its columns.
fn legend_layout(spec: &PlotSpec, w: f64) -> (f64, usize, f64) {
    let labels: Vec<&SeriesSpec> = spec.series.iter().filter(|s| !s.label.is_empty()).collect();
    if labels.is_empty() {
        return (0.0, 1, w);
    }
    let longest = labels
        .iter()
        .map(|s| s.label.chars().count())
        .max()
        .unwrap_or(0);
    let entry = 34.0 + longest as f64 * LEGEND_FONT * 0.56 + 14.0;
    let cols = (((w - 16.0) / entry).floor() as usize).clamp(1, labels.len());
    let rows = labels.len().div_ceil(cols);
    (rows as f64 * LEGEND_ROW + 10.0, cols, entry)
}

/// The legend of `spec` as SVG elements in a strip whose top is at `y0`, in a group of class
/// `legend`.
fn legend_svg(spec: &PlotSpec, y0: f64, cols: usize, entry: f64) -> String {
    let mut g = String::from("<g class=\"legend\">\n");
    for (k, s) in spec
        .series
        .iter()
        .filter(|s| !s.label.is_empty())
        .enumerate()
    {
        let x = 10.0 + (k % cols) as f64 * entry;
        let y = y0 + 6.0 + (k / cols) as f64 * LEGEND_ROW + LEGEND_ROW / 2.0;
        let c = rgb(s.color);
        match s.line {
            Line::Solid => g.push_str(&format!(
                "<line x1=\"{x}\" y1=\"{y}\" x2=\"{}\" y2=\"{y}\" stroke=\"{c}\" stroke-width=\"1.5\"/>\n",
                x + 26.0
            )),
            Line::Dashed => g.push_str(&format!(
                "<line x1=\"{x}\" y1=\"{y}\" x2=\"{}\" y2=\"{y}\" stroke=\"{c}\" stroke-width=\"2\" stroke-dasharray=\"6 4\"/>\n",
                x + 26.0
            )),
            Line::None => {}
        }
        let (fill, cx) = (if s.filled { c.clone() } else { "none".into() }, x + 13.0);
        match s.marker {
            Marker::None => {}
            Marker::Circle => g.push_str(&format!(
                "<circle cx=\"{cx}\" cy=\"{y}\" r=\"4.5\" fill=\"{fill}\" stroke=\"{c}\"/>\n"
            )),
            Marker::Polygon(_) => {
                let pts: Vec<String> = marker_points(s.marker, 5.5)
                    .iter()
                    .map(|(px, py)| format!("{},{}", cx + *px as f64, y + *py as f64))
                    .collect();
                g.push_str(&format!(
                    "<polygon points=\"{}\" fill=\"{fill}\" stroke=\"{c}\"/>\n",
                    pts.join(" ")
                ));
            }
        }
        g.push_str(&format!(
            "<text x=\"{}\" y=\"{y}\" dy=\"0.35em\" font-family=\"sans-serif\" font-size=\"{LEGEND_FONT}\">{}</text>\n",
            x + 34.0,
            xml_escape(&s.label)
        ));
    }
    g.push_str("</g>\n");
    g
}

/// The legend of `spec`'s labelled series alone, as a strip `w` pixels wide whose top is at
/// `y0`: its height and its SVG elements. For composites whose panels share one legend.
pub fn legend_strip(spec: &PlotSpec, w: f64, y0: f64) -> (f64, String) {
    let (h, cols, entry) = legend_layout(spec, w);
    (h, legend_svg(spec, y0, cols, entry))
}

/// Renders `spec` to SVG text: the axes and data from plotters, the legend in a strip below.
pub fn svg(spec: &PlotSpec) -> String {
    let (w, h) = (spec.size.0 as f64, spec.size.1 as f64);
    let (strip, cols, entry) = legend_layout(spec, w);
    let plot_h = (h - strip).max(h * 0.5).round() as u32;
    let mut buf = String::new();
    {
        let root = SVGBackend::with_string(&mut buf, (spec.size.0, plot_h)).into_drawing_area();
        let _ = chart::draw(&root, spec);
        let _ = root.present();
    }
    if strip == 0.0 {
        return buf;
    }
    let total = plot_h as f64 + strip;
    let doc = compose(
        (spec.size.0, total.round() as u32),
        &[(0.0, 0.0, w, plot_h as f64, buf)],
        &[],
    );
    with_extra(&doc, &legend_svg(spec, plot_h as f64, cols, entry))
}

/// A scale bar: a line `len` px long from (x, y) with `label` above it, in a group of class
/// `scale-bar` (added to a composed figure with [`with_extra`]).
pub fn scale_bar(x: f64, y: f64, len: f64, label: &str) -> String {
    format!(
        "<g class=\"scale-bar\"><line x1=\"{x}\" y1=\"{y}\" x2=\"{}\" y2=\"{y}\" stroke=\"black\" stroke-width=\"3\"/><text x=\"{}\" y=\"{}\" font-family=\"sans-serif\" font-size=\"{LEGEND_FONT}\">{}</text></g>\n",
        x + len,
        x + len + 6.0,
        y + 5.0,
        xml_escape(label)
    )
}

/// `doc` with the SVG elements `extra` added on top, before its closing tag.
pub fn with_extra(doc: &str, extra: &str) -> String {
    let mut out = doc.to_string();
    let tail = out.rfind("</svg>").unwrap_or(out.len());
    out.insert_str(tail, extra);
    out
}

/// One SVG document placed in a composed figure: x, y, width, height (pixels), and the
/// document.
pub type Placed = (f64, f64, f64, f64, String);

/// Places several SVG documents side by side (or at given offsets) in one SVG.
pub fn compose(size: (u32, u32), parts: &[Placed], labels: &[(f64, f64, String)]) -> String {
    let mut s = format!(
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{}\" height=\"{}\" viewBox=\"0 0 {} {}\">\n<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n",
        size.0, size.1, size.0, size.1
    );
    for (x, y, w, h, inner) in parts {
        // Nest the inner document, resized to w x h at (x, y).
        let body = inner.trim_start_matches(|c| c != '<');
        let body = body
            .strip_prefix("<?xml version=\"1.0\" encoding=\"UTF-8\"?>")
            .unwrap_or(body)
            .trim_start();
        let open_end = body.find('>').unwrap_or(0);
        let head = &body[..open_end];
        let rest = &body[open_end..];
        let head = strip_attr(&strip_attr(head, "width"), "height");
        s.push_str(&format!(
            "{head} x=\"{x}\" y=\"{y}\" width=\"{w}\" height=\"{h}\"{rest}\n"
        ));
    }
    for (x, y, t) in labels {
        s.push_str(&format!(
            "<text x=\"{x}\" y=\"{y}\" font-family=\"sans-serif\" font-size=\"17\" font-weight=\"bold\">{}</text>\n",
            xml_escape(t)
        ));
    }
    s.push_str("</svg>\n");
    s
}

fn strip_attr(head: &str, name: &str) -> String {
    let pat = format!(" {name}=\"");
    match head.find(&pat) {
        Some(i) => {
            let after = &head[i + pat.len()..];
            let end = after.find('"').map_or(after.len(), |e| e + 1);
            format!("{}{}", &head[..i], &after[end..])
        }
        None => head.to_string(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use plotters::coord::ranged1d::Ranged;
    use plotters::coord::types::RangedCoordf64;
    use rand::{RngExt, SeedableRng};

    #[test]
    fn the_tick_step_is_the_one_plotters_draws() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        for _ in 0..2000 {
            let lo: f64 = rng.random_range(-5.0..5.0) * 10f64.powi(rng.random_range(-3..3));
            let width: f64 = rng.random_range(0.01..10.0) * 10f64.powi(rng.random_range(-3..3));
            let max = rng.random_range(2..14);
            let axis: RangedCoordf64 = (lo..lo + width).into();
            let keys = axis.key_points(max);
            if keys.len() < 2 {
                continue;
            }
            let drawn = keys[1] - keys[0];
            let ours = tick_step((lo, lo + width), max);
            assert!(
                (drawn - ours).abs() <= 1e-9 * ours,
                "range {lo}..{} max {max}: plotters {drawn}, ours {ours}",
                lo + width
            );
        }
    }

    #[test]
    fn one_axis_prints_every_label_with_the_same_decimals() {
        let f = tick_formatter((0.7, 0.82), 11);
        assert_eq!(tick_step((0.7, 0.82), 11), 0.02);
        assert_eq!(f(&0.78), "0.78");
        assert_eq!(f(&0.8), "0.80");
        let g = tick_formatter((0.0, 100.0), 6);
        assert_eq!(g(&20.0), "20");
        let h = tick_formatter((-0.003, 0.01), 11);
        assert_eq!(h(&-0.0), "0.000");
        assert_eq!(h(&0.005), "0.005");
        assert_eq!(log_tick(100.0), "100");
        assert_eq!(log_tick(0.01), "0.01");
        assert_eq!(log_tick(1.0), "1");
    }

    #[test]
    fn the_sequential_map_runs_from_its_first_anchor_to_its_last_without_repeats() {
        assert_eq!(sequential(0.0), (68, 1, 84));
        assert_eq!(sequential(1.0), (190, 190, 30));
        assert_eq!(sequential(-1.0), sequential(0.0));
        let colours: std::collections::BTreeSet<_> =
            (0..15).map(|k| sequential(f64::from(k) / 14.0)).collect();
        assert_eq!(colours.len(), 15, "fifteen orders, fifteen colours");
    }

    #[test]
    fn axes_keep_absolute_values_above_zero_a_log_tick_under_the_data_and_room_for_labels() {
        let spec = |pts: Vec<(f64, f64, f64)>, log_y: bool| PlotSpec {
            title: String::new(),
            x_label: String::new(),
            y_label: String::new(),
            log_y,
            series: vec![SeriesSpec {
                label: String::new(),
                points: pts,
                marker: Marker::Circle,
                filled: true,
                line: Line::None,
                color: PALETTE[0],
            }],
            size: (480, 360),
            annotations: Vec::new(),
            x_infinity: None,
            y_nonnegative: false,
        };
        // |phi - phi0| with error bars reaching below zero.
        let mut abs = spec(vec![(1.0, 0.001, 0.003), (2.0, 0.01, 0.001)], false);
        assert!(bounds(&abs).1.0 < 0.0);
        abs.y_nonnegative = true;
        assert_eq!(bounds(&abs).1.0, 0.0);
        // Times of 3 to 4.5 ms: the axis reaches down to 1, a labelled power of ten.
        let ms = spec(vec![(0.01, 3.0, 0.0), (0.1, 4.5, 0.0)], true);
        assert_eq!(bounds(&ms).1.0, 1.0);
        let ns = spec(vec![(2.0, 0.003, 0.0), (3.0, 50.0, 0.0)], true);
        assert!((bounds(&ns).1.0 - 0.001).abs() < 1e-15);
        // A label at the rightmost point gets room.
        let mut lab = spec(vec![(0.0, 1.0, 0.0), (10.0, 2.0, 0.0)], false);
        let plain = bounds(&lab).0.1;
        lab.annotations.push((10.0, 2.0, " δ = 0.005".into()));
        assert!(bounds(&lab).0.1 > plain + 2.0);
    }
}
