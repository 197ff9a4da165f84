//! Line plots and heat maps as SVG text, drawn by plotters' SVG backend.
//!
//! plotters is built without its font features: the SVG holds `<text>` elements naming a font
//! family, the browser lays the text out, and plotters only estimates text extents for its
//! layout. Every plot has a title, axis labels with units, and its limits drawn as dashed red
//! lines.

use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;

use crate::{Error, Result};

/// The colours of a plot's lines, in order.
pub const PALETTE: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(23, 190, 207),
];

/// The colour of limits.
pub const LIMIT_COLOR: RGBColor = RGBColor(214, 39, 40);

const FONT: &str = "sans-serif";

/// One line of a plot; a non-finite y leaves a gap.
#[derive(Debug, Clone)]
pub struct Line {
    /// Its legend entry (empty: none).
    pub label: String,
    /// `(x, y)` points in plot units.
    pub points: Vec<(f64, f64)>,
    /// Its colour.
    pub color: RGBColor,
    /// Dashed instead of solid.
    pub dashed: bool,
}

impl Line {
    /// A solid line.
    pub fn solid(label: impl Into<String>, points: Vec<(f64, f64)>, color: RGBColor) -> Self {
        Line {
            label: label.into(),
            points,
            color,
            dashed: false,
        }
    }

    /// A dashed line.
    pub fn dashed(label: impl Into<String>, points: Vec<(f64, f64)>, color: RGBColor) -> Self {
        Line {
            dashed: true,
            ..Line::solid(label, points, color)
        }
    }
}

/// A line plot.
#[derive(Debug, Clone)]
pub struct LinePlot {
    /// Title, above the plot.
    pub title: String,
    /// The x axis label, with its unit.
    pub x_label: String,
    /// The y axis label, with its unit.
    pub y_label: String,
    /// The lines.
    pub lines: Vec<Line>,
    /// Horizontal limits (y values), drawn dashed red across the plot.
    pub limits: Vec<f64>,
    /// Width and height (px).
    pub size: (u32, u32),
}

fn range(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = values
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(v), b.max(v))
        });
    if !(lo.is_finite() && hi.is_finite()) {
        return (-1.0, 1.0);
    }
    let span = hi - lo;
    if span <= 1e-12 * lo.abs().max(1.0) {
        let pad = (lo.abs() * 0.1).max(1e-3);
        return (lo - pad, hi + pad);
    }
    (lo - 0.05 * span, hi + 0.05 * span)
}

/// The runs of consecutive finite points of a line.
fn pieces(points: &[(f64, f64)]) -> Vec<Vec<(f64, f64)>> {
    let mut out: Vec<Vec<(f64, f64)>> = vec![Vec::new()];
    for &(x, y) in points {
        if x.is_finite() && y.is_finite() {
            if let Some(last) = out.last_mut() {
                last.push((x, y));
            }
        } else if out.last().is_some_and(|l| !l.is_empty()) {
            out.push(Vec::new());
        }
    }
    out.retain(|p| !p.is_empty());
    out
}

fn plot_error(title: &str) -> impl Fn(String) -> Error + '_ {
    move |reason| Error::Plot {
        plot: title.to_string(),
        reason,
    }
}

type Chart<'a, 'b> = ChartContext<'a, SVGBackend<'b>, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// A white canvas with the title and the label areas, over x and y.
fn chart<'a, 'b>(
    root: &'a DrawingArea<SVGBackend<'b>, plotters::coord::Shift>,
    title: &str,
    (x0, x1): (f64, f64),
    (y0, y1): (f64, f64),
) -> Result<Chart<'a, 'b>> {
    let err = plot_error(title);
    root.fill(&WHITE).map_err(|e| err(e.to_string()))?;
    ChartBuilder::on(root)
        .caption(title, (FONT, 15))
        .margin(8)
        .x_label_area_size(34)
        .y_label_area_size(54)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(|e| err(e.to_string()))
}

/// Draws `plot` as an SVG document.
pub fn line_plot(plot: &LinePlot) -> Result<String> {
    let err = plot_error(&plot.title);
    let (x0, x1) = range(plot.lines.iter().flat_map(|l| l.points.iter().map(|p| p.0)));
    let (y0, y1) = range(
        plot.lines
            .iter()
            .flat_map(|l| l.points.iter().map(|p| p.1))
            .chain(plot.limits.iter().copied()),
    );
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, plot.size).into_drawing_area();
        let mut chart = chart(&root, &plot.title, (x0, x1), (y0, y1))?;
        chart
            .configure_mesh()
            .x_desc(&plot.x_label)
            .y_desc(&plot.y_label)
            .label_style((FONT, 11))
            .axis_desc_style((FONT, 12))
            .bold_line_style(BLACK.mix(0.12))
            .light_line_style(BLACK.mix(0.04))
            .x_labels(6)
            .y_labels(6)
            .draw()
            .map_err(|e| err(e.to_string()))?;
        for &limit in &plot.limits {
            if limit.is_finite() {
                chart
                    .draw_series(DashedLineSeries::new(
                        [(x0, limit), (x1, limit)],
                        6,
                        4,
                        LIMIT_COLOR.stroke_width(1),
                    ))
                    .map_err(|e| err(e.to_string()))?;
            }
        }
        let mut legend = false;
        for line in &plot.lines {
            let color = line.color;
            for (k, piece) in pieces(&line.points).into_iter().enumerate() {
                let style = color.stroke_width(if line.dashed { 1 } else { 2 });
                let drawn = if line.dashed {
                    chart.draw_series(DashedLineSeries::new(piece, 5, 3, style))
                } else {
                    chart.draw_series(LineSeries::new(piece, style))
                }
                .map_err(|e| err(e.to_string()))?;
                if k == 0 && !line.label.is_empty() {
                    legend = true;
                    drawn.label(&line.label).legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + 16, y)], color.stroke_width(2))
                    });
                }
            }
            // A line of one or two points is hardly a line: its points are marked too.
            if line.points.len() < 3 {
                chart
                    .draw_series(
                        line.points
                            .iter()
                            .filter(|(x, y)| x.is_finite() && y.is_finite())
                            .map(|&p| Circle::new(p, 3, color.filled())),
                    )
                    .map_err(|e| err(e.to_string()))?;
            }
        }
        if legend {
            chart
                .configure_series_labels()
                .position(SeriesLabelPosition::UpperRight)
                .label_font((FONT, 11))
                .background_style(WHITE.mix(0.85))
                .border_style(BLACK.mix(0.3))
                .draw()
                .map_err(|e| err(e.to_string()))?;
        }
        root.present().map_err(|e| err(e.to_string()))?;
    }
    Ok(svg)
}

/// One cell of a heat map: its x and y extent and its value (`None`: no value, drawn grey).
#[derive(Debug, Clone, Copy)]
pub struct Cell {
    /// x from, to.
    pub x: (f64, f64),
    /// y from, to.
    pub y: (f64, f64),
    /// The value.
    pub value: Option<f64>,
}

/// A heat map with a path drawn on it.
#[derive(Debug, Clone)]
pub struct HeatMap {
    /// Title.
    pub title: String,
    /// The x axis label, with its unit.
    pub x_label: String,
    /// The y axis label, with its unit.
    pub y_label: String,
    /// The cells.
    pub cells: Vec<Cell>,
    /// The colour scale's ends (values below and above are clamped).
    pub scale: (f64, f64),
    /// Paths on the map: label, points, colour.
    pub paths: Vec<Line>,
    /// Marked points: label, point.
    pub marks: Vec<(String, (f64, f64))>,
    /// Width and height (px).
    pub size: (u32, u32),
}

/// A perceptually ordered colour ramp (dark blue, teal, green, yellow) at `u` in [0, 1].
pub fn ramp(u: f64) -> RGBColor {
    const STOPS: [(f64, f64, f64); 5] = [
        (68.0, 1.0, 84.0),
        (59.0, 82.0, 139.0),
        (33.0, 145.0, 140.0),
        (94.0, 201.0, 98.0),
        (253.0, 231.0, 37.0),
    ];
    let u = if u.is_finite() {
        u.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let s = u * (STOPS.len() - 1) as f64;
    let k = (s.floor() as usize).min(STOPS.len() - 2);
    let f = s - k as f64;
    let (a, b) = (STOPS[k], STOPS[k + 1]);
    let mix = |p: f64, q: f64| (p + (q - p) * f).round() as u8;
    RGBColor(mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
}

/// Draws `map` as an SVG document.
pub fn heat_map(map: &HeatMap) -> Result<String> {
    let err = plot_error(&map.title);
    let (x0, x1) = range(map.cells.iter().flat_map(|c| [c.x.0, c.x.1]));
    let (y0, y1) = range(map.cells.iter().flat_map(|c| [c.y.0, c.y.1]));
    let (lo, hi) = map.scale;
    let span = if hi > lo { hi - lo } else { 1.0 };
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, map.size).into_drawing_area();
        let mut chart = chart(&root, &map.title, (x0, x1), (y0, y1))?;
        chart
            .configure_mesh()
            .disable_mesh()
            .x_desc(&map.x_label)
            .y_desc(&map.y_label)
            .label_style((FONT, 11))
            .axis_desc_style((FONT, 12))
            .draw()
            .map_err(|e| err(e.to_string()))?;
        chart
            .draw_series(map.cells.iter().map(|c| {
                let color = match c.value {
                    Some(v) => ramp((v - lo) / span),
                    None => RGBColor(200, 200, 200),
                };
                Rectangle::new([(c.x.0, c.y.0), (c.x.1, c.y.1)], color.filled())
            }))
            .map_err(|e| err(e.to_string()))?;
        for line in &map.paths {
            let color = line.color;
            let drawn = chart
                .draw_series(LineSeries::new(
                    line.points.iter().copied(),
                    color.stroke_width(3),
                ))
                .map_err(|e| err(e.to_string()))?;
            if !line.label.is_empty() {
                drawn.label(&line.label).legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 16, y)], color.stroke_width(3))
                });
            }
        }
        for (label, point) in &map.marks {
            chart
                .draw_series([Circle::new(*point, 5, WHITE.filled())])
                .map_err(|e| err(e.to_string()))?
                .label(label)
                .legend(|(x, y)| Circle::new((x + 8, y), 4, WHITE.filled()));
            chart
                .draw_series([Circle::new(*point, 5, BLACK.stroke_width(1))])
                .map_err(|e| err(e.to_string()))?;
        }
        if !map.paths.is_empty() || !map.marks.is_empty() {
            chart
                .configure_series_labels()
                .position(SeriesLabelPosition::UpperRight)
                .label_font((FONT, 11))
                .background_style(WHITE.mix(0.85))
                .border_style(BLACK.mix(0.3))
                .draw()
                .map_err(|e| err(e.to_string()))?;
        }
        root.present().map_err(|e| err(e.to_string()))?;
    }
    Ok(svg)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_line_plot_has_its_title_labels_and_lines_as_svg_text_and_paths() {
        let plot = LinePlot {
            title: "KneePitch position".into(),
            x_label: "t (s)".into(),
            y_label: "angle (deg)".into(),
            lines: vec![Line::solid(
                "optimized",
                (0..50)
                    .map(|k| (k as f64 * 0.02, (k as f64 * 0.1).sin()))
                    .collect(),
                PALETTE[0],
            )],
            limits: vec![-1.5, 1.5],
            size: (400, 240),
        };
        let svg = line_plot(&plot).unwrap();
        assert!(svg.starts_with("<svg"), "{}", &svg[..40]);
        // The text is there as text for the browser to draw (no font rendering here).
        for text in ["KneePitch position", "t (s)", "angle (deg)", "optimized"] {
            assert!(
                svg.contains(&format!("\n{text}\n</text>")),
                "{text} missing"
            );
        }
        assert!(svg.contains("<polyline"), "no line");
        // Both limits are drawn in the limit colour.
        assert!(svg.matches("#D62728").count() >= 2, "limits missing");
    }

    #[test]
    fn gaps_split_a_line() {
        let p = pieces(&[(0.0, 1.0), (1.0, f64::NAN), (2.0, 2.0), (3.0, 3.0)]);
        assert_eq!(p, vec![vec![(0.0, 1.0)], vec![(2.0, 2.0), (3.0, 3.0)]]);
        assert!(pieces(&[(0.0, f64::NAN)]).is_empty());
    }

    #[test]
    fn the_ramp_runs_from_dark_to_bright() {
        let lum = |c: RGBColor| 0.3 * c.0 as f64 + 0.59 * c.1 as f64 + 0.11 * c.2 as f64;
        let mut last = -1.0;
        for k in 0..=20 {
            let l = lum(ramp(k as f64 / 20.0));
            assert!(l > last, "{k}");
            last = l;
        }
    }
}
