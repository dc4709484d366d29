//! The pictures of a results folder, drawn from its files (so `inspect` can draw them again):
//! the trajectory (SVG + PNG), the time-series plot, the fitness books, and the best automaton (SVG where
//! Graphviz exists).

use crate::results::timeseries::read_timeseries;
use crate::results::trajectory::read_trajectory;
use crate::util::draw::trajectory_picture;
use anyhow::Result;
use std::path::Path;

/// Draws a results folder's pictures from its files: the trajectory (SVG + PNG), the time series
/// plot, and the best automaton (SVG where Graphviz exists).
pub fn draw_pictures(dir: &Path) -> Result<Vec<String>> {
    let mut written = Vec::new();
    let traj = dir.join("trajectory.csv");
    if traj.exists() {
        let text = std::fs::read_to_string(&traj)?;
        if text
            .lines()
            .any(|l| !l.starts_with('#') && !l.starts_with("robot,") && !l.is_empty())
        {
            let (cfg, tracks) = read_trajectory(&text, &traj.display().to_string())?;
            let pic = trajectory_picture(&cfg.field, cfg.robot_size, &tracks);
            for p in pic.save(&dir.join("trajectory"), 0.75)? {
                written.push(p.display().to_string());
            }
        }
    }
    let series = dir.join("timeseries.csv");
    if series.exists() {
        let rows = read_timeseries(&series)?;
        let interval = match rows.as_slice() {
            [a, b, ..] => b.cycle - a.cycle,
            [a] => a.cycle.max(1),
            [] => 100,
        };
        let out = dir.join("timeseries.svg");
        crate::results::plot::timeseries(&rows, interval, &out)?;
        written.push(out.display().to_string());
        let out = dir.join("fitness-books.svg");
        crate::results::plot::books(&rows, interval, &out)?;
        written.push(out.display().to_string());
    }
    let dot = dir.join("best.dot");
    if dot.exists() {
        // Optional: a missing or broken Graphviz costs the SVG, never the run.
        let svg = dir.join("best.svg");
        match crate::util::draw::render_svg(&std::fs::read_to_string(&dot)?, &svg) {
            Ok(true) => written.push(svg.display().to_string()),
            Ok(false) => {}
            Err(e) => eprintln!("warning: no {}: {e:#}", svg.display()),
        }
    }
    Ok(written)
}
