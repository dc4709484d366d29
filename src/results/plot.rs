//! Plots of runs and sweeps (SVG, drawn with plotters).

use crate::results::timeseries::Row;
use anyhow::{Result, anyhow};
use plotters::prelude::*;
use std::path::Path;

fn err<E: std::fmt::Debug>(e: E) -> anyhow::Error {
    anyhow!("plotting: {e:?}")
}

fn bounds(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in values.filter(|v| v.is_finite()) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    if hi - lo < 1e-9 {
        return (lo - 1.0, hi + 1.0);
    }
    let pad = (hi - lo) * 0.05;
    (lo - pad, hi + pad)
}

/// Fitness (mean and max over robots) and gate passings per 100 cycles over a run.
pub fn timeseries(rows: &[Row], interval: u64, path: &Path) -> Result<()> {
    let root = SVGBackend::new(path, (960, 640)).into_drawing_area();
    root.fill(&WHITE).map_err(err)?;
    let (top, bottom) = root.split_vertically(320);
    let xmax = rows.last().map_or(1.0, |r| r.cycle as f64).max(1.0);
    fitness_panel(&top, rows, xmax)?;
    passings_panel(&bottom, rows, interval, xmax)?;
    root.present().map_err(err)?;
    Ok(())
}

/// The mean and the maximum fitness over robots.
fn fitness_panel<DB: DrawingBackend>(
    top: &DrawingArea<DB, plotters::coord::Shift>,
    rows: &[Row],
    xmax: f64,
) -> Result<()> {
    let (lo, hi) = bounds(rows.iter().flat_map(|r| [r.mean_fitness, r.max_fitness]));
    let mut c = ChartBuilder::on(top)
        .caption("fitness", ("sans-serif", 18))
        .margin(10)
        .x_label_area_size(30)
        .y_label_area_size(55)
        .build_cartesian_2d(0.0..xmax, lo..hi)
        .map_err(err)?;
    c.configure_mesh()
        .x_desc("cycle")
        .y_desc("fitness")
        .draw()
        .map_err(err)?;
    c.draw_series(LineSeries::new(
        rows.iter().map(|r| (r.cycle as f64, r.max_fitness)),
        &RED,
    ))
    .map_err(err)?
    .label("max over robots")
    .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], RED));
    c.draw_series(LineSeries::new(
        rows.iter().map(|r| (r.cycle as f64, r.mean_fitness)),
        &BLUE,
    ))
    .map_err(err)?
    .label("mean over robots")
    .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLUE));
    c.configure_series_labels()
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .draw()
        .map_err(err)?;
    Ok(())
}

/// Gate passings per 100 cycles (per row, and as a moving average), with the 0.8 line of the
/// gate-passing groups.
fn passings_panel<DB: DrawingBackend>(
    bottom: &DrawingArea<DB, plotters::coord::Shift>,
    rows: &[Row],
    interval: u64,
    xmax: f64,
) -> Result<()> {
    let per100 = |r: &Row| r.gate_passings as f64 * 100.0 / interval as f64;
    let (_, ghi) = bounds(rows.iter().map(per100));
    let mut g = ChartBuilder::on(bottom)
        .caption(
            format!("gate passings per 100 cycles, whole swarm (grey: per {interval} cycles)"),
            ("sans-serif", 18),
        )
        .margin(10)
        .x_label_area_size(30)
        .y_label_area_size(55)
        .build_cartesian_2d(0.0..xmax, 0.0..ghi.max(1.0))
        .map_err(err)?;
    g.configure_mesh()
        .x_desc("cycle")
        .y_desc("passings / 100 cycles")
        .draw()
        .map_err(err)?;
    g.draw_series(LineSeries::new(
        rows.iter().map(|r| (r.cycle as f64, per100(r))),
        &RGBColor(190, 190, 190),
    ))
    .map_err(err)?;
    // Moving average over 50 rows, so that the trend is readable.
    let w = 50.min(rows.len()).max(1);
    let smooth: Vec<(f64, f64)> = rows
        .windows(w)
        .map(|win| {
            let m = win.iter().map(per100).sum::<f64>() / w as f64;
            (win[w - 1].cycle as f64, m)
        })
        .collect();
    g.draw_series(LineSeries::new(smooth, &BLACK))
        .map_err(err)?
        .label(format!("mean over {} cycles", w as u64 * interval))
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLACK));
    g.draw_series(LineSeries::new(
        [
            (0.0, crate::swarm::behaviour::GATE_RATE),
            (xmax, crate::swarm::behaviour::GATE_RATE),
        ],
        &GREEN,
    ))
    .map_err(err)?
    .label("0.8: gate-passing groups")
    .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], GREEN));
    g.configure_series_labels()
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .draw()
        .map_err(err)?;
    Ok(())
}

/// One block's level in a Fig. 11-style plot.
pub struct Level {
    pub label: String,
    pub passings: f64,
    pub fitness: f64,
}

/// Fig. 11: mean gate passings per 100 cycles and mean fitness against ε_trans (per mille) for
/// the flexible GPM, with the other blocks as horizontal levels.
pub fn fig11(points: &[(f64, f64, f64)], levels: &[Level], path: &Path) -> Result<()> {
    let root = SVGBackend::new(path, (960, 640)).into_drawing_area();
    root.fill(&WHITE).map_err(err)?;
    let (top, bottom) = root.split_vertically(320);
    let (x0, x1) = if points.is_empty() {
        (0.0, 2.0)
    } else {
        bounds(points.iter().map(|p| p.0))
    };
    let colors = [RED, MAGENTA, CYAN];
    for (area, pick, title) in [
        (&top, 1usize, "mean gate passings per 100 cycles"),
        (&bottom, 2usize, "mean fitness"),
    ] {
        let val = |p: &(f64, f64, f64)| if pick == 1 { p.1 } else { p.2 };
        let lv = |l: &Level| if pick == 1 { l.passings } else { l.fitness };
        let (lo, hi) = bounds(points.iter().map(val).chain(levels.iter().map(lv)));
        let mut c = ChartBuilder::on(area)
            .caption(title, ("sans-serif", 18))
            .margin(10)
            .x_label_area_size(30)
            .y_label_area_size(55)
            .build_cartesian_2d(x0..x1, lo..hi)
            .map_err(err)?;
        c.configure_mesh()
            .x_desc("ε_trans (‰)")
            .draw()
            .map_err(err)?;
        if !points.is_empty() {
            c.draw_series(LineSeries::new(points.iter().map(|p| (p.0, val(p))), &BLUE))
                .map_err(err)?
                .label("flexible GPM")
                .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLUE));
            c.draw_series(
                points
                    .iter()
                    .map(|p| Circle::new((p.0, val(p)), 2, BLUE.filled())),
            )
            .map_err(err)?;
        }
        for (k, l) in levels.iter().enumerate() {
            let col = colors[k % colors.len()];
            c.draw_series(LineSeries::new([(x0, lv(l)), (x1, lv(l))], &col))
                .map_err(err)?
                .label(l.label.clone())
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], col));
        }
        c.configure_series_labels()
            .position(SeriesLabelPosition::LowerRight)
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .draw()
            .map_err(err)?;
    }
    root.present().map_err(err)?;
    Ok(())
}
