//! Plots of runs and sweeps (SVG, drawn with plotters).

use crate::results::timeseries::Row;
use anyhow::{Result, anyhow};
use plotters::prelude::*;
use std::path::Path;

fn err<E: std::fmt::Debug>(e: E) -> anyhow::Error {
    anyhow!("plotting: {e:?}")
}

/// Draws a chart's legend, on white with a black border, at `pos` (plotters' default place for
/// `None`).
fn legend<'a, DB: DrawingBackend + 'a, CT: plotters::coord::CoordTranslate>(
    c: &mut ChartContext<'a, DB, CT>,
    pos: Option<SeriesLabelPosition>,
) -> Result<()> {
    let mut l = c.configure_series_labels();
    if let Some(p) = pos {
        l.position(p);
    }
    l.background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .draw()
        .map_err(err)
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
    legend(&mut c, None)?;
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
    legend(&mut g, None)?;
    Ok(())
}

/// The colours of the fitness books' terms, in `Books::terms` order.
const BOOK_COLOURS: [RGBColor; 6] = [
    RGBColor(0, 150, 0),
    RGBColor(220, 0, 0),
    RGBColor(230, 140, 0),
    RGBColor(0, 90, 220),
    RGBColor(150, 0, 170),
    RGBColor(120, 120, 120),
];

/// Lines of `(x, y)` points, one per fitness term.
type Series = Vec<Vec<(f64, f64)>>;

/// The fitness books' series of [`books`]: per term, the moving rate over 10,000 cycles (per
/// robot and 1,000 cycles) and the sum from the start.
fn book_series(rows: &[Row], interval: u64) -> (Series, Series) {
    let w = ((10_000 / interval.max(1)) as usize).clamp(1, rows.len().max(1));
    let rate: Vec<Vec<(f64, f64)>> = (0..6)
        .map(|k| {
            rows.windows(w)
                .map(|win| {
                    let sum: f64 = win.iter().map(|r| r.books().to_array()[k]).sum();
                    let cycles = (win[w - 1].cycle - win[0].cycle + interval).max(1) as f64;
                    (win[w - 1].cycle as f64, sum * 1000.0 / cycles)
                })
                .collect()
        })
        .collect();
    let mut cumulative: Series = (0..6).map(|_| Vec::with_capacity(rows.len())).collect();
    let mut acc = [0.0; 6];
    for r in rows {
        for (k, v) in r.books().to_array().into_iter().enumerate() {
            acc[k] += v;
            cumulative[k].push((r.cycle as f64, acc[k]));
        }
    }
    (rate, cumulative)
}

/// The fitness books of a run (issue 41): top, each term's change of the mean fitness per
/// robot and 1,000 cycles (a moving average over 10,000 cycles); bottom, the mean fitness and
/// the terms summed from the start, which add up to it.
pub fn books(rows: &[Row], interval: u64, path: &Path) -> Result<()> {
    let root = SVGBackend::new(path, (960, 720)).into_drawing_area();
    root.fill(&WHITE).map_err(err)?;
    let (top, bottom) = root.split_vertically(360);
    let xmax = rows.last().map_or(1.0, |r| r.cycle as f64).max(1.0);
    let names = robot_node::fitness::Books::default()
        .terms()
        .map(|(n, _)| n);
    let (rate, cumulative) = book_series(rows, interval);
    let fitness: Vec<(f64, f64)> = rows
        .iter()
        .map(|r| (r.cycle as f64, r.mean_fitness))
        .collect();
    type Area<'b> = DrawingArea<SVGBackend<'b>, plotters::coord::Shift>;
    let panels: [(&Area, &str, &Series); 2] = [
        (
            &top,
            "fitness books: change of the mean fitness per robot and 1,000 cycles, by rule (mean over 10,000 cycles)",
            &rate,
        ),
        (
            &bottom,
            "mean fitness (black) and each rule's part of it, summed from the start",
            &cumulative,
        ),
    ];
    for (k, (area, title, series)) in panels.into_iter().enumerate() {
        let extra: &[(f64, f64)] = if k == 1 { &fitness } else { &[] };
        let (lo, hi) = bounds(series.iter().flatten().chain(extra).map(|p| p.1));
        let mut c = ChartBuilder::on(area)
            .caption(title, ("sans-serif", 15))
            .margin(10)
            .x_label_area_size(30)
            .y_label_area_size(60)
            .build_cartesian_2d(0.0..xmax, lo..hi)
            .map_err(err)?;
        c.configure_mesh().x_desc("cycle").draw().map_err(err)?;
        for (j, pts) in series.iter().enumerate() {
            if pts.iter().all(|p| p.1 == 0.0) {
                continue;
            }
            let col = BOOK_COLOURS[j];
            c.draw_series(LineSeries::new(pts.iter().copied(), &col))
                .map_err(err)?
                .label(names[j])
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], col));
        }
        if k == 1 {
            c.draw_series(LineSeries::new(fitness.iter().copied(), &BLACK))
                .map_err(err)?
                .label("mean fitness")
                .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLACK));
        }
        legend(&mut c, Some(SeriesLabelPosition::UpperLeft))?;
    }
    root.present().map_err(err)?;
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
        legend(&mut c, Some(SeriesLabelPosition::LowerRight))?;
    }
    root.present().map_err(err)?;
    Ok(())
}

/// A line with its band: `(x, mean, lo, hi)` points.
type Banded = Vec<(f64, f64, f64, f64)>;

/// Draws `series` (label, colour, points) with their bands on `area`.
fn banded_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, plotters::coord::Shift>,
    title: &str,
    xmax: f64,
    series: &[(&str, RGBColor, Banded)],
    guide: Option<(f64, &str)>,
) -> Result<()> {
    let (lo, hi) = bounds(
        series
            .iter()
            .flat_map(|s| s.2.iter().flat_map(|p| [p.2, p.3]))
            .chain(guide.map(|g| g.0)),
    );
    let mut c = ChartBuilder::on(area)
        .caption(title, ("sans-serif", 15))
        .margin(8)
        .x_label_area_size(28)
        .y_label_area_size(55)
        .build_cartesian_2d(0.0..xmax, lo..hi)
        .map_err(err)?;
    c.configure_mesh().x_desc("cycle").draw().map_err(err)?;
    for (label, col, pts) in series {
        let pts: Vec<_> = pts.iter().filter(|p| p.1.is_finite()).copied().collect();
        if pts.is_empty() {
            continue;
        }
        let mut poly: Vec<(f64, f64)> = pts.iter().map(|p| (p.0, p.3)).collect();
        poly.extend(pts.iter().rev().map(|p| (p.0, p.2)));
        c.draw_series(std::iter::once(Polygon::new(poly, col.mix(0.18).filled())))
            .map_err(err)?;
        let col = *col;
        c.draw_series(LineSeries::new(pts.iter().map(|p| (p.0, p.1)), &col))
            .map_err(err)?
            .label(*label)
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], col));
    }
    if let Some((y, label)) = guide {
        c.draw_series(LineSeries::new([(0.0, y), (xmax, y)], &BLACK.mix(0.5)))
            .map_err(err)?
            .label(label)
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLACK.mix(0.5)));
    }
    c.configure_series_labels()
        .position(SeriesLabelPosition::UpperLeft)
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .label_font(("sans-serif", 11))
        .draw()
        .map_err(err)?;
    Ok(())
}

/// A sweep's time course of one group of runs (issue 41): gate passings, collisions, sensing
/// share and each fitness term over the run, the mean over runs with its 95 % confidence band.
pub fn time_course(course: &crate::results::timecourse::Course, path: &Path) -> Result<()> {
    let root = SVGBackend::new(path, (1200, 800)).into_drawing_area();
    root.fill(&WHITE).map_err(err)?;
    let n = course.bands.first().map_or(0, |b| b[0].n);
    let (head, body) = root.split_vertically(30);
    head.draw(&Text::new(
        format!(
            "{}: {n} runs, mean and 95 % confidence band of the mean per {} cycles",
            course.label,
            course.ends.first().copied().unwrap_or(0)
        ),
        (10, 8),
        ("sans-serif", 18),
    ))
    .map_err(err)?;
    let areas = body.split_evenly((2, 2));
    let xmax = course.ends.last().copied().unwrap_or(1).max(1) as f64;
    let line = |m: usize| -> Banded {
        course
            .ends
            .iter()
            .zip(&course.bands)
            .map(|(&t, b)| (t as f64, b[m].mean, b[m].lo, b[m].hi))
            .collect()
    };
    let blue = RGBColor(0, 90, 220);
    banded_panel(
        &areas[0],
        "gate passings per 100 cycles, whole swarm",
        xmax,
        &[("gate passings", blue, line(0))],
        Some((crate::swarm::behaviour::GATE_RATE, "0.8")),
    )?;
    banded_panel(
        &areas[1],
        "collisions per robot per 1,000 cycles",
        xmax,
        &[("collisions", RGBColor(220, 0, 0), line(1))],
        Some((crate::swarm::behaviour::COLLISION_RATE, "5")),
    )?;
    banded_panel(
        &areas[2],
        "sensing share of the swarm's automata",
        xmax,
        &[("sensing share", RGBColor(0, 150, 0), line(2))],
        None,
    )?;
    let names = robot_node::fitness::Books::default()
        .terms()
        .map(|(n, _)| n);
    let terms: Vec<(&str, RGBColor, Banded)> = (0..6)
        .map(|j| (names[j], BOOK_COLOURS[j], line(4 + j)))
        .filter(|(_, _, pts)| pts.iter().any(|p| p.1 != 0.0 && p.1.is_finite()))
        .collect();
    banded_panel(
        &areas[3],
        "fitness terms: change of the mean fitness per robot and 1,000 cycles",
        xmax,
        &terms,
        None,
    )?;
    root.present().map_err(err)?;
    Ok(())
}

/// A sweep's retention curves (issue 41): per group, the share of runs that hold sensor-guided
/// gate passing at each cycle (solid) and the share that had held it by then (dashed).
pub fn retention(groups: &[crate::results::timecourse::Retention], path: &Path) -> Result<()> {
    let root = SVGBackend::new(path, (960, 520)).into_drawing_area();
    root.fill(&WHITE).map_err(err)?;
    let xmax = groups
        .iter()
        .flat_map(|g| g.points.last().map(|p| p.0))
        .max()
        .unwrap_or(1)
        .max(1) as f64;
    let mut c = ChartBuilder::on(&root)
        .caption(
            "runs holding sensor-guided gate passing (solid) and that ever held it (dashed)",
            ("sans-serif", 16),
        )
        .margin(10)
        .x_label_area_size(30)
        .y_label_area_size(55)
        .build_cartesian_2d(0.0..xmax, 0.0..1.0)
        .map_err(err)?;
    c.configure_mesh()
        .x_desc("cycle")
        .y_desc("share of runs")
        .draw()
        .map_err(err)?;
    let colours = [
        RGBColor(0, 90, 220),
        RGBColor(220, 0, 0),
        RGBColor(0, 150, 0),
        RGBColor(150, 0, 170),
        RGBColor(230, 140, 0),
        RGBColor(0, 0, 0),
    ];
    for (k, g) in groups.iter().enumerate() {
        let col = colours[k % colours.len()];
        c.draw_series(LineSeries::new(
            g.points.iter().map(|p| (p.0 as f64, p.1)),
            col.stroke_width(2),
        ))
        .map_err(err)?
        .label(format!("{} ({} runs)", g.label, g.runs))
        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], col.stroke_width(2)));
        c.draw_series(DashedLineSeries::new(
            g.points.iter().map(|p| (p.0 as f64, p.2)),
            6,
            4,
            col.into(),
        ))
        .map_err(err)?;
    }
    legend(&mut c, Some(SeriesLabelPosition::UpperLeft))?;
    root.present().map_err(err)?;
    Ok(())
}
