//! `evoswarm gpm-stats`: what a universal translator makes of the genes that mutation M grows,
//! and how robust its decodings are to one mutation event (docs/MODEL.md, "Sec. 3 — The
//! universal translators").
//!
//! Two tables:
//! - *decoding*: genes grown from empty by mutation M (Table 1, no selection: bytes near 0, as
//!   an evolving robot's genes are), decoded by each universal translator under the paper's
//!   condition-finishing rule and the rule before issue 10: the share of `true` edges, of
//!   sensing automata, the mean states and transitions;
//! - *robustness*: the share of single mutation events (those that change the gene) after which
//!   the decoded behaviour makes the same motions as before on fixed traces of sampled sensor
//!   rows, for each translator and each reading of M (`scope`), on grown genes and on the
//!   encoded hand-written behaviours (the wall follower and the avoider of
//!   `docs/results/baselines/`).
//!
//! Everything is a pure function of its arguments and the seed.

use anyhow::Result;
use rand::Rng;
use robot_node::automaton::{Behaviour, BehaviourCmd, Marb};
use robot_node::config::{MutationParams, Scope, Universal};
use robot_node::mutation::mutate_gene;
use robot_node::script::FinishRule;
use robot_node::translate::{dec, decode_with};

/// The decoding figures of one translator and rule.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct GpmStats {
    /// Share of all edges whose condition is the constant `true`.
    pub true_edges: f64,
    /// Share of the genes whose automaton senses (`robot_node::analysis`).
    pub sensing: f64,
    pub mean_states: f64,
    pub mean_transitions: f64,
}

/// Decodes `genes` with translator `u` under `rule`.
pub fn gpm_stats(genes: &[Vec<u8>], u: Universal, rule: FinishRule) -> GpmStats {
    let (mut edges, mut trues, mut sensing, mut states) = (0usize, 0usize, 0usize, 0usize);
    for g in genes {
        let a: Marb = decode_with(g, u.translator(), rule);
        for st in a.states() {
            for t in &st.out {
                edges += 1;
                trues += (t.cond == robot_node::condition::Condition::always()) as usize;
            }
        }
        states += a.len();
        sensing += robot_node::analysis::senses(&a) as usize;
    }
    let n = genes.len().max(1) as f64;
    GpmStats {
        true_edges: trues as f64 / edges.max(1) as f64,
        sensing: sensing as f64 / n,
        mean_states: states as f64 / n,
        mean_transitions: edges as f64 / n,
    }
}

/// Mutation M as the decoding table grows genes: Table 1's behavioural parameters under the
/// byte reading (the robustness table grows them under both readings).
pub fn growth() -> MutationParams {
    MutationParams::BEHAVIOUR.with_scope(Scope::Byte)
}

/// The mean length of `genes`, bytes.
fn mean_len(genes: &[Vec<u8>]) -> f64 {
    genes.iter().map(Vec::len).sum::<usize>() as f64 / genes.len().max(1) as f64
}

/// Genes grown from empty by `events` mutations M with parameters `p` (no selection).
pub fn grown_genes(n: usize, events: u64, seed: u64, p: &MutationParams) -> Vec<Vec<u8>> {
    (0..n)
        .map(|k| {
            let mut rng = robot_node::robot_rng(seed, k as u32);
            let mut g = Vec::new();
            for _ in 0..events {
                mutate_gene(&mut g, p, &mut rng);
            }
            g
        })
        .collect()
}

/// What a robot does in one cycle, as the world applies it (docs/MODEL.md, Sec. 5: Move drives
/// at most 4 mm, a turn turns at most 10°, Stop stands, Idle repeats the last motion): the
/// command and the effective amount.
pub type Motion = (BehaviourCmd, u8);

/// The motions of `b` on `rows`, from its initial state (the empty automaton stands).
pub fn motions(b: &Marb, rows: &[[u8; 7]]) -> Vec<Motion> {
    let mut q = None;
    let mut last: Motion = (BehaviourCmd::Stop, 0);
    rows.iter()
        .map(|row| {
            let op;
            (q, op) = b.act(q, row);
            last = match op.cmd {
                BehaviourCmd::Move => (op.cmd, op.x.min(4)),
                BehaviourCmd::TurnLeft | BehaviourCmd::TurnRight => (op.cmd, op.x.min(10)),
                BehaviourCmd::Stop => (op.cmd, 0),
                BehaviourCmd::Idle => last,
            };
            last
        })
        .collect()
}

/// `n` traces of `len` sensor rows: each sensor reads nothing (0) with probability ½, else a
/// value uniform in 1..=255, independently.
pub fn sensor_traces(n: usize, len: usize, seed: u64) -> Vec<Vec<[u8; 7]>> {
    let mut rng = robot_node::robot_rng(seed, u32::MAX - 1);
    (0..n)
        .map(|_| {
            (0..len)
                .map(|_| {
                    std::array::from_fn(|_| {
                        if rng.random_bool(0.5) {
                            0
                        } else {
                            rng.random_range(1..=255)
                        }
                    })
                })
                .collect()
        })
        .collect()
}

/// Robustness of one set of genes under one translator and mutation.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Robustness {
    /// Mutation events that changed a gene.
    pub events: usize,
    /// Of those, the events after which the behaviour made the same motions on every trace.
    pub unchanged: usize,
    /// Σ over the events of the share of trace rows whose motion changed.
    pub rows_changed: f64,
}

impl Robustness {
    /// The share of events that left the behaviour as it was.
    pub fn share(&self) -> f64 {
        self.unchanged as f64 / self.events.max(1) as f64
    }
    /// The mean share of rows whose motion an event changed (0 for an unchanged behaviour).
    pub fn distance(&self) -> f64 {
        self.rows_changed / self.events.max(1) as f64
    }
}

/// Applies `per_gene` gene-changing mutation events (M with `p`, redrawn until the gene
/// changes) to each of `genes`, decodes with `u` and compares the motions on `traces`.
pub fn robustness(
    genes: &[Vec<u8>],
    u: Universal,
    p: &MutationParams,
    per_gene: usize,
    traces: &[Vec<[u8; 7]>],
    seed: u64,
) -> Robustness {
    let t = u.translator();
    let mut r = Robustness::default();
    let motions_of =
        |b: &Marb| -> Vec<Vec<Motion>> { traces.iter().map(|tr| motions(b, tr)).collect() };
    let rows: usize = traces.iter().map(Vec::len).sum();
    for (k, g) in genes.iter().enumerate() {
        let mut rng = robot_node::robot_rng(seed ^ 0x005e_ed0f_4ab5, k as u32);
        let before = motions_of(&dec(g, t));
        for _ in 0..per_gene {
            // A mutation event that changes nothing cannot change the behaviour: only the
            // others count. Bounded, for parameters under which nothing ever changes.
            let changed = (0..100_000).find_map(|_| {
                let mut m = g.clone();
                mutate_gene(&mut m, p, &mut rng);
                (m != *g).then_some(m)
            });
            let Some(m) = changed else { break };
            r.events += 1;
            let after = motions_of(&dec(&m, t));
            let differ: usize = before
                .iter()
                .zip(&after)
                .map(|(a, b)| a.iter().zip(b).filter(|(x, y)| x != y).count())
                .sum();
            r.unchanged += (differ == 0) as usize;
            r.rows_changed += differ as f64 / rows.max(1) as f64;
        }
    }
    r
}

/// The hand-written behaviours of `docs/results/baselines/` that the robustness table encodes.
fn baselines() -> Vec<(&'static str, Marb)> {
    [
        (
            "wall follower, encoded",
            include_str!("../../docs/results/baselines/wall-follower.marb"),
        ),
        (
            "avoider, encoded",
            include_str!("../../docs/results/baselines/avoider.marb"),
        ),
    ]
    .into_iter()
    .map(|(name, text)| {
        let b = robot_node::text::parse::<Behaviour>(text).expect("a valid baseline");
        (name, b)
    })
    .collect()
}

/// `evoswarm gpm-stats`.
pub fn gpm_stats_cmd(genes: usize, events: &[u64], seed: u64, mutations: usize) -> Result<()> {
    println!(
        "decoding: {genes} genes per row grown by mutation M from empty (Table 1, scope byte, no selection); seed {seed}"
    );
    // Grown once per reading; the byte reading's sets serve both tables.
    let grown_under = |p: &MutationParams| -> Vec<(u64, Vec<Vec<u8>>)> {
        events
            .iter()
            .map(|&e| (e, grown_genes(genes, e, seed, p)))
            .collect()
    };
    let byte = growth();
    let gene = byte.with_scope(Scope::Gene);
    let grown = [
        (Scope::Byte, grown_under(&byte)),
        (Scope::Gene, grown_under(&gene)),
    ];
    decoding_table(&grown[0].1);
    robustness_table(&grown, &byte, mutations, seed);
    Ok(())
}

/// Genes grown by mutation M: per number of events, the genes.
type Grown = Vec<(u64, Vec<Vec<u8>>)>;

/// What each universal translator makes of the genes grown under the byte reading, under the
/// paper's finishing rule and the rule before issue 10.
fn decoding_table(grown: &Grown) {
    println!(
        "translator  events  mean |g|  rule                     true edges  sensing automata  states  transitions"
    );
    for u in Universal::ALL {
        for (e, g) in grown {
            let len = mean_len(g);
            for (name, rule) in [
                ("paper (standard values)", FinishRule::Standard),
                ("before issue 10 (true)", FinishRule::LegacyTrue),
            ] {
                let s = gpm_stats(g, u, rule);
                println!(
                    "{:<10}  {e:>6}  {len:>8.1}  {name:<23}  {:>9.1}%  {:>15.1}%  {:>6.2}  {:>11.2}",
                    u.name(),
                    s.true_edges * 100.0,
                    s.sensing * 100.0,
                    s.mean_states,
                    s.mean_transitions
                );
            }
        }
    }
}

/// How robust each translator's decodings are to one mutation event, per reading of M, for the
/// grown genes and the hand-written behaviours.
fn robustness_table(grown: &[(Scope, Grown)], byte: &MutationParams, mutations: usize, seed: u64) {
    let traces = sensor_traces(10, 50, seed);
    println!();
    println!(
        "robustness: share of single mutation events (ε and d of Table 1, redrawn until the gene changes) after which the decoded behaviour makes the same motions on 10 traces of 50 sensor rows (each sensor 0 or uniform 1..255); {mutations} events per grown gene, {} per hand-written one",
        mutations * 100
    );
    println!(
        "translator  scope  genes                          mean |g|  events  unchanged  rows changed"
    );
    for u in Universal::ALL {
        for (scope, grown) in grown {
            let p = byte.with_scope(*scope);
            let mut sets: Vec<(String, Vec<Vec<u8>>, usize)> = grown
                .iter()
                .map(|(e, g)| (format!("grown, {e} events"), g.clone(), mutations))
                .collect();
            for (name, b) in baselines() {
                sets.push((name.to_string(), vec![u.encode(&b)], mutations * 100));
            }
            if u == Universal::Blocks {
                sets.push((
                    "avoider, positional".to_string(),
                    vec![robot_node::universal::blocks::AVOIDER.to_vec()],
                    mutations * 100,
                ));
            }
            for (name, g, per) in sets {
                let len = mean_len(&g);
                let r = robustness(&g, u, &p, per, &traces, seed);
                println!(
                    "{:<10}  {:<5}  {name:<29}  {len:>8.1}  {:>6}  {:>8.1}%  {:>11.1}%",
                    u.name(),
                    scope.to_string(),
                    r.events,
                    r.share() * 100.0,
                    r.distance() * 100.0
                );
            }
        }
    }
}

/// `evoswarm gpm-stats`.
#[derive(clap::Args)]
pub struct GpmStatsArgs {
    /// Genes per length.
    #[arg(long, default_value_t = 2000)]
    pub genes: usize,
    /// Mutation events grown per gene (a run has cycles / t_mut = 3,000), comma-separated.
    #[arg(long, value_delimiter = ',', default_value = "300,3000")]
    pub events: Vec<u64>,
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Gene-changing mutation events per grown gene in the robustness table (100 × as many
    /// for each hand-written behaviour).
    #[arg(long, default_value_t = 5)]
    pub mutations: usize,
}

impl GpmStatsArgs {
    pub fn run(self) -> anyhow::Result<()> {
        gpm_stats_cmd(self.genes, &self.events, self.seed, self.mutations)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_papers_finishing_rule_makes_sensing_automata_and_no_true_edges() {
        let genes = grown_genes(300, 300, 7, &growth());
        let paper = gpm_stats(&genes, Universal::Triples, FinishRule::Standard);
        let old = gpm_stats(&genes, Universal::Triples, FinishRule::LegacyTrue);
        // True edges come only from TC now: rare. The old rule made most edges true.
        assert!(paper.true_edges < 0.1, "{paper:?}");
        assert!(old.true_edges > 0.4, "{old:?}");
        assert!(paper.sensing > 2.0 * old.sensing, "{paper:?} vs {old:?}");
        // The rule changes conditions, not the automaton's states.
        assert_eq!(paper.mean_states, old.mean_states);
    }

    #[test]
    fn motions_follow_the_worlds_caps_and_idle_repeats() {
        let b = robot_node::text::parse::<Behaviour>(
            "state 1 Move(9)\nstate 2 TurnLeft(40)\nstate 3 Idle\n1 -> 2 : h1 > 30\n2 -> 3 : true\n",
        )
        .unwrap();
        let rows = [[0; 7], [31, 0, 0, 0, 0, 0, 0], [0; 7], [0; 7]];
        assert_eq!(
            motions(&b, &rows),
            vec![
                (BehaviourCmd::Move, 4),
                (BehaviourCmd::TurnLeft, 10),
                (BehaviourCmd::TurnLeft, 10), // Idle: the turn again
                (BehaviourCmd::Move, 4),      // state 3 has no edge: back to 1
            ]
        );
        assert_eq!(
            motions(&Marb::new(), &rows[..1]),
            vec![(BehaviourCmd::Stop, 0)]
        );
    }

    #[test]
    fn wide_command_classes_make_the_encoded_wall_follower_more_robust() {
        // `blocks` writes an encoded automaton as triples with command classes 16 wide, `triples`
        // with classes 3 wide: a ±1..2 step turns fewer of its instructions into others
        // (the byte reading of M, whose events change a few bytes).
        let p = growth();
        let traces = sensor_traces(10, 50, 3);
        let (_, wall) = baselines().remove(0);
        let r = |u: Universal| robustness(&[u.encode(&wall)], u, &p, 400, &traces, 3);
        let (t, b) = (r(Universal::Triples), r(Universal::Blocks));
        assert_eq!(t.events, 400);
        assert!(
            b.share() > t.share() + 0.05,
            "blocks {b:?} vs triples {t:?}"
        );
        assert!(b.distance() < t.distance(), "blocks {b:?} vs triples {t:?}");
        // A gene that cannot change counts nothing (and does not loop).
        let none = MutationParams { epsilon: 0.0, ..p };
        assert_eq!(
            robustness(&[vec![1, 2]], Universal::Triples, &none, 3, &traces, 3).events,
            0
        );
    }
}
