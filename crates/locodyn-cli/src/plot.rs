//! Line charts as PNG or SVG (by the file's extension), with an embedded font so that the
//! machines need no system fonts: Hack from the `epaint_default_fonts` crate (Ubuntu Light renders "cr" and "m/" with overlapping glyphs through ab_glyph).

use std::path::Path;

use plotters::prelude::*;
use plotters::style::{register_font, FontStyle};

/// One curve of a chart.
pub struct Series<'a> {
    pub name: String,
    pub points: &'a [(f64, f64)],
    /// Draw markers only (measured data) instead of a line.
    pub markers: bool,
}

/// Where the legend goes.
pub use plotters::chart::SeriesLabelPosition as LegendPosition;

/// The axes' scales: both linear, or one of them logarithmic (its non-positive points left
/// out).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Scale {
    Linear,
    LogX,
    /// A logarithmic amplitude axis down to 1e-5 of the largest value (spectra, whose peaks
    /// a linear axis hides under a large low-frequency content).
    LogY,
}

const COLORS: [RGBColor; 10] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(255, 127, 14),
    RGBColor(148, 103, 189),
    RGBColor(23, 190, 207),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
    RGBColor(188, 189, 34),
];

fn register() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        // The font is a static byte slice of a crate: registration cannot fail on it.
        let _ = register_font(
            "sans-serif",
            FontStyle::Normal,
            epaint_default_fonts::HACK_REGULAR,
        );
    });
}

/// Draws the series into `path` (.png or .svg), 900 × 600 px, the legend at the lower right.
pub fn line_chart(
    path: &Path,
    title: &str,
    x_label: &str,
    y_label: &str,
    series: &[Series],
    scale: Scale,
) -> Result<(), String> {
    chart(
        path,
        title,
        x_label,
        y_label,
        series,
        scale,
        LegendPosition::LowerRight,
    )
}

/// As [`line_chart`], with the legend where the caller wants it.
pub fn chart(
    path: &Path,
    title: &str,
    x_label: &str,
    y_label: &str,
    series: &[Series],
    scale: Scale,
    legend: LegendPosition,
) -> Result<(), String> {
    register();
    if check_target(path)? {
        let root = SVGBackend::new(path, (900, 600)).into_drawing_area();
        draw(root, title, x_label, y_label, series, scale, legend)
    } else {
        let root = BitMapBackend::new(path, (900, 600)).into_drawing_area();
        draw(root, title, x_label, y_label, series, scale, legend)
    }
}

/// Whether a plot can be written to `path`: its directory exists and it ends in .png or .svg
/// (true for .svg). Commands whose work comes before their plot ask it first, so that a wrong
/// name fails before the work.
pub fn check_target(path: &Path) -> Result<bool, String> {
    if let Some(dir) = path
        .parent()
        .filter(|d| !d.as_os_str().is_empty() && !d.is_dir())
    {
        return Err(format!(
            "{}: cannot write the plot, the directory {} does not exist",
            path.display(),
            dir.display()
        ));
    }
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(|e| e.to_ascii_lowercase());
    match ext.as_deref() {
        Some("png") => Ok(false),
        Some("svg") => Ok(true),
        _ => Err(format!(
            "{}: the plot file must end in .png or .svg",
            path.display()
        )),
    }
}

/// The chart as an SVG document in a string (for a report), width × height px.
pub fn svg_string(
    title: &str,
    x_label: &str,
    y_label: &str,
    series: &[Series],
    size: (u32, u32),
    scale: Scale,
) -> Result<String, String> {
    register();
    let mut buf = String::new();
    {
        let root = SVGBackend::with_string(&mut buf, size).into_drawing_area();
        draw(
            root,
            title,
            x_label,
            y_label,
            series,
            scale,
            LegendPosition::UpperRight,
        )?;
    }
    Ok(buf)
}

fn draw<DB: DrawingBackend>(
    root: DrawingArea<DB, plotters::coord::Shift>,
    title: &str,
    x_label: &str,
    y_label: &str,
    series: &[Series],
    scale: Scale,
    legend: LegendPosition,
) -> Result<(), String>
where
    DB::ErrorType: 'static,
{
    let err = |e: DrawingAreaErrorKind<DB::ErrorType>| format!("drawing failed: {e}");
    root.fill(&WHITE).map_err(err)?;
    let (x0, x1, y0, y1) = ranges(series, scale)?;
    let log_y = scale == Scale::LogY;
    let drawn = |x: f64, y: f64| drawn(x, y, scale);
    // On a logarithmic y axis what lies below it (a spectrum's notches, zeros) is drawn at its
    // floor, so that a line goes down to the axis instead of skipping the point.
    let placed = |(x, y): (f64, f64)| (x, if log_y { y.max(y0) } else { y });
    let mut builder = ChartBuilder::on(&root);
    builder
        .caption(title, ("sans-serif", 24))
        .margin(15)
        .x_label_area_size(50)
        .y_label_area_size(70);
    macro_rules! finish {
        ($chart:expr) => {{
            let mut chart = $chart;
            chart
                .configure_mesh()
                .x_desc(x_label)
                .y_desc(y_label)
                .label_style(("sans-serif", 15))
                .axis_desc_style(("sans-serif", 17))
                .draw()
                .map_err(err)?;
            for (i, s) in series.iter().enumerate() {
                let c = COLORS[i % COLORS.len()];
                // The last line of a chart is its main result: drawn on top, thicker.
                let last_line = !s.markers && series[i + 1..].iter().all(|s| s.markers);
                let width = if last_line { 3 } else { 2 };
                let pts: Vec<(f64, f64)> = s
                    .points
                    .iter()
                    .copied()
                    .filter(|&(x, y)| drawn(x, y))
                    .map(placed)
                    .collect();
                if s.markers {
                    chart
                        .draw_series(pts.iter().map(|&p| Circle::new(p, 4, c.stroke_width(2))))
                        .map_err(err)?
                        .label(s.name.clone())
                        .legend(move |(x, y)| Circle::new((x + 10, y), 4, c.stroke_width(2)));
                } else {
                    chart
                        .draw_series(LineSeries::new(pts, c.stroke_width(width)))
                        .map_err(err)?
                        .label(s.name.clone())
                        .legend(move |(x, y)| {
                            PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(width))
                        });
                }
            }
            chart
                .configure_series_labels()
                .background_style(WHITE.mix(0.85))
                .border_style(BLACK)
                .label_font(("sans-serif", 15))
                .position(legend.clone())
                .draw()
                .map_err(err)?;
        }};
    }
    match scale {
        Scale::LogX => finish!(builder
            .build_cartesian_2d((x0..x1).log_scale(), y0..y1)
            .map_err(err)?),
        Scale::LogY => finish!(builder
            .build_cartesian_2d(x0..x1, (y0..y1).log_scale())
            .map_err(err)?),
        Scale::Linear => finish!(builder.build_cartesian_2d(x0..x1, y0..y1).map_err(err)?),
    }
    root.present().map_err(err)?;
    Ok(())
}

/// Whether a chart draws the point: finite, and x > 0 on a logarithmic x axis.
fn drawn(x: f64, y: f64, scale: Scale) -> bool {
    x.is_finite() && y.is_finite() && (scale != Scale::LogX || x > 0.0)
}

/// The axes' ranges (x0, x1, y0, y1) over the points a chart draws: x over the finite points
/// (positive ones on a logarithmic x axis); y padded by 5 % and down to zero on a linear axis,
/// on a logarithmic one from the smallest value at or above 1e-5 of the largest (less a third)
/// to the largest (and half again).
fn ranges(series: &[Series], scale: Scale) -> Result<(f64, f64, f64, f64), String> {
    let log_y = scale == Scale::LogY;
    let drawn = |x: f64, y: f64| drawn(x, y, scale);
    let all = series.iter().flat_map(|s| s.points.iter());
    let (mut x0, mut x1, mut y0, mut y1) = (
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
    );
    for &(x, y) in all {
        if drawn(x, y) {
            x0 = x0.min(x);
            x1 = x1.max(x);
            y0 = y0.min(y);
            y1 = y1.max(y);
        }
    }
    if x0 >= x1 || !x0.is_finite() || !x1.is_finite() || (log_y && y1 <= 0.0) {
        return Err("nothing to plot: no finite points".into());
    }
    let (y0, y1) = if log_y {
        // Down to 1e-5 of the largest value, or the smallest positive one above that.
        let floor = 1e-5 * y1;
        let smallest = series
            .iter()
            .flat_map(|s| s.points.iter())
            .filter(|&&(x, y)| drawn(x, y) && y >= floor)
            .fold(y1, |m, &(_, y)| m.min(y));
        (smallest / 1.5, y1 * 1.5)
    } else {
        let pad = 0.05 * (y1 - y0).max(1e-12);
        (y0.min(0.0) - pad, y1 + pad)
    };
    Ok((x0, x1, y0, y1))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn series(points: &[(f64, f64)]) -> Series<'_> {
        Series {
            name: "s".into(),
            points,
            markers: false,
        }
    }

    /// A spectrum's range on a logarithmic axis: zeros and values below 1e-5 of the peak leave
    /// the floor at the smallest value above that; on a linear axis the range takes in zero
    /// and is padded by 5 %; a logarithmic x axis leaves out x ≤ 0.
    #[test]
    fn the_ranges_follow_the_scale() {
        let pts = [(0.0, 0.0), (1.0, 2e3), (2.0, 1e-9), (3.0, 0.5), (4.0, -1.0)];
        let s = [series(&pts)];
        let (x0, x1, y0, y1) = ranges(&s, Scale::LogY).unwrap();
        assert_eq!((x0, x1), (0.0, 4.0));
        assert!(
            (y0 - 0.5 / 1.5).abs() < 1e-12 && (y1 - 3e3).abs() < 1e-9,
            "{y0} {y1}"
        );
        let (_, _, y0, y1) = ranges(&s, Scale::Linear).unwrap();
        let pad = 0.05 * 2001.0;
        assert!((y0 - (-1.0 - pad)).abs() < 1e-9 && (y1 - (2e3 + pad)).abs() < 1e-9);
        let (x0, _, _, _) = ranges(&s, Scale::LogX).unwrap();
        assert_eq!(x0, 1.0);
        let zeros = [(0.0, 0.0), (1.0, 0.0)];
        assert!(ranges(&[series(&zeros)], Scale::LogY).is_err());
        // The whole chart draws on each scale.
        for scale in [Scale::Linear, Scale::LogX, Scale::LogY] {
            let svg = svg_string("t", "x", "y", &s, (300, 200), scale).unwrap();
            assert!(svg.starts_with("<svg"), "{scale:?}");
        }
    }
}
