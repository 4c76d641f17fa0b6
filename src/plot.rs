//! Publication plots with plotters (SVG, no system fonts needed): points with error bars,
//! disks as circles and polygons as markers of their own shape, filled or open, lines solid
//! or dashed, linear or logarithmic y. Sized for a journal column (about 3.4 in at 140 dpi).

use plotters::coord::Shift;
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

/// Where a plot's legend goes (always on the right).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Legend {
    /// Upper right.
    #[default]
    Upper,
    /// Middle right.
    Middle,
    /// Lower right.
    Lower,
}

/// A tick label: at most three decimals, trailing zeros dropped.
fn tick(x: f64) -> String {
    let s = format!("{x:.3}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" { "0".into() } else { s.to_string() }
}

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
    /// Size in pixels.
    pub size: (u32, u32),
    /// Where the legend goes.
    pub legend: Legend,
    /// Label x ticks at or beyond this value "∞" (disks plotted at the right end of an
    /// axis of polygon orders).
    pub x_infinity: Option<f64>,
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
    let xr = pad(x0, x1, 0.05);
    let yr = if spec.log_y {
        (y0 / 2.0, y1 * 2.0)
    } else {
        pad(y0, y1, 0.08)
    };
    (xr, yr)
}

fn err<E: std::fmt::Display>(e: E) -> String {
    e.to_string()
}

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

/// Renders `spec` to SVG text.
pub fn svg(spec: &PlotSpec) -> String {
    let mut buf = String::new();
    {
        let root = SVGBackend::with_string(&mut buf, spec.size).into_drawing_area();
        let _ = draw(&root, spec);
        let _ = root.present();
    }
    buf
}

fn draw(root: &DrawingArea<SVGBackend, Shift>, spec: &PlotSpec) -> Result<(), String> {
    root.fill(&WHITE).map_err(err)?;
    let ((x0, x1), (y0, y1)) = bounds(spec);
    let mut cb = ChartBuilder::on(root);
    cb.margin(8)
        .margin_right(22)
        .x_label_area_size(38)
        .y_label_area_size(58);
    if !spec.title.is_empty() {
        cb.caption(&spec.title, ("sans-serif", 15));
    }
    if spec.log_y {
        let mut chart = cb
            .build_cartesian_2d(x0..x1, (y0..y1).log_scale())
            .map_err(err)?;
        chart
            .configure_mesh()
            .disable_mesh()
            .x_label_formatter(&|x: &f64| tick(*x))
            .x_desc(&spec.x_label)
            .y_desc(&spec.y_label)
            .label_style(("sans-serif", 12))
            .axis_desc_style(("sans-serif", 14))
            .draw()
            .map_err(err)?;
        draw_all(&mut chart, spec).map_err(err)?;
    } else {
        let mut chart = cb.build_cartesian_2d(x0..x1, y0..y1).map_err(err)?;
        let inf = spec.x_infinity;
        let fmt_x = move |x: &f64| match inf {
            Some(i) if *x >= i - 1e-9 => "∞".to_string(),
            _ => tick(*x),
        };
        chart
            .configure_mesh()
            .disable_mesh()
            .x_label_formatter(&fmt_x)
            .y_label_formatter(&|y: &f64| tick(*y))
            .x_desc(&spec.x_label)
            .y_desc(&spec.y_label)
            .label_style(("sans-serif", 12))
            .axis_desc_style(("sans-serif", 14))
            .draw()
            .map_err(err)?;
        draw_all(&mut chart, spec).map_err(err)?;
    }
    Ok(())
}

fn draw_all<'a, Y>(
    chart: &mut ChartContext<
        'a,
        SVGBackend<'a>,
        Cartesian2d<plotters::coord::types::RangedCoordf64, Y>,
    >,
    spec: &PlotSpec,
) -> Result<(), String>
where
    Y: Ranged<ValueType = f64> + plotters::coord::ranged1d::ValueFormatter<f64>,
{
    let mut any_label = false;
    for s in &spec.series {
        let c = RGBColor(s.color.0, s.color.1, s.color.2);
        let pts: Vec<(f64, f64, f64)> = s
            .points
            .iter()
            .copied()
            .filter(|p| p.0.is_finite() && p.1.is_finite() && (!spec.log_y || p.1 > 0.0))
            .collect();
        let line: Vec<(f64, f64)> = pts.iter().map(|p| (p.0, p.1)).collect();
        match s.line {
            Line::Solid => {
                chart
                    .draw_series(LineSeries::new(line.clone(), c.stroke_width(1)))
                    .map_err(err)?;
            }
            Line::Dashed => {
                chart
                    .draw_series(DashedLineSeries::new(line.clone(), 6, 4, c.stroke_width(2)))
                    .map_err(err)?;
            }
            Line::None => {}
        }
        for &(x, y, e) in &pts {
            if e > 0.0 {
                let lo = if spec.log_y {
                    (y - e).max(y * 1e-3)
                } else {
                    y - e
                };
                chart
                    .draw_series(std::iter::once(ErrorBar::new_vertical(
                        x,
                        lo,
                        y,
                        y + e,
                        c.stroke_width(1),
                        6,
                    )))
                    .map_err(err)?;
            }
        }
        let style = if s.filled {
            c.filled()
        } else {
            c.stroke_width(1)
        };
        let label_style = style;
        let marker = s.marker;
        let anno = match marker {
            Marker::None => {
                let a = chart
                    .draw_series(std::iter::empty::<Circle<(f64, f64), i32>>())
                    .map_err(err)?;
                let col = c;
                if s.line == Line::Dashed {
                    a.legend(move |(x, y)| {
                        PathElement::new(vec![(x - 8, y), (x + 8, y)], col.stroke_width(2))
                    })
                } else {
                    a.legend(move |(x, y)| {
                        PathElement::new(vec![(x - 8, y), (x + 8, y)], col.stroke_width(1))
                    })
                }
            }
            Marker::Circle => chart
                .draw_series(pts.iter().map(|&(x, y, _)| Circle::new((x, y), 4, style)))
                .map_err(err)?
                .legend(move |(x, y)| Circle::new((x, y), 4, label_style)),
            Marker::Polygon(_) => {
                let shape = marker_points(marker, 5.0);
                let sh = shape.clone();
                if s.filled {
                    chart
                        .draw_series(pts.iter().map(|&(x, y, _)| {
                            EmptyElement::at((x, y)) + Polygon::new(shape.clone(), style)
                        }))
                        .map_err(err)?
                        .legend(move |(x, y)| {
                            EmptyElement::at((x, y)) + Polygon::new(sh.clone(), label_style)
                        })
                } else {
                    chart
                        .draw_series(pts.iter().map(|&(x, y, _)| {
                            EmptyElement::at((x, y)) + PathElement::new(shape.clone(), style)
                        }))
                        .map_err(err)?
                        .legend(move |(x, y)| {
                            EmptyElement::at((x, y)) + PathElement::new(sh.clone(), label_style)
                        })
                }
            }
        };
        if !s.label.is_empty() {
            anno.label(s.label.clone());
            any_label = true;
        }
    }
    if any_label {
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .label_font(("sans-serif", 11))
            .position(match spec.legend {
                Legend::Upper => SeriesLabelPosition::UpperRight,
                Legend::Middle => SeriesLabelPosition::MiddleRight,
                Legend::Lower => SeriesLabelPosition::LowerRight,
            })
            .draw()
            .map_err(err)?;
    }
    Ok(())
}

/// Places several SVG documents side by side (or at given offsets) in one SVG.
pub fn compose(
    size: (u32, u32),
    parts: &[(f64, f64, f64, f64, String)],
    labels: &[(f64, f64, String)],
) -> String {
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
            "<text x=\"{x}\" y=\"{y}\" font-family=\"sans-serif\" font-size=\"14\" font-weight=\"bold\">{t}</text>\n"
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
