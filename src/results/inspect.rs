//! `evoswarm inspect DIR`: an earlier run's summary, and its pictures drawn again from the files.

use crate::results::pictures::draw_pictures;
use crate::results::record::Summary;
use anyhow::{Context, Result};
use std::path::Path;

/// A short human summary of a run.
pub fn describe(s: &Summary) -> String {
    let b = &s.behaviour;
    let w = &b.best_window;
    format!(
        "{} robots, {} cycles, seed {}, {} GPM (eps_trans = {}‰)\n\
         gate passings per 100 cycles: {:.3}  ({} passings; paper's gate-passing groups: {})\n\
         mean fitness:                 {:.3}\n\
         collisions:                   {} ({:.2} per robot per 1,000 cycles)\n\
         sensing share:                {:.0}% of the automata over the run, {:.0}% at the end{}\n\
         best window:                  cycles {}..{}: {:.3} passings per 100 cycles, {:.2} collisions per robot per 1,000 cycles, {:.0}% sensing, {:.2} mm/cycle\n\
         calm window (< 5 collisions): {}\n\
         retention:                    {}\n\
         mean fitness by origin:       {}\n\
         fitness flows:                {} (per robot per 1,000 cycles)\n\
         behaviour:                    {}{}\n\
         best robot at the end:        {} (fitness {:.2}, {} states, {} transitions, {})\n\
         checksum:                     {}\n\
         ran {:.1} s ({:.0} cycles/s, {} runner on {})",
        s.robots,
        s.cycles,
        s.seed,
        s.mode,
        s.epsilon_trans * 1000.0,
        s.gate_passings_per_100_cycles,
        s.gate_passings,
        if s.gate_passing_group { "yes" } else { "no" },
        s.mean_fitness,
        s.collisions,
        b.run.collisions_per_robot_per_1000,
        b.run.sensing_share * 100.0,
        b.final_sensing_share * 100.0,
        if b.best_senses {
            ""
        } else {
            " (the best robot's does not sense)"
        },
        w.from_cycle,
        w.to_cycle,
        w.gate_passings_per_100_cycles,
        w.collisions_per_robot_per_1000,
        w.sensing_share * 100.0,
        w.speed,
        match &b.guided_window {
            Some(g) => format!(
                "cycles {}..{}: {:.3} passings per 100 cycles, {:.2} collisions per robot per 1,000 cycles",
                g.from_cycle,
                g.to_cycle,
                g.gate_passings_per_100_cycles,
                g.collisions_per_robot_per_1000
            ),
            None => "none".to_string(),
        },
        retention(b),
        books(&s.fitness_books),
        flows(&s.fitness_books.flows_per_1000_cycles),
        b.class.describe(),
        if b.sensor_guided() {
            "; sensor-guided gate passing (issue 27's criterion)"
        } else {
            ""
        },
        s.end.best_robot,
        s.end.best_fitness,
        s.end.best_states,
        s.end.best_transitions,
        if b.best_senses { "senses" } else { "blind" },
        s.checksum,
        s.execution.wall_time_s,
        s.execution.cycles_per_s,
        s.execution.runner,
        s.execution.host
    ) + &match s.execution.interrupted_after {
        Some(c) => format!(
            "\nINTERRUPTED after cycle {c}: these are the figures of the cycles so far \
             (`--resume` continues the run)"
        ),
        None => String::new(),
    }
}

/// The retention line: kept or not, and the stretches held.
fn retention(b: &crate::swarm::behaviour::Diagnostics) -> String {
    let held = if b.held.is_empty() {
        "never held sensor-guided gate passing".to_string()
    } else {
        let spans: Vec<String> = b.held.iter().map(|[a, z]| format!("{a}..{z}")).collect();
        format!("held at window ends {}", spans.join(", "))
    };
    let last = b.last_window.as_ref().map_or(String::new(), |w| {
        format!(
            " (last window {:.3} passings per 100 cycles, {:.2} collisions per robot per 1,000)",
            w.gate_passings_per_100_cycles, w.collisions_per_robot_per_1000
        )
    });
    match (b.kept, b.lost_at) {
        (true, _) => format!("kept to the end{last}; {held}"),
        (false, Some(c)) => format!("lost at cycle {c}{last}; {held}"),
        (false, None) => format!("not kept{last}; {held}"),
    }
}

/// The fitness books line: each term of the mean fitness and its share.
fn books(f: &crate::results::record::FitnessBooks) -> String {
    let terms: Vec<String> = f
        .mean_fitness
        .terms()
        .iter()
        .zip(f.shares.terms())
        .filter(|((_, v), _)| *v != 0.0)
        .map(|((name, v), (_, share))| format!("{name} {v:+.3} ({:+.0}%)", share * 100.0))
        .collect();
    if terms.is_empty() {
        "all 0".to_string()
    } else {
        terms.join(", ")
    }
}

/// The flows line: what each rule moved.
fn flows(b: &robot_node::fitness::Books) -> String {
    b.terms()
        .iter()
        .filter(|(_, v)| *v != 0.0)
        .map(|(name, v)| format!("{name} {v:+.2}"))
        .collect::<Vec<_>>()
        .join(", ")
}

pub fn inspect_cmd(dir: &Path) -> Result<()> {
    let s = Summary::read(&dir.join("summary.json"))
        .with_context(|| format!("{} is not a run folder with a summary", dir.display()))?;
    println!("{}", describe(&s));
    for p in draw_pictures(dir)? {
        println!("drew {p}");
    }
    Ok(())
}
