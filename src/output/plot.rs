//! Excitation plots as SVG, like the paper's Figures 5–8 and 12.
//!
//! Solid lines are schemas, dotted lines chains, a ring marks the winner of each execution.
//! Rendering goes through plotters' SVG backend into a `String`: no fonts or system libraries
//! are read, so the same data always gives the same bytes.

use std::collections::BTreeMap;

use plotters::prelude::*;

use crate::experiment::trace::Record;

/// One line of a chart.
#[derive(Clone, Debug, PartialEq)]
pub struct Series {
    pub name: String,
    /// Drawn dotted (chains) rather than solid (schemas).
    pub dotted: bool,
    /// Listed in the legend; the others are drawn faint so that the winners stand out.
    pub highlighted: bool,
    /// Points in x order; a gap in x of more than `gap` splits the line.
    pub points: Vec<(f64, f64)>,
}

/// A chart: lines plus marked points.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct Chart {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    pub series: Vec<Series>,
    /// The winners: (x, y).
    pub marks: Vec<(f64, f64)>,
    /// Consecutive points further apart than this in x are not joined.
    pub gap: f64,
}

/// Plotting failed (only on absurd sizes or data); reported to the user as a diagnostic.
#[derive(Debug, thiserror::Error, miette::Diagnostic)]
#[error("cannot draw the plot: {0}")]
#[diagnostic(code(dps::plot), help("the data to plot may be empty or not finite"))]
pub struct PlotError(String);

const PALETTE: [RGBColor; 10] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
    RGBColor(188, 189, 34),
    RGBColor(23, 190, 207),
];

/// The excitation of every candidate at each execution of a run.
pub fn run_chart(records: &[Record], title: &str) -> Chart {
    // id → (label, dotted, points); BTreeMap keeps the output order stable.
    let mut lines: BTreeMap<(bool, u64, String), Series> = BTreeMap::new();
    let mut winners: BTreeMap<String, ()> = BTreeMap::new();
    let mut marks = Vec::new();
    for r in records {
        let Record::Step(s) = r else { continue };
        let x = f64::from(s.step);
        for c in &s.candidates {
            let dotted = c.kind == "chain";
            let key = (dotted, id_number(&c.id), c.id.clone());
            lines
                .entry(key)
                .or_insert_with(|| Series {
                    name: format!("{} {}", c.id, c.actions.join(" → ")),
                    dotted,
                    highlighted: false,
                    points: Vec::new(),
                })
                .points
                .push((x, c.excitation));
        }
        winners.insert(s.id.clone(), ());
        marks.push((x, s.excitation));
    }
    let series = lines
        .into_iter()
        .map(|((_, _, id), mut s)| {
            s.highlighted = winners.contains_key(&id);
            s
        })
        .collect();
    Chart {
        title: title.to_string(),
        x_label: "execution".into(),
        y_label: "excitation".into(),
        series,
        marks,
        gap: 1.0,
    }
}

fn id_number(id: &str) -> u64 {
    id.trim_start_matches(|c: char| !c.is_ascii_digit())
        .parse()
        .unwrap_or(u64::MAX)
}

/// Render a chart to an SVG document.
pub fn render_svg(chart: &Chart) -> Result<String, PlotError> {
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (960, 600)).into_drawing_area();
        draw(chart, &root).map_err(|e| PlotError(e.to_string()))?;
        root.present().map_err(|e| PlotError(e.to_string()))?;
    }
    Ok(svg)
}

fn draw<DB: DrawingBackend>(
    chart: &Chart,
    root: &DrawingArea<DB, plotters::coord::Shift>,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    root.fill(&WHITE)?;
    let points = chart
        .series
        .iter()
        .flat_map(|s| s.points.iter())
        .chain(&chart.marks);
    let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for &(x, y) in points.filter(|(x, y)| x.is_finite() && y.is_finite()) {
        x0 = x0.min(x);
        x1 = x1.max(x);
        y0 = y0.min(y);
        y1 = y1.max(y);
    }
    if x0 > x1 {
        (x0, x1, y0, y1) = (0.0, 1.0, 0.0, 1.0);
    }
    let pad_x = if x1 > x0 { (x1 - x0) * 0.04 } else { 0.5 };
    let pad_y = ((y1 - y0) * 0.08).max(0.05);
    // Head room above the data for the legend, one line per highlighted series.
    let legend_lines = chart.series.iter().filter(|s| s.highlighted).count() + 1;
    let head = (y1 - y0 + 2.0 * pad_y) * (0.055 * legend_lines as f64).min(0.8);
    let mut ctx = ChartBuilder::on(root)
        .caption(&chart.title, ("sans-serif", 20))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(56)
        .build_cartesian_2d(
            (x0 - pad_x)..(x1 + pad_x),
            (y0 - pad_y)..(y1 + pad_y + head),
        )?;
    ctx.configure_mesh()
        .x_desc(chart.x_label.as_str())
        .y_desc(chart.y_label.as_str())
        .light_line_style(RGBColor(235, 235, 235))
        .draw()?;

    let mut colour_index = 0;
    for s in &chart.series {
        let colour = if s.highlighted {
            let c = PALETTE[colour_index % PALETTE.len()];
            colour_index += 1;
            c
        } else {
            RGBColor(200, 200, 200)
        };
        let width = if s.highlighted { 2 } else { 1 };
        let style = ShapeStyle {
            color: colour.to_rgba(),
            filled: false,
            stroke_width: width,
        };
        let mut first = true;
        for segment in segments(&s.points, chart.gap) {
            let drawn = if s.dotted {
                ctx.draw_series(DashedLineSeries::new(segment, 2, 5, style))?
            } else {
                ctx.draw_series(LineSeries::new(segment, style))?
            };
            if first && s.highlighted {
                let name = s.name.clone();
                drawn
                    .label(name)
                    .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], style));
            }
            first = false;
        }
        // A dot on every point, so that a candidate scored only once is still visible.
        let dot = ShapeStyle {
            color: colour.to_rgba(),
            filled: true,
            stroke_width: 1,
        };
        ctx.draw_series(
            s.points
                .iter()
                .map(|&p| Circle::new(p, if s.highlighted { 3 } else { 2 }, dot)),
        )?;
    }
    ctx.draw_series(chart.marks.iter().map(|&(x, y)| {
        Circle::new(
            (x, y),
            5,
            ShapeStyle {
                color: BLACK.to_rgba(),
                filled: false,
                stroke_width: 2,
            },
        )
    }))?
    .label("winner")
    .legend(|(x, y)| Circle::new((x + 10, y), 5, BLACK.stroke_width(2)));
    ctx.configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .position(SeriesLabelPosition::UpperRight)
        .draw()?;
    Ok(())
}

/// Split a line where consecutive x values are further apart than `gap`.
fn segments(points: &[(f64, f64)], gap: f64) -> Vec<Vec<(f64, f64)>> {
    let mut out: Vec<Vec<(f64, f64)>> = Vec::new();
    for &p in points {
        match out.last_mut() {
            Some(seg) if seg.last().is_some_and(|q| p.0 - q.0 <= gap + 1e-9) => seg.push(p),
            _ => out.push(vec![p]),
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn segments_split_at_gaps() {
        let s = segments(&[(1.0, 0.1), (2.0, 0.2), (4.0, 0.3), (5.0, 0.4)], 1.0);
        assert_eq!(
            s,
            vec![vec![(1.0, 0.1), (2.0, 0.2)], vec![(4.0, 0.3), (5.0, 0.4)]]
        );
    }

    #[test]
    fn same_chart_same_svg() {
        let chart = Chart {
            title: "t".into(),
            x_label: "x".into(),
            y_label: "y".into(),
            series: vec![Series {
                name: "s1 reach 1 3".into(),
                dotted: false,
                highlighted: true,
                points: vec![(1.0, 0.5), (2.0, 0.7)],
            }],
            marks: vec![(1.0, 0.5)],
            gap: 1.0,
        };
        let a = render_svg(&chart).map_err(|e| e.to_string());
        let b = render_svg(&chart).map_err(|e| e.to_string());
        assert_eq!(a, b);
        let svg = a.unwrap_or_default();
        assert!(svg.starts_with("<svg"), "{svg}");
        assert!(svg.contains("s1 reach 1 3"));
    }
}
