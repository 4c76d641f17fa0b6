//! The chart of a plot: axes, ticks and the series' lines, error bars and markers, drawn by
//! plotters.

use super::*;
use plotters::coord::Shift;

/// A plotters error as text.
fn err<E: std::fmt::Display>(e: E) -> String {
    e.to_string()
}

/// The axes and data of `spec` on `root` (the legend is drawn apart, by [`super::legend_svg`]).
pub(super) fn draw(root: &DrawingArea<SVGBackend, Shift>, spec: &PlotSpec) -> Result<(), String> {
    root.fill(&WHITE).map_err(err)?;
    let ((x0, x1), (y0, y1)) = bounds(spec);
    let mut cb = ChartBuilder::on(root);
    cb.margin(8)
        .margin_right(22)
        .x_label_area_size(50)
        .y_label_area_size(76);
    if !spec.title.is_empty() {
        cb.caption(&spec.title, ("sans-serif", CAPTION_FONT));
    }
    let x_fmt = tick_formatter((x0, x1), x_ticks(spec));
    if spec.log_y {
        let mut chart = cb
            .build_cartesian_2d(x0..x1, (y0..y1).log_scale())
            .map_err(err)?;
        chart
            .configure_mesh()
            .disable_mesh()
            .x_labels(x_ticks(spec))
            .x_label_formatter(&x_fmt)
            .y_label_formatter(&|y: &f64| log_tick(*y))
            .x_desc(&spec.x_label)
            .y_desc(&spec.y_label)
            .label_style(("sans-serif", TICK_FONT))
            .axis_desc_style(("sans-serif", DESC_FONT))
            .draw()
            .map_err(err)?;
        draw_all(&mut chart, spec).map_err(err)?;
    } else {
        let mut chart = cb.build_cartesian_2d(x0..x1, y0..y1).map_err(err)?;
        let inf = spec.x_infinity;
        let fmt_x = move |x: &f64| match inf {
            Some(i) if *x >= i - 1e-9 => "∞".to_string(),
            _ => x_fmt(x),
        };
        let y_fmt = tick_formatter((y0, y1), Y_TICKS);
        chart
            .configure_mesh()
            .disable_mesh()
            .x_labels(x_ticks(spec))
            .x_label_formatter(&fmt_x)
            .y_labels(Y_TICKS)
            .y_label_formatter(&y_fmt)
            .x_desc(&spec.x_label)
            .y_desc(&spec.y_label)
            .label_style(("sans-serif", TICK_FONT))
            .axis_desc_style(("sans-serif", DESC_FONT))
            .draw()
            .map_err(err)?;
        draw_all(&mut chart, spec).map_err(err)?;
    }
    Ok(())
}

/// At most one x tick label per [`X_TICK_PX`] pixels of the plot's width, so that labels as
/// long as `0.025` at the tick font do not run into each other.
fn x_ticks(spec: &PlotSpec) -> usize {
    (spec.size.0 / X_TICK_PX).max(2) as usize
}

/// Pixels of plot width per x tick label (see [`x_ticks`]).
const X_TICK_PX: u32 = 80;

fn draw_all<Y: YAxis>(chart: &mut Chart<'_, Y>, spec: &PlotSpec) -> Result<(), String> {
    for s in &spec.series {
        let c = RGBColor(s.color.0, s.color.1, s.color.2);
        let pts: Vec<(f64, f64, f64)> = s
            .points
            .iter()
            .copied()
            .filter(|p| p.0.is_finite() && p.1.is_finite() && (!spec.log_y || p.1 > 0.0))
            .collect();
        draw_line(chart, s.line, &pts, c)?;
        draw_error_bars(chart, spec, &pts, c)?;
        draw_markers(chart, s, &pts, c)?;
    }
    for (x, y, t) in &spec.annotations {
        chart
            .draw_series(std::iter::once(Text::new(
                t.clone(),
                (*x, *y),
                ("sans-serif", TICK_FONT).into_font(),
            )))
            .map_err(err)?;
    }
    Ok(())
}

/// The chart type [`draw_all`] and its helpers draw on.
/// The y axes a chart is drawn on: linear or logarithmic, over `f64` values.
trait YAxis: Ranged<ValueType = f64> + plotters::coord::ranged1d::ValueFormatter<f64> {}
impl<T: Ranged<ValueType = f64> + plotters::coord::ranged1d::ValueFormatter<f64>> YAxis for T {}

type Chart<'a, Y> =
    ChartContext<'a, SVGBackend<'a>, Cartesian2d<plotters::coord::types::RangedCoordf64, Y>>;

/// A series' line through its points `pts` (x, y, error), in colour `c`.
fn draw_line<Y: YAxis>(
    chart: &mut Chart<'_, Y>,
    line: Line,
    pts: &[(f64, f64, f64)],
    c: RGBColor,
) -> Result<(), String> {
    let line_pts = pts.iter().map(|p| (p.0, p.1));
    match line {
        Line::Solid => {
            chart
                .draw_series(LineSeries::new(line_pts, c.stroke_width(1)))
                .map_err(err)?;
        }
        Line::Dashed => {
            chart
                .draw_series(DashedLineSeries::new(line_pts, 6, 4, c.stroke_width(2)))
                .map_err(err)?;
        }
        Line::None => {}
    }
    Ok(())
}

/// The error bars of the points `pts` (x, y, error) with an error, in colour `c`: clipped
/// at 0 on a non-negative axis, and at a thousandth of the value on a logarithmic one.
fn draw_error_bars<Y: YAxis>(
    chart: &mut Chart<'_, Y>,
    spec: &PlotSpec,
    pts: &[(f64, f64, f64)],
    c: RGBColor,
) -> Result<(), String> {
    for &(x, y, e) in pts.iter().filter(|p| p.2 > 0.0) {
        let lo = if spec.log_y {
            (y - e).max(y * 1e-3)
        } else if spec.y_nonnegative {
            // The axis stops at 0; plotters does not clip what lies below it.
            (y - e).max(0.0)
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
    Ok(())
}

/// The markers of series `s` at its points `pts`, in colour `c` (the legend is drawn below
/// the axes by [`super::legend_svg`], not by plotters).
fn draw_markers<Y: YAxis>(
    chart: &mut Chart<'_, Y>,
    s: &SeriesSpec,
    pts: &[(f64, f64, f64)],
    c: RGBColor,
) -> Result<(), String> {
    let style = if s.filled {
        c.filled()
    } else {
        c.stroke_width(1)
    };
    let at = pts.iter().map(|&(x, y, _)| (x, y));
    match s.marker {
        Marker::None => {}
        Marker::Circle => {
            chart
                .draw_series(at.map(|p| Circle::new(p, 4, style)))
                .map_err(err)?;
        }
        Marker::Polygon(_) => {
            let shape = marker_points(s.marker, 5.0);
            if s.filled {
                chart
                    .draw_series(
                        at.map(|p| EmptyElement::at(p) + Polygon::new(shape.clone(), style)),
                    )
                    .map_err(err)?;
            } else {
                chart
                    .draw_series(
                        at.map(|p| EmptyElement::at(p) + PathElement::new(shape.clone(), style)),
                    )
                    .map_err(err)?;
            }
        }
    }
    Ok(())
}
