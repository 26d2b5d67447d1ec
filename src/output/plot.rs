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
    let mut plot = RunPlot::default();
    for r in records {
        plot.add(r);
    }
    plot.chart(title)
}

/// Executions per chart, at most: past this the executions are gathered into buckets (2, 4,
/// 8, … executions each), so a run's plot has the same size at step 10^3 and at step 10^6.
pub const MAX_BUCKETS: u64 = 400;
/// Series drawn at most: the chosen ones in the legend, the others faint, by their peak.
const MAX_HIGHLIGHTED: usize = 30;
const MAX_FAINT: usize = 300;
/// Above this many marks the chosen excitation is drawn as a band (its range per bucket).
const MAX_MARKS: usize = MAX_BUCKETS as usize;
/// Above this many points in all, lines are drawn without a dot on every point.
const MAX_DOTS: usize = 20_000;

/// Values gathered in one bucket of executions.
#[derive(Clone, Copy, Debug)]
struct Bucket {
    /// Bucket number (executions since the first, divided by the bucket width).
    at: u64,
    x_min: f64,
    x_max: f64,
    x_sum: f64,
    y_min: f64,
    y_max: f64,
    y_sum: f64,
    n: u32,
}

impl Bucket {
    fn new(at: u64, x: f64, y: f64) -> Bucket {
        Bucket {
            at,
            x_min: x,
            x_max: x,
            x_sum: x,
            y_min: y,
            y_max: y,
            y_sum: y,
            n: 1,
        }
    }

    fn merge(&mut self, o: &Bucket) {
        self.x_min = self.x_min.min(o.x_min);
        self.x_max = self.x_max.max(o.x_max);
        self.x_sum += o.x_sum;
        self.y_min = self.y_min.min(o.y_min);
        self.y_max = self.y_max.max(o.y_max);
        self.y_sum += o.y_sum;
        self.n += o.n;
    }

    fn mean(&self) -> (f64, f64) {
        let n = f64::from(self.n);
        (self.x_sum / n, self.y_sum / n)
    }
}

/// Buckets in order; at width 1 every value is its own entry (a point as it was recorded).
fn rescale(buckets: &mut Vec<Bucket>) {
    let mut out: Vec<Bucket> = Vec::with_capacity(buckets.len() / 2 + 1);
    for mut b in buckets.drain(..) {
        b.at /= 2;
        match out.last_mut() {
            Some(last) if last.at == b.at => last.merge(&b),
            _ => out.push(b),
        }
    }
    *buckets = out;
}

fn push(buckets: &mut Vec<Bucket>, at: u64, x: f64, y: f64, width: u64) {
    match buckets.last_mut() {
        Some(last) if width > 1 && last.at == at => last.merge(&Bucket::new(at, x, y)),
        _ => buckets.push(Bucket::new(at, x, y)),
    }
}

/// One candidate's line, gathered.
#[derive(Clone, Debug)]
struct Line {
    name: String,
    dotted: bool,
    chosen: u64,
    peak: f64,
    buckets: Vec<Bucket>,
}

/// The run chart, built record by record as the run streams them: it keeps at most
/// [`MAX_BUCKETS`] buckets per candidate, whatever the length of the run. Runs of up to that
/// many executions are drawn point by point, exactly as recorded.
#[derive(Clone, Debug, Default)]
pub struct RunPlot {
    /// (chain?, id number, id) → line; ordered so that the output order is stable.
    lines: BTreeMap<(bool, u64, String), Line>,
    marks: Vec<Bucket>,
    /// Executions per bucket (a power of two).
    width: u64,
    first: Option<u32>,
}

impl RunPlot {
    /// Take in one record of the run.
    pub fn add(&mut self, r: &Record) {
        let Record::Step(s) = r else { return };
        if self.width == 0 {
            self.width = 1;
        }
        let first = *self.first.get_or_insert(s.step);
        let mut at = u64::from(s.step.saturating_sub(first)) / self.width;
        while at >= MAX_BUCKETS {
            self.width *= 2;
            at /= 2;
            for l in self.lines.values_mut() {
                rescale(&mut l.buckets);
            }
            rescale(&mut self.marks);
        }
        let x = f64::from(s.step);
        for c in &s.candidates {
            let dotted = c.kind == "chain";
            let key = (dotted, id_number(&c.id), c.id.clone());
            let line = self.lines.entry(key).or_insert_with(|| Line {
                name: format!("{} {}", c.id, c.actions.join(" → ")),
                dotted,
                chosen: 0,
                peak: f64::MIN,
                buckets: Vec::new(),
            });
            line.peak = line.peak.max(c.excitation);
            push(&mut line.buckets, at, x, c.excitation, self.width);
        }
        let kind_is_chain = s.kind == "chain";
        if let Some(l) = self
            .lines
            .get_mut(&(kind_is_chain, id_number(&s.id), s.id.clone()))
        {
            l.chosen += 1;
        } else {
            // Chosen without being listed as a candidate: still in the legend.
            self.lines.insert(
                (kind_is_chain, id_number(&s.id), s.id.clone()),
                Line {
                    name: format!("{} {}", s.id, s.actions.join(" → ")),
                    dotted: kind_is_chain,
                    chosen: 1,
                    peak: f64::MIN,
                    buckets: Vec::new(),
                },
            );
        }
        push(&mut self.marks, at, x, s.excitation, self.width);
    }

    /// The chart so far: a point per bucket (the mean), the chosen excitation as marks (one
    /// per execution) or, once gathered, as its range per bucket.
    pub fn chart(&self, title: &str) -> Chart {
        let width = self.width.max(1);
        let lines: Vec<&Line> = self.lines.values().collect();
        // The most chosen in the legend, the others faint by their peak; the rest left out.
        let mut order: Vec<usize> = (0..lines.len()).filter(|&i| lines[i].chosen > 0).collect();
        order.sort_by(|&a, &b| lines[b].chosen.cmp(&lines[a].chosen));
        let mut highlighted = vec![false; lines.len()];
        for &i in order.iter().take(MAX_HIGHLIGHTED) {
            highlighted[i] = true;
        }
        let mut faint: Vec<usize> = (0..lines.len())
            .filter(|&i| !highlighted[i] && !lines[i].buckets.is_empty())
            .collect();
        faint.sort_by(|&a, &b| lines[b].peak.total_cmp(&lines[a].peak));
        let mut drawn = highlighted.clone();
        for &i in faint.iter().take(MAX_FAINT) {
            drawn[i] = true;
        }
        let series = lines
            .iter()
            .enumerate()
            .filter(|(i, l)| drawn[*i] && !l.buckets.is_empty())
            .map(|(i, l)| Series {
                name: l.name.clone(),
                dotted: l.dotted,
                highlighted: highlighted[i],
                points: l.buckets.iter().map(Bucket::mean).collect(),
            })
            .collect();
        let marks = if width == 1 {
            self.marks.iter().map(|b| (b.x_min, b.y_min)).collect()
        } else {
            self.marks
                .iter()
                .flat_map(|b| [(b.x_min, b.y_min), b.mean(), (b.x_max, b.y_max)])
                .collect()
        };
        Chart {
            title: title.to_string(),
            x_label: if width == 1 {
                "execution".into()
            } else {
                format!("execution (means over {width} executions)")
            },
            y_label: "excitation".into(),
            series,
            marks,
            // Bucket means of neighbouring buckets are up to two widths apart.
            gap: if width == 1 { 1.0 } else { 2.0 * width as f64 },
        }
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

    let dots = chart.series.iter().map(|s| s.points.len()).sum::<usize>() <= MAX_DOTS;
    if chart.marks.len() > MAX_MARKS {
        // The chosen excitation as a band: its range in each of MAX_MARKS / 2 bins of x.
        let band = band(&chart.marks, MAX_MARKS / 2);
        ctx.draw_series(std::iter::once(Polygon::new(
            band,
            RGBColor(0, 0, 0).mix(0.18),
        )))?
        .label("chosen (range)")
        .legend(|(x, y)| {
            Rectangle::new(
                [(x, y - 4), (x + 20, y + 4)],
                RGBColor(0, 0, 0).mix(0.18).filled(),
            )
        });
    }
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
        // A dot on every point, so that a candidate scored only once is still visible (left
        // out on dense charts, where they would only add size).
        if !dots {
            continue;
        }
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
    let rings = if chart.marks.len() > MAX_MARKS {
        &[][..]
    } else {
        &chart.marks[..]
    };
    ctx.draw_series(rings.iter().map(|&(x, y)| {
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

/// The outline of the range of `points` in `bins` bins of x: the maxima left to right, then
/// the minima right to left.
fn band(points: &[(f64, f64)], bins: usize) -> Vec<(f64, f64)> {
    let finite: Vec<(f64, f64)> = points
        .iter()
        .copied()
        .filter(|(x, y)| x.is_finite() && y.is_finite())
        .collect();
    let (lo, hi) = finite.iter().fold((f64::MAX, f64::MIN), |(lo, hi), p| {
        (lo.min(p.0), hi.max(p.0))
    });
    if finite.is_empty() || bins == 0 {
        return Vec::new();
    }
    let span = (hi - lo).max(1e-9);
    let mut range: Vec<Option<(f64, f64, f64)>> = vec![None; bins];
    for (x, y) in finite {
        let i = (((x - lo) / span) * bins as f64)
            .floor()
            .clamp(0.0, bins as f64 - 1.0) as usize;
        let r = range[i].get_or_insert((x, y, y));
        r.1 = r.1.min(y);
        r.2 = r.2.max(y);
    }
    let bin_x = |i: usize| lo + span * (i as f64 + 0.5) / bins as f64;
    let used: Vec<(f64, f64, f64)> = range
        .iter()
        .enumerate()
        .filter_map(|(i, r)| r.map(|(_, lo, hi)| (bin_x(i), lo, hi)))
        .collect();
    let mut outline: Vec<(f64, f64)> = used.iter().map(|&(x, _, hi)| (x, hi)).collect();
    outline.extend(used.iter().rev().map(|&(x, lo, _)| (x, lo)));
    outline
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

    fn step(n: u32, excitation: f64) -> Record {
        use crate::experiment::trace::{CandidateRecord, StepRecord};
        let cand = |id: &str, e: f64| CandidateRecord {
            id: id.into(),
            kind: "schema".into(),
            actions: vec!["grasp".into()],
            excitation: e,
            similarity: 0.0,
            novelty: 0.0,
            habituation: 0.0,
            lambda: 0.0,
        };
        Record::Step(StepRecord {
            stage: "play".into(),
            step: n,
            kind: "schema".into(),
            id: "s1".into(),
            actions: vec!["grasp".into()],
            mode: "single".into(),
            excitation,
            success: true,
            learned: vec![],
            weights: None,
            members: Vec::new(),
            before: Default::default(),
            world: Default::default(),
            candidates: vec![cand("s1", excitation), cand("s2", 0.25)],
        })
    }

    #[test]
    fn short_runs_are_drawn_point_by_point() {
        let mut p = RunPlot::default();
        for n in 1..=3 {
            p.add(&step(n, f64::from(n) / 10.0));
        }
        let c = p.chart("t");
        assert_eq!(c.marks, vec![(1.0, 0.1), (2.0, 0.2), (3.0, 0.3)]);
        assert_eq!(c.series.len(), 2);
        assert!(c.series[0].highlighted && !c.series[1].highlighted);
        assert_eq!(
            c.series[1].points,
            vec![(1.0, 0.25), (2.0, 0.25), (3.0, 0.25)]
        );
        assert_eq!(c.gap, 1.0);
    }

    #[test]
    fn long_runs_are_gathered_into_a_bounded_number_of_buckets() {
        let mut p = RunPlot::default();
        for n in 1..=100_000u32 {
            p.add(&step(n, f64::from(n % 2)));
        }
        let c = p.chart("t");
        // 100,000 executions in buckets of 256 (the first width that fits them in 400).
        assert_eq!(c.gap, 512.0);
        let pts = &c.series[0].points;
        assert_eq!(pts.len(), 100_000usize.div_ceil(256));
        // The first bucket holds executions 1..=256: x mean 128.5, half of them chosen at 1.
        assert_eq!(pts[0], (128.5, 0.5));
        // The band: each bucket's lowest, mean and highest chosen excitation.
        assert_eq!(c.marks.len(), 3 * pts.len());
        assert_eq!(&c.marks[..3], &[(1.0, 0.0), (128.5, 0.5), (256.0, 1.0)]);
        let svg = render_svg(&c).unwrap_or_default();
        assert!(svg.contains("chosen (range)"));
        assert!(svg.len() < 200_000, "{} bytes", svg.len());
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
