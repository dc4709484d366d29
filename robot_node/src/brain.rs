//! One robot's whole onboard state and its cycle (DESIGN.md "One cycle").
//!
//! A [`Brain`] holds the genome (behaviour gene + translator gene), the current translator, the
//! behaviour automaton decoded from the gene, the current automaton state, the fitness and the
//! robot's own seeded generator. It knows nothing of the world: a [`Perception`] comes in, a
//! [`BehaviourOp`] goes out, and genomes are traded as [`GenomeOffer`]s.
//!
//! The order of one cycle `t` (cycles are numbered from 1), written once here in two halves that
//! every caller (the embedded runner, the ROS 2 robot node, the tests) calls in this sequence;
//! between them a caller trades offers (in one process, or over the network):
//!
//! ```text
//! brain.begin(t, &perception)      1. add the cycle's events (collisions, gate passings)
//!   -> (operation, own offer)      2. automaton transition on the 7 IR values; the operation
//!                                     of the state entered (Stop for the empty automaton)
//!                                  3. t % t_fit  == 0: fitness snapshot (using that operation)
//!                                  4. t % t_evap == 0: fitness halved
//!                                  5. t % t_repr == 0: this robot's genome offer
//! brain.finish(t, neighbour offers)
//!                                  6. t % t_repr == 0: the best of its own genome and the
//!                                     offers of its neighbours (made in step 5 of this cycle)
//!                                  7. t % t_trans == 0 (flexible GPM): translator mutation
//!                                  8. t % t_mut   == 0: behaviour mutation and retranslation
//!                                  9. Σ fitness += the fitness at the end of the cycle
//! ```
//!
//! Selection comes before mutation so that the genomes compared at a reproduction epoch are the
//! ones that were evaluated since the last mutation (with the default periods mutation and
//! reproduction fall on the same cycles); the translator mutates before the behaviour so that a
//! new translator is applied to the behaviour gene at once (see `docs/MODEL.md`).

use crate::automaton::{BehaviourCmd, BehaviourOp, Mapt, Marb};
use crate::config::{BrainConfig, Mode};
use crate::fitness::Fitness;
use crate::genome::Genome;
use crate::mutation::{mutate_automaton, mutate_gene, mutate_translator};
use crate::translate::dec;
use crate::universal::{encode_behaviour, encode_translator, universal};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use std::cell::OnceCell;
use std::sync::Arc;

/// The generator of robot `robot` in run `seed`: ChaCha8 seeded from the run seed, on stream
/// `robot + 1` (stream 0 belongs to the arena). Portable and stable across platforms.
pub fn robot_rng(seed: u64, robot: u32) -> ChaCha8Rng {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(robot as u64 + 1);
    rng
}

/// What a robot senses in one cycle.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Perception {
    /// IR sensors 1..7 (index 0 is sensor 1, the forward one), each 0..=255.
    pub ir: [u8; 7],
    /// Collisions since the last cycle.
    pub collisions: u32,
    /// Gate passings since the last cycle.
    pub passings: u32,
}

/// A robot's genome as it offers it to its neighbours at a reproduction epoch.
///
/// The whole [`Genome`] travels, automata included: in the flexible GPM the translator is state,
/// and the child clones the parent's.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GenomeOffer {
    pub robot: u32,
    /// `t / t_repr` of the epoch the offer was made in.
    pub epoch: u64,
    pub fitness: f64,
    pub genome: Genome,
}

/// Counters of what happened inside a brain (for monitoring and tests).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct BrainStats {
    /// Behaviour mutation events (every t_mut cycles).
    pub behaviour_mutations: u64,
    /// Behaviour mutation events that changed the gene (or, in M_old mode, the automaton).
    pub behaviour_changes: u64,
    /// Translator mutation events (every t_trans cycles, flexible GPM).
    pub translator_mutations: u64,
    /// Translator mutations that changed the translator automaton.
    pub translator_changes: u64,
    /// Translator mutations undone because they led to the empty translator.
    pub translator_undone: u64,
    /// Translator fixpoint iterations that hit the bound without converging.
    pub translator_unstable: u64,
    /// Total decodings in translator fixpoint iterations.
    pub translator_decodings: u64,
    /// Reproduction epochs in which a neighbour's genome was adopted.
    pub adoptions: u64,
}

/// What a robot reports of itself for monitoring and recording: plain numbers, cheap to copy
/// (the genome itself travels in a [`GenomeOffer`]).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Status {
    pub fitness: f64,
    /// States and transitions of the behaviour automaton (MARB).
    pub states: usize,
    pub transitions: usize,
    /// States of the translator automaton (MAPT).
    pub translator_states: usize,
    /// Gene lengths in bytes.
    pub behaviour_gene_len: usize,
    pub translator_gene_len: usize,
    /// The current state of the behaviour automaton (`None` before the first transition or for
    /// the empty automaton).
    pub state: Option<u8>,
    /// Whether the behaviour automaton senses: some reachable state's next state depends on
    /// the sensor values ([`crate::analysis`], decided exactly from the conditions).
    pub senses: bool,
    pub stats: BrainStats,
}

/// Why a robot cannot start from a given behaviour ([`Brain::start_from`]).
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum StartError {
    #[error(
        "the start translator does not decode the behaviour's gene to the behaviour (give a translator that reads genes as the universal translator does, or none)"
    )]
    NotDecodable,
    #[error(
        "a start translator has no meaning in mold mode (M_old mutates the behaviour automaton itself)"
    )]
    TranslatorInMold,
}

/// One robot's onboard state (see the module docs for its cycle).
#[derive(Clone, Debug)]
pub struct Brain {
    id: u32,
    config: Arc<BrainConfig>,
    genome: Genome,
    /// Set when the translator changed since the behaviour was last decoded.
    stale_behaviour: bool,
    state: Option<u8>,
    last_op: BehaviourOp,
    fitness: Fitness,
    rng: ChaCha8Rng,
    stats: BrainStats,
    /// Σ over the cycles finished so far of the fitness at the end of each (step 9).
    fitness_sum: f64,
    /// [`crate::analysis::senses`] of `behaviour`, computed when first asked for and forgotten
    /// whenever the behaviour is replaced.
    senses: OnceCell<bool>,
}

impl Brain {
    /// A robot at the start of a run (Sec. 5): empty behaviour gene, hence the empty behaviour
    /// automaton (it outputs Stop), and the universal translator `u` with its self-reproducing
    /// gene `g₀`. `config` must be valid ([`BrainConfig::validate`]).
    pub fn new(id: u32, seed: u64, config: Arc<BrainConfig>) -> Self {
        Brain {
            id,
            genome: Genome::paper_start(config.mode),
            config,
            stale_behaviour: false,
            state: None,
            last_op: BehaviourOp::STOP,
            fitness: Fitness::default(),
            rng: robot_rng(seed, id),
            stats: BrainStats::default(),
            fitness_sum: 0.0,
            senses: OnceCell::new(),
        }
    }

    /// Starts this robot from a given behaviour, and optionally a given translator, instead of
    /// the paper's start (empty behaviour, translator `u`): it carries genes that decode to
    /// exactly these automata. In the flexible and fixed GPM the translator gene is
    /// `encode_translator(t)` (so `dec_trans(g_trans, u) = t`; `g₀` for `u`) and the behaviour
    /// gene is `encode_behaviour(b)`, which `t` must decode to `b` (every translator that reads
    /// genes as `u` does; `u` itself always); in M_old mode the behaviour automaton is the
    /// genome and there is no translator.
    pub fn start_from(
        &mut self,
        behaviour: &Marb,
        translator: Option<&Mapt>,
    ) -> Result<(), StartError> {
        match self.config.mode {
            Mode::Mold => {
                if translator.is_some() {
                    return Err(StartError::TranslatorInMold);
                }
                self.set_behaviour(Arc::new(behaviour.clone()));
            }
            Mode::Flexible | Mode::Fixed => {
                let t = translator.unwrap_or(universal());
                let gene = encode_behaviour(behaviour);
                let decoded = dec(&gene, t);
                if decoded != *behaviour {
                    return Err(StartError::NotDecodable);
                }
                self.genome.translator_gene = encode_translator(t);
                self.genome.translator = Arc::new(t.clone());
                self.genome.behaviour_gene = gene;
                self.stale_behaviour = false;
                self.set_behaviour(Arc::new(decoded));
            }
        }
        Ok(())
    }

    /// Replaces the behaviour gene and decodes it with the current translator (for tools and
    /// tests that start from a given behaviour).
    pub fn set_behaviour_gene(&mut self, gene: Vec<u8>) {
        self.set_behaviour(Arc::new(dec(&gene, &self.genome.translator)));
        self.genome.behaviour_gene = gene;
    }

    /// Replaces the behaviour automaton; the automaton restarts in its initial state.
    fn set_behaviour(&mut self, b: Arc<Marb>) {
        self.genome.behaviour = b;
        self.state = None;
        self.senses = OnceCell::new();
    }

    /// Whether the behaviour automaton senses ([`crate::analysis::senses`]).
    pub fn senses(&self) -> bool {
        *self
            .senses
            .get_or_init(|| crate::analysis::senses(&self.genome.behaviour))
    }

    pub fn id(&self) -> u32 {
        self.id
    }
    pub fn config(&self) -> &BrainConfig {
        &self.config
    }
    pub fn fitness(&self) -> f64 {
        self.fitness.value
    }
    /// Σ over the cycles finished so far of the fitness at the end of each: the run's mean
    /// fitness is the mean of these over robots, divided by the cycles (DESIGN.md item 14).
    pub fn fitness_sum(&self) -> f64 {
        self.fitness_sum
    }
    /// Both genes and both automata.
    pub fn genome(&self) -> &Genome {
        &self.genome
    }
    pub fn behaviour_gene(&self) -> &[u8] {
        &self.genome.behaviour_gene
    }
    pub fn translator_gene(&self) -> &[u8] {
        &self.genome.translator_gene
    }
    pub fn translator(&self) -> &Mapt {
        &self.genome.translator
    }
    pub fn behaviour(&self) -> &Marb {
        &self.genome.behaviour
    }
    /// The current state of the behaviour automaton (`None` before the first step and after the
    /// automaton was replaced).
    pub fn state(&self) -> Option<u8> {
        self.state
    }
    /// The operation returned by the last [`Brain::act`].
    pub fn last_op(&self) -> BehaviourOp {
        self.last_op
    }
    pub fn stats(&self) -> &BrainStats {
        &self.stats
    }

    /// This robot's [`Status`] now.
    pub fn status(&self) -> Status {
        Status {
            fitness: self.fitness.value,
            states: self.genome.behaviour.len(),
            transitions: self.genome.behaviour.transition_count(),
            translator_states: self.genome.translator.len(),
            behaviour_gene_len: self.genome.behaviour_gene.len(),
            translator_gene_len: self.genome.translator_gene.len(),
            state: self.state,
            senses: self.senses(),
            stats: self.stats,
        }
    }

    /// The IR sensors the next [`Brain::act`] may read (bit `k` for sensor `k + 1`); the
    /// others cannot change what it does.
    pub fn sensors_needed(&self) -> u8 {
        self.genome.behaviour.sensors_read(self.state) as u8
    }

    /// Steps 1–4 of the cycle: events, transition, snapshot, evaporation (part of
    /// [`Brain::begin`]).
    pub fn act(&mut self, cycle: u64, p: &Perception) -> BehaviourOp {
        self.fitness.observe(p.collisions, p.passings);
        self.state = self.genome.behaviour.next(self.state, &p.ir);
        let op = self
            .state
            .and_then(|q| self.genome.behaviour.op(q))
            .unwrap_or(BehaviourOp::STOP);
        self.last_op = op;
        let c = &self.config;
        if cycle.is_multiple_of(c.t_fit) {
            self.fitness
                .snapshot(op.cmd == BehaviourCmd::Move, &c.fitness);
        }
        if cycle.is_multiple_of(c.t_evap) {
            self.fitness.evaporate();
        }
        op
    }

    pub fn is_reproduction_cycle(&self, cycle: u64) -> bool {
        cycle.is_multiple_of(self.config.t_repr)
    }

    /// Step 5: this robot's genome offer (part of [`Brain::begin`]; any cycle, for tools).
    pub fn offer(&self, cycle: u64) -> GenomeOffer {
        GenomeOffer {
            robot: self.id,
            epoch: cycle / self.config.t_repr,
            fitness: self.fitness.value,
            genome: self.genome.clone(),
        }
    }

    /// Step 6: selection among this robot's own genome and its neighbours' offers (8 parents,
    /// 1 child in the paper). The best fitness wins; ties go to the robot's own genome, then to
    /// the lower robot id; a NaN fitness never wins. Returns the id of the adopted parent when a
    /// neighbour's genome was taken.
    ///
    /// The child takes the parent's genes, translator, behaviour and fitness, and restarts its
    /// automaton in the initial state; its counters of events since the last snapshot stay (they
    /// belong to its body).
    pub fn select<'a>(&mut self, offers: impl IntoIterator<Item = &'a GenomeOffer>) -> Option<u32> {
        let own = self.fitness.value;
        let mut best: Option<&GenomeOffer> = None;
        let mut best_fit = if own.is_nan() { f64::NEG_INFINITY } else { own };
        for o in offers {
            if o.robot == self.id || o.fitness.is_nan() {
                continue;
            }
            let better = o.fitness > best_fit
                || (o.fitness == best_fit && best.is_some_and(|b| o.robot < b.robot));
            if better {
                best_fit = o.fitness;
                best = Some(o);
            }
        }
        let parent = best?;
        self.genome
            .behaviour_gene
            .clone_from(&parent.genome.behaviour_gene);
        self.genome
            .translator_gene
            .clone_from(&parent.genome.translator_gene);
        self.genome.translator = Arc::clone(&parent.genome.translator);
        self.set_behaviour(Arc::clone(&parent.genome.behaviour));
        self.stale_behaviour = false;
        self.fitness.value = parent.fitness;
        self.stats.adoptions += 1;
        Some(parent.robot)
    }

    /// Steps 7–8: translator mutation (flexible GPM, every t_trans) and behaviour mutation
    /// (every t_mut), each followed by its retranslation (part of [`Brain::finish`]).
    fn develop(&mut self, cycle: u64) {
        let c = Arc::clone(&self.config);
        if c.mode == Mode::Flexible && cycle.is_multiple_of(c.t_trans) {
            let mut t = (*self.genome.translator).clone();
            let r = mutate_translator(
                &mut self.genome.translator_gene,
                &mut t,
                &c.translator_mutation,
                c.max_retranslations,
                &mut self.rng,
            );
            self.stats.translator_mutations += 1;
            self.stats.translator_decodings += r.decodings as u64;
            self.stats.translator_undone += r.undone as u64;
            self.stats.translator_unstable += (!r.stable && !r.undone) as u64;
            if r.changed {
                self.stats.translator_changes += 1;
                self.genome.translator = Arc::new(t);
                self.stale_behaviour = true;
            }
        }
        if cycle.is_multiple_of(c.t_mut) {
            self.stats.behaviour_mutations += 1;
            match c.mode {
                Mode::Mold => {
                    let mut a = (*self.genome.behaviour).clone();
                    if mutate_automaton(&mut a, &c.mold, &mut self.rng).is_some()
                        && a != *self.genome.behaviour
                    {
                        self.stats.behaviour_changes += 1;
                        self.set_behaviour(Arc::new(a));
                    }
                }
                Mode::Flexible | Mode::Fixed => {
                    let m = mutate_gene(
                        &mut self.genome.behaviour_gene,
                        &c.behaviour_mutation,
                        &mut self.rng,
                    );
                    let gene_changed = m.changed > 0 || m.appended || m.deleted;
                    self.stats.behaviour_changes += gene_changed as u64;
                    // Retranslation after every mutation; skipped only when neither the gene
                    // nor the translator changed, as it would then give the same automaton.
                    if gene_changed || self.stale_behaviour {
                        let b = dec(&self.genome.behaviour_gene, &self.genome.translator);
                        self.stale_behaviour = false;
                        if b != *self.genome.behaviour {
                            self.set_behaviour(Arc::new(b));
                        }
                    }
                }
            }
        }
    }

    /// Steps 1–5 of the cycle: the operation, and on reproduction cycles this robot's offer.
    pub fn begin(&mut self, cycle: u64, p: &Perception) -> (BehaviourOp, Option<GenomeOffer>) {
        let op = self.act(cycle, p);
        let offer = self.is_reproduction_cycle(cycle).then(|| self.offer(cycle));
        (op, offer)
    }

    /// Steps 6–9 of the cycle: on reproduction cycles the selection among `offers` (the
    /// neighbours' offers of this cycle; see [`Brain::select`]), then mutation and the fitness
    /// sum. Returns the adopted parent, if any.
    pub fn finish<'a>(
        &mut self,
        cycle: u64,
        offers: impl IntoIterator<Item = &'a GenomeOffer>,
    ) -> Option<u32> {
        let parent = if self.is_reproduction_cycle(cycle) {
            self.select(offers)
        } else {
            None
        };
        self.develop(cycle);
        self.fitness_sum += self.fitness.value;
        parent
    }

    /// A whole cycle for a robot without neighbours.
    pub fn step(&mut self, cycle: u64, p: &Perception) -> BehaviourOp {
        let (op, _) = self.begin(cycle, p);
        self.finish(cycle, []);
        op
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::universal::initial_translator_gene;
    use proptest::prelude::*;

    fn config(mode: Mode) -> Arc<BrainConfig> {
        Arc::new(BrainConfig {
            mode,
            ..BrainConfig::default()
        })
    }

    fn perception(t: u64) -> Perception {
        let x = (t * 37 % 256) as u8;
        Perception {
            ir: [x, x / 2, 0, 3, 200, x / 3, 9],
            collisions: t.is_multiple_of(97) as u32,
            passings: t.is_multiple_of(211) as u32,
        }
    }

    /// Runs a lone brain for `n` cycles and returns (ops, fitness, genes) trace.
    fn trace(
        seed: u64,
        mode: Mode,
        n: u64,
    ) -> (Vec<BehaviourOp>, Vec<f64>, Vec<u8>, Vec<u8>, BrainStats) {
        let mut b = Brain::new(3, seed, config(mode));
        let mut ops = Vec::new();
        let mut fit = Vec::new();
        for t in 1..=n {
            ops.push(b.step(t, &perception(t)));
            fit.push(b.fitness());
        }
        (
            ops,
            fit,
            b.behaviour_gene().to_vec(),
            b.translator_gene().to_vec(),
            *b.stats(),
        )
    }

    #[test]
    fn starts_empty_with_u_and_stands_still() {
        let mut b = Brain::new(0, 1, config(Mode::Flexible));
        assert!(b.behaviour().is_empty());
        assert_eq!(b.translator(), universal());
        assert_eq!(b.translator_gene(), initial_translator_gene());
        // Empty automaton → Stop; the non-moving punishment every t_fit, halved every t_evap.
        for t in 1..=49 {
            assert_eq!(b.act(t, &Perception::default()), BehaviourOp::STOP);
        }
        assert_eq!(b.fitness(), 0.0);
        b.act(50, &Perception::default());
        assert_eq!(b.fitness(), -1.0);
    }

    #[test]
    fn same_seed_same_trajectory_other_seed_differs() {
        for mode in [Mode::Flexible, Mode::Fixed, Mode::Mold] {
            let a = trace(42, mode, 20_000);
            let b = trace(42, mode, 20_000);
            assert_eq!(a.0, b.0);
            assert_eq!(a.1, b.1);
            assert_eq!(a.2, b.2);
            assert_eq!(a.3, b.3);
            let c = trace(43, mode, 20_000);
            assert!(
                a.2 != c.2 || a.3 != c.3 || a.0 != c.0,
                "{mode}: seeds 42 and 43 gave the same run"
            );
        }
    }

    #[test]
    fn modes_mutate_what_they_should() {
        let (_, _, bg, _, s) = trace(5, Mode::Flexible, 30_000);
        assert_eq!(s.behaviour_mutations, 300);
        assert_eq!(s.translator_mutations, 30);
        assert!(!bg.is_empty(), "the behaviour gene grows from empty");
        assert!(s.translator_decodings >= 30);
        let (_, _, _, tg, s) = trace(5, Mode::Fixed, 30_000);
        assert_eq!(s.translator_mutations, 0);
        assert_eq!(tg, initial_translator_gene());
        let (_, _, bg, tg, s) = trace(5, Mode::Mold, 30_000);
        assert!(bg.is_empty() && tg.is_empty());
        assert!(s.behaviour_changes > 100);
    }

    #[test]
    fn a_given_behaviour_is_executed() {
        let fig5a = crate::text::parse::<crate::automaton::Behaviour>(
            "state 1 Move(1)\nstate 2 TurnLeft(1)\n1 -> 2 : h1 > 30\n2 -> 1 : h1 <= 30\n",
        )
        .unwrap();
        let mut b = Brain::new(0, 1, config(Mode::Fixed));
        b.set_behaviour_gene(encode_behaviour(&fig5a));
        assert_eq!(b.behaviour(), &fig5a);
        let mut p = Perception::default();
        assert_eq!(b.act(1, &p).cmd, BehaviourCmd::Move);
        p.ir[0] = 31;
        assert_eq!(b.act(2, &p).cmd, BehaviourCmd::TurnLeft);
        assert_eq!(b.state(), Some(2));
    }

    #[test]
    fn a_robot_starts_from_a_given_behaviour_and_translator() {
        let wall = crate::text::parse::<crate::automaton::Behaviour>(
            "state 1 Move(4)\nstate 2 TurnLeft(10)\n1 -> 2 : h1 >= 30\n2 -> 1 : (h1 < 30 AND h7 < 5)\n",
        )
        .unwrap();
        for mode in [Mode::Flexible, Mode::Fixed, Mode::Mold] {
            let mut b = Brain::new(0, 1, config(mode));
            b.start_from(&wall, None).unwrap();
            assert_eq!(b.behaviour(), &wall, "{mode}");
            assert!(b.senses());
            if mode != Mode::Mold {
                assert_eq!(dec(b.behaviour_gene(), b.translator()), wall);
                assert_eq!(b.translator(), universal());
                assert_eq!(b.translator_gene(), initial_translator_gene());
            }
        }
        // A translator that does not read genes as u does cannot decode the behaviour's gene.
        let nxt_only =
            crate::text::parse::<crate::automaton::Translation>("state 1 NXT\n").unwrap();
        let mut b = Brain::new(0, 1, config(Mode::Flexible));
        assert_eq!(
            b.start_from(&wall, Some(&nxt_only)),
            Err(StartError::NotDecodable)
        );
        let mut m = Brain::new(0, 1, config(Mode::Mold));
        assert_eq!(
            m.start_from(&wall, Some(universal())),
            Err(StartError::TranslatorInMold)
        );
        // u given explicitly is the default start translator.
        b.start_from(&wall, Some(universal())).unwrap();
        assert_eq!(b.translator_gene(), initial_translator_gene());
    }

    #[test]
    fn selection_takes_the_best_with_deterministic_ties() {
        let cfg = config(Mode::Flexible);
        let mk = |id: u32, fit: f64, gene: Vec<u8>| {
            let mut b = Brain::new(id, 9, Arc::clone(&cfg));
            b.set_behaviour_gene(gene);
            b.fitness.value = fit;
            b
        };
        let mut me = mk(5, 2.0, vec![0, 1, 1]);
        let o3 = mk(3, 7.0, vec![0, 2, 2]).offer(100);
        let o1 = mk(1, 7.0, vec![0, 3, 3]).offer(100);
        let o9 = mk(9, 1.0, vec![0, 4, 4]).offer(100);
        // Tie at 7.0 between robots 3 and 1: the lower id wins, in any order of offers.
        assert_eq!(me.clone().select([&o3, &o1, &o9]), Some(1));
        assert_eq!(me.select([&o9, &o1, &o3]), Some(1));
        assert_eq!(me.fitness(), 7.0);
        assert_eq!(me.behaviour_gene(), &[0, 3, 3]);
        assert_eq!(me.behaviour(), &*o1.genome.behaviour);
        assert_eq!(me.state(), None);
        // A tie with the robot's own genome keeps its own.
        let mut me2 = mk(0, 7.0, vec![0, 1, 1]);
        assert_eq!(me2.select([&o3, &o1]), None);
        let mut nan = o1.clone();
        nan.fitness = f64::NAN;
        assert_eq!(mk(2, -100.0, vec![]).select([&nan]), None);
    }

    #[test]
    fn the_cycle_driver_offers_and_selects_on_reproduction_cycles_only() {
        let cfg = config(Mode::Fixed);
        let mut rich = Brain::new(1, 9, Arc::clone(&cfg));
        rich.fitness.value = 50.0;
        let offer = rich.offer(100);
        let mut me = Brain::new(0, 9, Arc::clone(&cfg));
        let (_, own) = me.begin(99, &Perception::default());
        assert!(own.is_none());
        // Outside a reproduction cycle an offer is ignored.
        assert_eq!(me.finish(99, [&offer]), None);
        let (_, own) = me.begin(100, &Perception::default());
        assert_eq!(own.map(|o| o.epoch), Some(1));
        assert_eq!(me.finish(100, [&offer]), Some(1));
        assert_eq!(me.fitness(), 50.0);
        // Σ fitness over the two finished cycles: 0 after cycle 99, the adopted 50 after 100.
        assert_eq!(me.fitness_sum(), 50.0);
    }

    #[test]
    fn offers_round_trip_exactly() {
        let mut b = Brain::new(7, 3, config(Mode::Flexible));
        for t in 1..=5_000 {
            b.step(t, &perception(t));
        }
        let o = b.offer(5_000);
        let json = serde_json::to_string(&o).unwrap();
        let back: GenomeOffer = serde_json::from_str(&json).unwrap();
        assert_eq!(back, o);
    }

    proptest! {
        /// An offer from outside, corrupted anywhere: it is refused with an error or read as a
        /// valid offer that round-trips, never a panic or an automaton that breaks later.
        #[test]
        fn corrupted_offers_are_refused_or_valid(
            edits in proptest::collection::vec((any::<prop::sample::Index>(), any::<u8>()), 1..6),
        ) {
            let mut b = Brain::new(7, 3, config(Mode::Flexible));
            for t in 1..=3_000 {
                b.step(t, &perception(t));
            }
            let mut json = serde_json::to_vec(&b.offer(3_000)).unwrap();
            for (at, byte) in edits {
                let i = at.index(json.len());
                json[i] = byte;
            }
            if let Ok(o) = serde_json::from_slice::<GenomeOffer>(&json) {
                // Accepted: the automata inside are valid and the offer reads back the same.
                prop_assert!(Marb::from_states(o.genome.behaviour.states().to_vec()).is_ok());
                prop_assert!(Mapt::from_states(o.genome.translator.states().to_vec()).is_ok());
                let again = serde_json::to_string(&o).unwrap();
                prop_assert_eq!(serde_json::from_str::<GenomeOffer>(&again).unwrap(), o);
            }
        }
    }
}
