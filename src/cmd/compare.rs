//! `evoswarm compare`: two selections of runs from sweep aggregates, compared on one metric
//! with [`crate::util::stats::compare`]. The aggregates are read back as the sweep wrote them, through
//! [`AggregateRow`] (one serde row type per file); the metric is one of its numeric columns.

use crate::cmd::sweep::AggregateRow;
use crate::util::stats::compare;
use anyhow::{Context, Result, anyhow};
use std::path::PathBuf;

/// A selection of runs from an aggregate CSV: `FILE[:BLOCK[:EPS_LO-EPS_HI]]` (ε_trans in ‰,
/// inclusive).
#[derive(Clone, Debug, PartialEq)]
pub struct Selection {
    pub file: PathBuf,
    pub block: Option<String>,
    pub eps: Option<(f64, f64)>,
}

impl std::str::FromStr for Selection {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let mut parts = s.splitn(3, ':');
        let file = parts.next().unwrap_or_default().into();
        let block = parts.next().filter(|b| !b.is_empty()).map(str::to_string);
        let eps = match parts.next() {
            None => None,
            Some(r) => {
                let (lo, hi) = r.split_once('-').ok_or_else(|| {
                    format!("`{r}`: expected an ε_trans range LO-HI in per mille")
                })?;
                let p = |x: &str| {
                    x.trim()
                        .parse::<f64>()
                        .map_err(|_| format!("`{x}` is not a number"))
                };
                Some((p(lo)?, p(hi)?))
            }
        };
        Ok(Selection { file, block, eps })
    }
}

impl Selection {
    /// Whether a run belongs to the selection.
    fn picks(&self, r: &AggregateRow) -> bool {
        self.block.as_deref().is_none_or(|b| b == r.block)
            && self
                .eps
                .is_none_or(|(lo, hi)| (lo - 1e-9..=hi + 1e-9).contains(&r.epsilon_trans_permille))
    }

    fn name(&self) -> String {
        let mut s = self.file.display().to_string();
        if let Some(b) = &self.block {
            s += &format!(" block {b}");
        }
        if let Some((l, h)) = self.eps {
            s += &format!(" eps_trans {l}..{h} permille");
        }
        s
    }
}

/// A numeric column of `aggregate.csv` that runs can be compared on (named as the column).
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
#[value(rename_all = "snake_case")]
pub enum Metric {
    #[value(name = "gate_passings_per_100_cycles")]
    GatePassingsPer100Cycles,
    MeanFitness,
    Collisions,
    SensingShare,
    FinalSensingShare,
    #[value(name = "collisions_per_robot_per_1000")]
    CollisionsPerRobotPer1000,
    Speed,
    #[value(name = "best_window_gate_passings_per_100_cycles")]
    BestWindowGatePassingsPer100Cycles,
    #[value(name = "best_window_collisions_per_robot_per_1000")]
    BestWindowCollisionsPerRobotPer1000,
    BestWindowSensingShare,
    #[value(name = "guided_window_gate_passings_per_100_cycles")]
    GuidedWindowGatePassingsPer100Cycles,
}

impl Metric {
    pub fn of(self, r: &AggregateRow) -> f64 {
        match self {
            Metric::GatePassingsPer100Cycles => r.gate_passings_per_100_cycles,
            Metric::MeanFitness => r.mean_fitness,
            Metric::Collisions => r.collisions as f64,
            Metric::SensingShare => r.sensing_share,
            Metric::FinalSensingShare => r.final_sensing_share,
            Metric::CollisionsPerRobotPer1000 => r.collisions_per_robot_per_1000,
            Metric::Speed => r.speed,
            Metric::BestWindowGatePassingsPer100Cycles => {
                r.best_window_gate_passings_per_100_cycles
            }
            Metric::BestWindowCollisionsPerRobotPer1000 => {
                r.best_window_collisions_per_robot_per_1000
            }
            Metric::BestWindowSensingShare => r.best_window_sensing_share,
            Metric::GuidedWindowGatePassingsPer100Cycles => {
                r.guided_window_gate_passings_per_100_cycles
            }
        }
    }

    /// The column's name.
    pub fn name(self) -> String {
        use clap::ValueEnum;
        self.to_possible_value()
            .map(|v| v.get_name().to_string())
            .unwrap_or_default()
    }
}

/// Every run of an aggregate CSV; an error names the file and the row.
pub fn read_aggregate(file: &std::path::Path) -> Result<Vec<AggregateRow>> {
    let mut r =
        csv::Reader::from_path(file).with_context(|| format!("reading {}", file.display()))?;
    r.deserialize()
        .map(|row| {
            row.with_context(|| {
                format!(
                    "{}: not an aggregate.csv of this evoswarm version (aggregates written before the behaviour diagnostics lack their columns)",
                    file.display()
                )
            })
        })
        .collect()
}

/// The runs that a selection picks: (metric value, in the gate-passing group).
pub fn select(sel: &Selection, metric: Metric) -> Result<Vec<(f64, bool)>> {
    let mut out: Vec<(f64, bool)> = Vec::new();
    for r in read_aggregate(&sel.file)?.iter().filter(|r| sel.picks(r)) {
        let v = metric.of(r);
        if !v.is_finite() {
            return Err(anyhow!(
                "{}: the run of block {}, point {}, seed {} has {} = {v}; statistics need finite values",
                sel.file.display(),
                r.block,
                r.point,
                r.seed,
                metric.name()
            ));
        }
        out.push((v, r.gate_passing_group));
    }
    if out.len() < 2 {
        return Err(anyhow!(
            "{} selects {} runs; at least two are needed",
            sel.name(),
            out.len()
        ));
    }
    Ok(out)
}

/// `evoswarm compare`: prints the comparison of two selections.
pub fn compare_cmd(a: &Selection, b: &Selection, metric: Metric) -> Result<()> {
    let ra = select(a, metric)?;
    let rb = select(b, metric)?;
    let va: Vec<f64> = ra.iter().map(|r| r.0).collect();
    let vb: Vec<f64> = rb.iter().map(|r| r.0).collect();
    let c = compare(&va, &vb);
    let share =
        |r: &[(f64, bool)]| 100.0 * r.iter().filter(|x| x.1).count() as f64 / r.len() as f64;
    println!("metric: {}", metric.name());
    for (label, sel, n, mean, median, runs) in [
        ("A", a, c.n_a, c.mean_a, c.median_a, &ra),
        ("B", b, c.n_b, c.mean_b, c.median_b, &rb),
    ] {
        println!(
            "{label}: {} — {n} runs, mean {mean:.4}, median {median:.4}, {:.1}% in the gate-passing groups",
            sel.name(),
            share(runs)
        );
    }
    println!(
        "mean(A) − mean(B) = {:.4}, 95% CI [{:.4}, {:.4}] (Welch t = {:.3}, p = {:.4})",
        c.diff, c.ci95.0, c.ci95.1, c.welch_t, c.welch_p
    );
    println!(
        "Mann–Whitney U = {:.1}, z = {:.3}, two-sided p = {:.4}",
        c.u, c.z, c.p
    );
    println!(
        "effect size: rank-biserial r = {:.3}, P(A > B) = {:.3}, Hodges–Lehmann shift = {:.4}",
        c.rank_biserial, c.prob_superiority, c.hodges_lehmann
    );
    Ok(())
}

/// `evoswarm compare`.
#[derive(clap::Args)]
pub struct CompareArgs {
    /// FILE[:BLOCK[:EPS_LO-EPS_HI]], e.g. sweeps/paper/aggregate.csv:flexible:0.42-1.15
    pub a: Selection,
    /// The second selection, e.g. sweeps/paper/aggregate.csv:fixed
    pub b: Selection,
    /// The column of aggregate.csv to compare.
    #[arg(long, value_enum, default_value_t = Metric::GatePassingsPer100Cycles)]
    pub metric: Metric,
}

impl CompareArgs {
    pub fn run(self) -> Result<()> {
        compare_cmd(&self.a, &self.b, self.metric)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn selections_parse_file_block_and_range() {
        let s: Selection = "a.csv:flexible:0.4-1.2".parse().unwrap();
        assert_eq!(s.file, PathBuf::from("a.csv"));
        assert_eq!(s.block.as_deref(), Some("flexible"));
        assert_eq!(s.eps, Some((0.4, 1.2)));
        assert!("a.csv:x:1".parse::<Selection>().is_err());
    }

    fn row(block: &str, eps: f64, gate: f64) -> AggregateRow {
        AggregateRow {
            block: block.into(),
            point: format!("{eps}"),
            mode: robot_node::Mode::Flexible,
            epsilon_trans_permille: eps,
            seed: 1,
            robots: 30,
            cycles: 1000,
            gate_passings_per_100_cycles: gate,
            mean_fitness: 2.0 * gate,
            gate_passing_group: gate > 0.8,
            collisions: 7,
            checksum: "0123456789abcdef".into(),
            class: crate::swarm::behaviour::Class::GatePassing,
            sensing_share: 0.5,
            final_sensing_share: 0.25,
            best_senses: true,
            collisions_per_robot_per_1000: 3.0,
            speed: 0.75,
            best_window_gate_passings_per_100_cycles: 1.5,
            best_window_collisions_per_robot_per_1000: 4.0,
            best_window_sensing_share: 0.125,
            guided_window_gate_passings_per_100_cycles: 1.25,
            sensor_guided_gate_passing: true,
            kept: true,
            first_held_at: Some(30_000),
            lost_at: None,
            books_gate: 1.0,
            books_collisions: -0.5,
            books_not_moving: -0.25,
            books_evaporation: -0.125,
            books_inherited: 2.0,
            books_reset: 0.0,
        }
    }

    #[test]
    fn selections_read_the_rows_the_sweep_writes() {
        let dir = tempfile::tempdir().unwrap();
        let f = dir.path().join("aggregate.csv");
        let mut w = csv::Writer::from_path(&f).unwrap();
        for r in [
            row("flexible", 0.5, 1.0),
            row("flexible", 1.0, 0.5),
            row("flexible", 2.0, 0.25),
            row("fixed", 0.0, 0.75),
        ] {
            w.serialize(r).unwrap();
        }
        w.flush().unwrap();
        let sel: Selection = format!("{}:flexible:0.4-1.0", f.display()).parse().unwrap();
        let got = select(&sel, Metric::GatePassingsPer100Cycles).unwrap();
        assert_eq!(got, vec![(1.0, true), (0.5, false)]);
        let fit = select(&sel, Metric::MeanFitness).unwrap();
        assert_eq!(fit, vec![(2.0, true), (1.0, false)]);
        // One run is not a sample.
        let one: Selection = format!("{}:fixed", f.display()).parse().unwrap();
        let e = select(&one, Metric::Speed).unwrap_err().to_string();
        assert!(e.contains("selects 1 runs"), "{e}");
        // Issue 12: a NaN went into the statistics.
        let mut w = csv::Writer::from_path(&f).unwrap();
        w.serialize(row("fixed", 0.0, 0.5)).unwrap();
        w.serialize(row("fixed", 0.0, f64::NAN)).unwrap();
        w.flush().unwrap();
        let e = select(&one, Metric::GatePassingsPer100Cycles)
            .unwrap_err()
            .to_string();
        assert!(e.contains("gate_passings_per_100_cycles = NaN"), "{e}");
    }

    #[test]
    fn every_metric_is_an_aggregate_column() {
        let mut w = csv::Writer::from_writer(Vec::new());
        w.serialize(row("b", 1.0, 1.0)).unwrap();
        let text = String::from_utf8(w.into_inner().unwrap()).unwrap();
        let columns: Vec<&str> = text.lines().next().unwrap().split(',').collect();
        use clap::ValueEnum;
        for m in Metric::value_variants() {
            assert!(columns.contains(&m.name().as_str()), "{}", m.name());
        }
    }

    #[test]
    fn an_aggregate_without_the_diagnostics_is_refused_by_name() {
        let dir = tempfile::tempdir().unwrap();
        let f = dir.path().join("old.csv");
        std::fs::write(
            &f,
            "block,point,mode,epsilon_trans_permille,seed,robots,cycles,gate_passings_per_100_cycles,mean_fitness,gate_passing_group,collisions,checksum\nfixed,0,fixed,0,1,30,10,0.5,1,false,0,00\n",
        )
        .unwrap();
        let e = format!("{:#}", read_aggregate(&f).unwrap_err());
        assert!(e.contains("old.csv") && e.contains("class"), "{e}");
    }
}
