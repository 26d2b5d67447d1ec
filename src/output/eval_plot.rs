//! `dps eval --plot`: one pair of horizontal bars per world (and vary point): the share of runs
//! whose play reached the goal, and the share of those whose exploit stage reached it again
//! within the goal's fewest actions + 2 — the two numbers issue 8's targets are stated in.
//!
//! Drawn with plotters' SVG backend into a `String`, like `output::plot` (no fonts or system
//! libraries are read, so the same summaries give the same bytes).

use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use crate::experiment::eval::WorldSummary;

/// Drawing failed (only on absurd data); reported to the user as a diagnostic.
#[derive(Debug, thiserror::Error, miette::Diagnostic)]
#[error("cannot draw the evaluation chart: {0}")]
#[diagnostic(code(dps::plot), help("the summaries to plot may be empty"))]
pub struct EvalPlotError(String);

const PLAY: RGBColor = RGBColor(31, 119, 180);
const EXPLOIT: RGBColor = RGBColor(255, 127, 14);
const WIDTH: i32 = 960;
const LEFT: i32 = 300;
const RIGHT: i32 = 70;
const TOP: i32 = 70;
const ROW: i32 = 44;
const BOTTOM: i32 = 40;

/// The two rates of one world, in [0, 1]; `None` when nothing was there to count (no run
/// reached the goal in play, so no exploit rate).
pub fn rates(w: &WorldSummary) -> (Option<f64>, Option<f64>) {
    let ratio = |a: usize, b: usize| (b > 0).then(|| a as f64 / b as f64);
    (
        ratio(w.play_reached, w.runs),
        ratio(w.exploit_within_fewest_plus_2, w.play_reached),
    )
}

/// The chart as an SVG document.
pub fn render_svg(worlds: &[WorldSummary], title: &str) -> Result<String, EvalPlotError> {
    let rows = i32::try_from(worlds.len().max(1)).map_err(|e| EvalPlotError(e.to_string()))?;
    let height = TOP + rows * ROW + BOTTOM;
    let height_px = u32::try_from(height).map_err(|e| EvalPlotError(e.to_string()))?;
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (WIDTH as u32, height_px)).into_drawing_area();
        draw(worlds, title, height, &root).map_err(|e| EvalPlotError(e.to_string()))?;
        root.present().map_err(|e| EvalPlotError(e.to_string()))?;
    }
    Ok(svg)
}

fn draw<DB: DrawingBackend>(
    worlds: &[WorldSummary],
    title: &str,
    height: i32,
    root: &DrawingArea<DB, plotters::coord::Shift>,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    root.fill(&WHITE)?;
    let x_of = |rate: f64| LEFT + ((WIDTH - LEFT - RIGHT) as f64 * rate.clamp(0.0, 1.0)) as i32;
    let font = |size: i32| ("sans-serif", size).into_font();
    root.draw(&Text::new(title.to_string(), (12, 10), font(18)))?;
    // Legend.
    for (i, (colour, label)) in [
        (PLAY, "play reached the goal (of all runs)"),
        (
            EXPLOIT,
            "exploit again within fewest + 2 actions (of those)",
        ),
    ]
    .into_iter()
    .enumerate()
    {
        let x = LEFT + i as i32 * 320;
        root.draw(&Rectangle::new([(x, 40), (x + 14, 52)], colour.filled()))?;
        root.draw(&Text::new(label, (x + 20, 40), font(13)))?;
    }
    // Grid lines and the axis, every 25 %.
    let bottom = height - BOTTOM;
    for q in 0..=4 {
        let rate = f64::from(q) / 4.0;
        let x = x_of(rate);
        let colour = if q == 0 {
            BLACK
        } else {
            RGBColor(225, 225, 225)
        };
        root.draw(&PathElement::new(vec![(x, TOP - 6), (x, bottom)], colour))?;
        let style = TextStyle::from(font(12)).pos(Pos::new(HPos::Center, VPos::Top));
        root.draw(&Text::new(format!("{}%", q * 25), (x, bottom + 6), style))?;
    }
    for (i, w) in worlds.iter().enumerate() {
        let y = TOP + i as i32 * ROW;
        let name = if w.vary.is_empty() {
            short(&w.file)
        } else {
            format!("{} [{}]", short(&w.file), w.vary)
        };
        let style = TextStyle::from(font(13)).pos(Pos::new(HPos::Right, VPos::Center));
        root.draw(&Text::new(name, (LEFT - 8, y + ROW / 2 - 2), style))?;
        let (play, exploit) = rates(w);
        for (j, (rate, colour, count)) in [
            (play, PLAY, format!("{}/{}", w.play_reached, w.runs)),
            (
                exploit,
                EXPLOIT,
                format!("{}/{}", w.exploit_within_fewest_plus_2, w.play_reached),
            ),
        ]
        .into_iter()
        .enumerate()
        {
            let top = y + 4 + j as i32 * 18;
            let end = x_of(rate.unwrap_or(0.0));
            if end > LEFT {
                root.draw(&Rectangle::new(
                    [(LEFT, top), (end, top + 15)],
                    colour.filled(),
                ))?;
            }
            let style = TextStyle::from(font(11)).pos(Pos::new(HPos::Left, VPos::Center));
            root.draw(&Text::new(count, (end + 4, top + 7), style))?;
        }
    }
    Ok(())
}

/// A world's file name without its folder: the table and chart name worlds by it.
fn short(file: &str) -> String {
    std::path::Path::new(file)
        .file_name()
        .map(|f| f.to_string_lossy().into_owned())
        .unwrap_or_else(|| file.to_string())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::experiment::eval::Spread;

    fn world(file: &str, runs: usize, play: usize, within: usize) -> WorldSummary {
        let none = Spread {
            median: None,
            p90: None,
        };
        WorldSummary {
            file: file.into(),
            vary: String::new(),
            runs,
            play_goal: true,
            exploit_goal: true,
            play_reached: play,
            play_executions: none,
            exploit_reached: within,
            exploit_executions: none,
            exploit_actions: none,
            exploit_within_fewest_plus_2: within,
            fewest_actions: Some(4),
            first_exploit_chain: 0,
            schemas: 0.0,
            chains: 0.0,
            motor_programs: 0.0,
            seconds: 0.0,
            errors: 0,
            note: None,
        }
    }

    #[test]
    fn rates_are_play_of_runs_and_exploit_of_play() {
        assert_eq!(rates(&world("a.dps", 20, 10, 5)), (Some(0.5), Some(0.5)));
        assert_eq!(rates(&world("a.dps", 20, 0, 0)), (Some(0.0), None));
    }

    #[test]
    fn the_chart_names_every_world_and_is_deterministic() {
        let worlds = [
            world("scenarios/suite/lid-box.dps", 20, 10, 5),
            world("scenarios/suite/stacking.dps", 20, 0, 0),
        ];
        let a = render_svg(&worlds, "t").map_err(|e| e.to_string());
        let b = render_svg(&worlds, "t").map_err(|e| e.to_string());
        assert_eq!(a, b);
        let svg = a.unwrap_or_default();
        assert!(svg.starts_with("<svg"), "{svg}");
        assert!(svg.contains("lid-box.dps") && svg.contains("stacking.dps"));
        assert!(svg.contains("10/20") && svg.contains("5/10") && svg.contains("0/0"));
    }
}
