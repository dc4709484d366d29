//! Time courses of a set of runs (issue 41): each run's `timeseries.csv` cut into equal bins
//! of cycles ([`bin_run`]), and per bin the mean over the runs with a 95 % confidence band of
//! that mean ([`Course`]); and the retention curve, the share of runs that hold sensor-guided
//! gate passing at each cycle and the share that ever had by then ([`Retention`]). The sweep
//! draws both from its runs' files (`crate::results::plot::time_course`,
//! `crate::results::plot::retention`).

use crate::results::timeseries::Row;
use serde::Serialize;
use statrs::distribution::{ContinuousCDF, StudentsT};

/// The measures of a time course, in the order of [`Bin::values`] (the names of
/// `timecourse.csv`'s `measure` column): gate passings per 100 cycles (swarm), collisions per
/// robot per 1,000 cycles, the sensing share, the mean fitness, and the six fitness flows.
pub const MEASURES: [&str; 10] = [
    "gate_passings_per_100_cycles",
    "collisions_per_robot_per_1000",
    "sensing_share",
    "mean_fitness",
    "snapshot_gate",
    "snapshot_collisions",
    "snapshot_not_moving",
    "evaporation",
    "inherited",
    "reset",
];

/// The measures of one run over one bin: [`MEASURES`] in order; the fitness terms as the
/// change of the mean fitness per robot and 1,000 cycles.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Bin {
    pub values: [f64; 10],
}

/// Cuts a run's rows into `bins` stretches of `width` cycles (a row belongs to the stretch its
/// cycle ends in; the last stretch takes what is left) for a run of `robots`; an empty stretch
/// is NaN.
pub fn bin_run(rows: &[Row], robots: usize, width: u64, bins: usize) -> Vec<Bin> {
    let width = width.max(1);
    let bins = bins.max(1);
    let mut sums = vec![([0.0f64; 10], 0u64, 0u64, 0usize); bins];
    let mut last = 0u64;
    for r in rows {
        let k = (((r.cycle.max(1) - 1) / width) as usize).min(bins - 1);
        let len = r.cycle - last;
        last = r.cycle;
        let s = &mut sums[k];
        s.0[0] += r.gate_passings as f64;
        s.0[1] += r.collisions as f64;
        s.0[2] += r.sensing_share;
        s.0[3] += r.mean_fitness;
        for (j, v) in r.books().to_array().into_iter().enumerate() {
            s.0[4 + j] += v;
        }
        s.1 += len;
        s.3 += 1;
        s.2 = r.cycle;
    }
    sums.into_iter()
        .map(|(v, len, _, rows)| {
            if rows == 0 || len == 0 {
                return Bin {
                    values: [f64::NAN; 10],
                };
            }
            let cycles = len as f64;
            let mut out = [0.0; 10];
            out[0] = v[0] * 100.0 / cycles;
            out[1] = v[1] * 1000.0 / cycles / robots.max(1) as f64;
            out[2] = v[2] / rows as f64;
            out[3] = v[3] / rows as f64;
            for j in 4..10 {
                out[j] = v[j] * 1000.0 / cycles;
            }
            Bin { values: out }
        })
        .collect()
}

/// One measure in one bin over a set of runs.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Band {
    /// Runs with a value in the bin.
    pub n: usize,
    pub mean: f64,
    /// The 95 % confidence interval of the mean (Student's t; the mean itself for one run).
    pub lo: f64,
    pub hi: f64,
}

impl Band {
    pub fn of(values: impl Iterator<Item = f64>) -> Band {
        let v: Vec<f64> = values.filter(|x| x.is_finite()).collect();
        let (mean, sd) = crate::util::stats::mean_sd(&v);
        let half = if v.len() >= 2 {
            let t = StudentsT::new(0.0, 1.0, (v.len() - 1) as f64)
                .map(|t| t.inverse_cdf(0.975))
                .unwrap_or(1.96);
            t * sd / (v.len() as f64).sqrt()
        } else {
            0.0
        };
        Band {
            n: v.len(),
            mean,
            lo: mean - half,
            hi: mean + half,
        }
    }
}

/// The time course of a group of runs: per bin, each measure's [`Band`].
#[derive(Clone, Debug, PartialEq)]
pub struct Course {
    pub label: String,
    /// The last cycle of each bin.
    pub ends: Vec<u64>,
    /// `bands[bin][measure]`.
    pub bands: Vec<[Band; 10]>,
}

impl Course {
    /// The course of runs already binned alike (`runs[run][bin]`), bins ending at `ends`.
    pub fn of(label: &str, ends: Vec<u64>, runs: &[Vec<Bin>]) -> Course {
        let bands = (0..ends.len())
            .map(|b| {
                std::array::from_fn(|m| {
                    Band::of(runs.iter().filter_map(|r| r.get(b)).map(|x| x.values[m]))
                })
            })
            .collect();
        Course {
            label: label.to_string(),
            ends,
            bands,
        }
    }
}

/// The retention curve of a group of runs (from each run's `behaviour.held` stretches).
#[derive(Clone, Debug, PartialEq)]
pub struct Retention {
    pub label: String,
    pub runs: usize,
    /// `(cycle, share holding sensor-guided gate passing at that cycle, share that had held it
    /// at or before it)`.
    pub points: Vec<(u64, f64, f64)>,
}

impl Retention {
    /// At each cycle of `at`, over runs given by their held stretches (`[first, last]` window
    /// ends, in order).
    pub fn of(label: &str, at: &[u64], held: &[&[[u64; 2]]]) -> Retention {
        let n = held.len().max(1) as f64;
        let points = at
            .iter()
            .map(|&t| {
                let holding = held
                    .iter()
                    .filter(|h| h.iter().any(|[a, z]| (*a..=*z).contains(&t)))
                    .count();
                let ever = held
                    .iter()
                    .filter(|h| h.first().is_some_and(|[a, _]| *a <= t))
                    .count();
                (t, holding as f64 / n, ever as f64 / n)
            })
            .collect();
        Retention {
            label: label.to_string(),
            runs: held.len(),
            points,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(cycle: u64, passings: u64, collisions: u64, gate: f64, fitness: f64) -> Row {
        Row {
            cycle,
            gate_passings: passings,
            collisions,
            mean_fitness: fitness,
            max_fitness: fitness,
            mean_states: 0.0,
            mean_transitions: 0.0,
            mean_behaviour_gene: 0.0,
            mean_translator_gene: 0.0,
            mean_translator_states: 0.0,
            behaviour_changes: 0,
            translator_changes: 0,
            adoptions: 0,
            sensing_share: 0.5,
            speed: 0.0,
            missing_robots: 0,
            cycles_stood_still: 0,
            best_senses: true,
            snapshot_gate: gate,
            snapshot_collisions: 0.0,
            snapshot_not_moving: 0.0,
            evaporation: 0.0,
            inherited: 0.0,
            reset: 0.0,
        }
    }

    #[test]
    fn bins_average_their_rows_and_bands_hold_the_mean() {
        // 4 rows of 100 cycles, 2 robots, 2 bins of 200 cycles.
        let rows = [
            row(100, 1, 2, 10.0, 1.0),
            row(200, 3, 0, 0.0, 3.0),
            row(300, 0, 4, 0.0, 5.0),
            row(400, 0, 0, 0.0, 7.0),
        ];
        let b = bin_run(&rows, 2, 200, 2);
        assert_eq!(b.len(), 2);
        assert_eq!(b[0].values[0], 2.0, "4 passings over 200 cycles");
        assert_eq!(b[0].values[1], 5.0, "2 collisions, 2 robots, 200 cycles");
        assert_eq!(b[0].values[3], 2.0);
        assert_eq!(b[0].values[4], 50.0, "10 per robot over 200 cycles");
        assert_eq!(b[1].values[3], 6.0);
        // A bin without rows is NaN and does not count.
        let short = bin_run(&rows[..2], 2, 200, 2);
        assert!(short[1].values[0].is_nan());
        let c = Course::of("x", vec![200, 400], &[b.clone(), short]);
        assert_eq!((c.bands[1][3].n, c.bands[1][3].mean), (1, 6.0));
        assert_eq!(c.bands[0][3].n, 2);
        let band = Band::of([1.0, 2.0, 3.0].into_iter());
        assert!(band.lo < 2.0 && band.hi > 2.0 && (band.hi - 2.0 - (2.0 - band.lo)).abs() < 1e-12);
        // t(2) at 97.5 % is 4.303: half-width 4.303 · 1 / √3.
        assert!(
            (band.hi - 2.0 - 4.302_652_7 / 3f64.sqrt()).abs() < 1e-6,
            "{band:?}"
        );
    }

    #[test]
    fn retention_counts_runs_holding_and_runs_that_ever_held() {
        let a: &[[u64; 2]] = &[[30_000, 60_000], [90_000, 90_000]];
        let b: &[[u64; 2]] = &[[60_000, 300_000]];
        let c: &[[u64; 2]] = &[];
        let r = Retention::of("g", &[30_000, 60_000, 75_000, 90_000, 300_000], &[a, b, c]);
        let shares: Vec<(f64, f64)> = r.points.iter().map(|p| (p.1 * 3.0, p.2 * 3.0)).collect();
        assert_eq!(
            shares,
            [(1.0, 1.0), (2.0, 2.0), (1.0, 2.0), (2.0, 2.0), (1.0, 2.0)]
        );
        assert_eq!(r.runs, 3);
    }
}
