//! `evoswarm inspect DIR`: an earlier run's summary, and its pictures drawn again from the files.

use crate::draw::trajectory_picture;
use crate::record::{Summary, read_timeseries};
use crate::world_cmd::read_trajectory;
use anyhow::{Context, Result};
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
        crate::plot::timeseries(&rows, interval, &out)?;
        written.push(out.display().to_string());
    }
    let dot = dir.join("best.dot");
    if dot.exists() {
        // Optional: a missing or broken Graphviz costs the SVG, never the run.
        let svg = dir.join("best.svg");
        match crate::automata_cmd::render_svg(&std::fs::read_to_string(&dot)?, &svg) {
            Ok(true) => written.push(svg.display().to_string()),
            Ok(false) => {}
            Err(e) => eprintln!("warning: no {}: {e:#}", svg.display()),
        }
    }
    Ok(written)
}

/// A short human summary of a run.
pub fn describe(s: &Summary) -> String {
    format!(
        "{} robots, {} cycles, seed {}, {} GPM (eps_trans = {}‰)\n\
         gate passings per 100 cycles: {:.3}  ({} passings)\n\
         mean fitness:                 {:.3}\n\
         group:                        {}\n\
         collisions:                   {}\n\
         best robot at the end:        {} (fitness {:.2}, {} states, {} transitions)\n\
         checksum:                     {}\n\
         ran {:.1} s ({:.0} cycles/s, {} runner on {})",
        s.robots,
        s.cycles,
        s.seed,
        s.mode,
        s.epsilon_trans * 1000.0,
        s.gate_passings_per_100_cycles,
        s.gate_passings,
        s.mean_fitness,
        s.group,
        s.collisions,
        s.end.best_robot,
        s.end.best_fitness,
        s.end.best_states,
        s.end.best_transitions,
        s.checksum,
        s.execution.wall_time_s,
        s.execution.cycles_per_s,
        s.execution.runner,
        s.execution.host
    )
}

pub fn inspect_cmd(dir: &Path) -> Result<()> {
    let s = Summary::read(&dir.join("summary.json"))
        .with_context(|| format!("{} is not a finished run folder", dir.display()))?;
    println!("{}", describe(&s));
    for p in draw_pictures(dir)? {
        println!("drew {p}");
    }
    Ok(())
}
