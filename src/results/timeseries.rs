//! The time series of a run (`timeseries.csv`): one [`Row`] every `record.interval` cycles,
//! written and read through the `csv` crate, so the columns are the fields of [`Row`] and
//! nowhere else.

use crate::swarm::behaviour::Sample;
use crate::swarm::contract::{Marks, SwarmView};
use anyhow::{Context, Result};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// One row of `timeseries.csv` (its columns are these fields, in this order); counts are over
/// the interval that ends at `cycle`, except the three counters before the last two, which are
/// totals since the start.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Row {
    pub cycle: u64,
    pub gate_passings: u64,
    pub collisions: u64,
    pub mean_fitness: f64,
    pub max_fitness: f64,
    pub mean_states: f64,
    pub mean_transitions: f64,
    pub mean_behaviour_gene: f64,
    pub mean_translator_gene: f64,
    pub mean_translator_states: f64,
    pub behaviour_changes: u64,
    pub translator_changes: u64,
    pub adoptions: u64,
    /// Share of the swarm whose behaviour automaton senses (`robot_node::analysis`).
    pub sensing_share: f64,
    /// Forward distance driven per robot and cycle in the interval, mm.
    pub speed: f64,
    /// Distributed runs: robots missing at the row's cycle (not answering; they keep still).
    #[serde(default)]
    pub missing_robots: u64,
    /// Cycles that robots stood still with their brain off (down, then back from their state
    /// file), since the start, over all robots.
    #[serde(default)]
    pub cycles_stood_still: u64,
    /// Whether the fittest robot's automaton senses at the row's cycle (the fittest as
    /// `summary.json` picks it: the lowest id of the highest fitness).
    #[serde(default)]
    pub best_senses: bool,
    /// The fitness books (issue 41): the mean per robot of what each rule changed the fitness
    /// by in the interval (`robot_node::fitness::Books`). The six sum to the change of
    /// `mean_fitness` since the previous row (from 0 at the start), up to float rounding.
    /// Snapshots' gate bonus.
    #[serde(default)]
    pub snapshot_gate: f64,
    /// Snapshots' collision penalties.
    #[serde(default)]
    pub snapshot_collisions: f64,
    /// Snapshots' non-moving punishment.
    #[serde(default)]
    pub snapshot_not_moving: f64,
    /// Evaporation (halvings).
    #[serde(default)]
    pub evaporation: f64,
    /// Reproduction: adopted fitness less the robot's own, and memory genomes back.
    #[serde(default)]
    pub inherited: f64,
    /// Fitness measured afresh after mutations (`brain.fresh_fitness = change`; else 0).
    #[serde(default)]
    pub reset: f64,
}

impl Row {
    /// The state of the swarm now, with counts since `prev` (the previous row's marks).
    pub fn of(s: &dyn SwarmView, prev: &Marks) -> Row {
        Row::between(s, prev, &Marks::of(s))
    }

    /// [`Row::of`] with the swarm's marks now already taken.
    pub fn between(s: &dyn SwarmView, prev: &Marks, now: &Marks) -> Row {
        let st: Vec<robot_node::Status> = (0..s.config().robots).map(|i| s.status(i)).collect();
        let n = st.len() as f64;
        let mean = |f: &dyn Fn(&robot_node::Status) -> usize| {
            st.iter().map(|x| f(x) as f64).sum::<f64>() / n
        };
        let sum = |f: &dyn Fn(&robot_node::BrainStats) -> u64| st.iter().map(|x| f(&x.stats)).sum();
        let cycles = now.cycle.saturating_sub(prev.cycle).max(1) as f64;
        let books = now.books.add_scaled(&prev.books, -1.0);
        Row {
            cycle: now.cycle,
            gate_passings: now.passings - prev.passings,
            collisions: now.collisions - prev.collisions,
            mean_fitness: st.iter().map(|x| x.fitness).sum::<f64>() / n,
            max_fitness: st
                .iter()
                .map(|x| x.fitness)
                .fold(f64::NEG_INFINITY, f64::max),
            mean_states: mean(&|x| x.states),
            mean_transitions: mean(&|x| x.transitions),
            mean_behaviour_gene: mean(&|x| x.behaviour_gene_len),
            mean_translator_gene: mean(&|x| x.translator_gene_len),
            mean_translator_states: mean(&|x| x.translator_states),
            behaviour_changes: sum(&|x| x.behaviour_changes),
            translator_changes: sum(&|x| x.translator_changes),
            adoptions: sum(&|x| x.adoptions),
            sensing_share: st.iter().filter(|x| x.senses).count() as f64 / n,
            speed: (now.travelled - prev.travelled) / cycles / n,
            missing_robots: s.missing() as u64,
            cycles_stood_still: sum(&|x| x.cycles_stood_still),
            // The fittest as `contract::best` picks it (the lowest id of the highest fitness),
            // from the statuses read above.
            best_senses: st
                .iter()
                .reduce(|b, x| if x.fitness > b.fitness { x } else { b })
                .is_some_and(|b| b.senses),
            snapshot_gate: books.gate / n,
            snapshot_collisions: books.collisions / n,
            snapshot_not_moving: books.not_moving / n,
            evaporation: books.evaporation / n,
            inherited: books.inherited / n,
            reset: books.reset / n,
        }
    }

    /// The row's fitness books, per robot over its interval.
    pub fn books(&self) -> robot_node::fitness::Books {
        robot_node::fitness::Books {
            gate: self.snapshot_gate,
            collisions: self.snapshot_collisions,
            not_moving: self.snapshot_not_moving,
            evaporation: self.evaporation,
            inherited: self.inherited,
            reset: self.reset,
        }
    }

    /// The row's counts for the behaviour diagnostics.
    pub fn sample(&self, prev: &Marks, now: &Marks) -> Sample {
        Sample {
            cycle: self.cycle,
            cycles: self.cycle - prev.cycle,
            passings: self.gate_passings,
            collisions: self.collisions,
            sensing_share: self.sensing_share,
            travelled: now.travelled - prev.travelled,
            best_senses: self.best_senses,
        }
    }
}

/// Reads `timeseries.csv`; an error names the line that does not parse.
pub fn read_timeseries(path: &Path) -> Result<Vec<Row>> {
    let mut r =
        csv::Reader::from_path(path).with_context(|| format!("reading {}", path.display()))?;
    r.deserialize()
        .map(|row| row.with_context(|| format!("{}: malformed time series row", path.display())))
        .collect()
}
