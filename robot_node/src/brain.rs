//! One robot's whole onboard state and its cycle.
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
//!                                  5. reproduction cycle: this robot's genome offer
//! brain.finish(t, offers)
//!                                  6. encounters: keep the offers heard (newest per sender);
//!                                     reproduction cycle: (a) memory genome update, (b) the
//!                                     best of its own genome and the offers (epochs: its
//!                                     neighbours' of step 5 of this cycle; encounters: those
//!                                     heard since its last reproduction), (c) recombination
//!                                     of the two best, (d) the memory genome back if fitter
//!                                  7. t % t_trans == 0 (flexible GPM): translator mutation
//!                                  8. t % t_mut   == 0: behaviour mutation and retranslation
//!                                  9. Σ fitness += the fitness at the end of the cycle
//! ```
//!
//! A reproduction cycle is `t % t_repr == 0` for every robot with epoch selection (the paper),
//! and `(t + phase) % t_repr == 0` with encounter selection, each robot on its own phase.
//! Memory genome and recombination are off by default (the paper's setting), and then step 6 is
//! the paper's selection exactly.
//!
//! Selection comes before mutation so that the genomes compared at a reproduction epoch are the
//! ones that were evaluated since the last mutation (with the default periods mutation and
//! reproduction fall on the same cycles); the translator mutates before the behaviour so that a
//! new translator is applied to the behaviour gene at once (see `docs/MODEL.md`).

use crate::automaton::{BehaviourCmd, BehaviourOp, Mapt, Marb};
use crate::config::{BrainConfig, Control, FreshFitness, Mode, Selection};
use crate::fitness::{Fitness, Replaced};
use crate::genome::Genome;
use crate::mutation::{mutate_automaton, mutate_gene, mutate_translator};
use crate::recombination::recombine;
use crate::selection::{self, Adoption, GenomeOffer};
use crate::translate::dec;
use rand::{Rng, SeedableRng};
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
    /// Children made by recombining two parents (`recombination > 0`).
    pub recombinations: u64,
    /// Reproductions at which the memory genome came back (`memory = true`).
    pub memory_restores: u64,
    /// Cycles this robot's body stood still while its brain was off (a robot process that was
    /// down and resumed from its state, [`Brain::stand_still`]); 0 in an undisturbed run.
    #[serde(default)]
    pub cycles_stood_still: u64,
    /// The newest adoption (the lineage a viewer follows); `None` before the first.
    #[serde(default)]
    pub last_adoption: Option<Adoption>,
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
    /// The fitness by cause since the start (`crate::fitness::Books`; `fitness` is their sum).
    #[serde(default)]
    pub books: crate::fitness::Books,
    /// Σ over the cycles finished of the fitness's stock by origin at the end of each (step 9;
    /// `crate::fitness::Fitness::live`), term by term: they sum to the fitness sum, and so
    /// split the run's mean fitness by cause.
    #[serde(default)]
    pub books_sum: crate::fitness::Books,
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
    #[error("the start genome: {0}")]
    Bound(#[from] crate::genome::BoundError),
}

/// Everything a [`Brain`] carries from one cycle to the next, as plain data: what a robot
/// writes to its state file and a checkpoint holds, so that [`Brain::restore`] continues the
/// very same run. The configuration is not part of it (it comes with the run); the caches are
/// rebuilt.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BrainState {
    pub robot: u32,
    /// The last cycle finished (0 before the first).
    pub cycle: u64,
    pub genome: Genome,
    pub stale_behaviour: bool,
    /// The behaviour automaton's current state.
    pub state: Option<u8>,
    pub last_op: BehaviourOp,
    pub fitness: Fitness,
    /// The robot's generator at its position in the stream.
    pub rng: ChaCha8Rng,
    pub stats: BrainStats,
    pub fitness_sum: f64,
    /// State files written before issue 41 start it at 0.
    #[serde(default)]
    pub books_sum: crate::fitness::Books,
    pub phase: u64,
    pub heard: Vec<GenomeOffer>,
    pub memory: Option<(Genome, f64)>,
}

/// Why a [`BrainState`] cannot be restored.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum RestoreError {
    #[error("the state is robot {found}'s, not robot {expected}'s")]
    Robot { expected: u32, found: u32 },
    #[error(
        "the state's reproduction phase {phase} is out of range for t_repr = {t_repr} (allowed: \
         0..t_repr with encounter selection, 0 with epochs): was it written with another \
         configuration?"
    )]
    Phase { phase: u64, t_repr: u64 },
    #[error("the state's {what}: {bound}")]
    Bound {
        what: &'static str,
        bound: crate::genome::BoundError,
    },
}

/// The IR sensors each current state's transitions read (bit `k` for sensor `k + 1`; entry 0:
/// before the first transition).
fn reads_of(b: &Marb) -> [u8; 256] {
    // Seven sensors: every mask fits in a byte.
    b.sensors_read_table().map(|m| m as u8)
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
    /// The same sum of the fitness's stock by origin, term by term ([`Status::books_sum`]).
    books_sum: crate::fitness::Books,
    /// [`crate::analysis::senses`] of `behaviour`, computed when first asked for and forgotten
    /// whenever the behaviour is replaced.
    senses: OnceCell<bool>,
    /// `behaviour.sensors_read_table()`, made whenever the behaviour is replaced (every cycle
    /// asks it; [`Brain::sensors_needed`]).
    reads: [u8; 256],
    /// Encounter selection: the phase of this robot's reproduction timer (`0..t_repr`, drawn
    /// from its own stream); 0 with epoch selection.
    phase: u64,
    /// Encounter selection: the offers heard since the last reproduction, the newest per
    /// sender, in the order first heard.
    heard: Vec<GenomeOffer>,
    /// The memory genome and its fitness (evaporating with the robot's own), when `memory`:
    /// the best genome with a positive fitness since the memory was last used.
    memory: Option<(Genome, f64)>,
}

impl Brain {
    /// A robot at the start of a run (Sec. 5): empty behaviour gene, hence the empty behaviour
    /// automaton (it outputs Stop), and the universal translator `u` with its self-reproducing
    /// gene `g₀`. `config` must be valid ([`BrainConfig::validate`]).
    pub fn new(id: u32, seed: u64, config: Arc<BrainConfig>) -> Self {
        let mut rng = robot_rng(seed, id);
        // Drawn only for encounter selection, so that the paper's runs keep their streams.
        let phase = match config.selection {
            Selection::Epochs => 0,
            Selection::Encounters => rng.random_range(0..config.t_repr),
        };
        Brain {
            id,
            genome: Genome::paper_start(config.mode, config.universal),
            config,
            stale_behaviour: false,
            state: None,
            last_op: BehaviourOp::STOP,
            fitness: Fitness::default(),
            rng,
            stats: BrainStats::default(),
            fitness_sum: 0.0,
            books_sum: Default::default(),
            senses: OnceCell::new(),
            reads: [0; 256],
            phase,
            heard: Vec::new(),
            memory: None,
        }
    }

    /// Starts this robot from a given behaviour, and optionally a given translator, instead of
    /// the paper's start (empty behaviour, translator `u` = `brain.universal`): it carries genes
    /// that decode to exactly these automata. In the flexible and fixed GPM the translator gene
    /// is `u.encode(t)` (so `dec_trans(g_trans, u) = t`; `g₀` for `u`) and the behaviour gene is
    /// `u.encode(b)`, which `t` must decode to `b` (every translator that reads genes as `u`
    /// does; `u` itself always); in M_old mode the behaviour automaton is the genome and there
    /// is no translator.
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
                let u = self.config.universal;
                let t = translator.unwrap_or(u.translator());
                let gene = u.encode(behaviour);
                crate::genome::check_gene("behaviour", &gene)?;
                let translator_gene = u.encode(t);
                crate::genome::check_gene("translator", &translator_gene)?;
                let decoded = dec(&gene, t);
                if decoded != *behaviour {
                    return Err(StartError::NotDecodable);
                }
                self.genome.translator_gene = translator_gene;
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
        self.reads = reads_of(&b);
        self.genome.behaviour = b;
        self.state = None;
        self.senses = OnceCell::new();
    }

    /// This brain's whole state after `cycle` (the last cycle finished), for a state file or a
    /// checkpoint.
    pub fn snapshot(&self, cycle: u64) -> BrainState {
        BrainState {
            robot: self.id,
            cycle,
            genome: self.genome.clone(),
            stale_behaviour: self.stale_behaviour,
            state: self.state,
            last_op: self.last_op,
            fitness: self.fitness,
            rng: self.rng.clone(),
            stats: self.stats,
            fitness_sum: self.fitness_sum,
            books_sum: self.books_sum,
            phase: self.phase,
            heard: self.heard.clone(),
            memory: self.memory.clone(),
        }
    }

    /// Robot `id`'s brain as [`Brain::snapshot`] left it: the next cycle it runs is
    /// `state.cycle + 1`, exactly as the brain that wrote the state would have run it.
    pub fn restore(
        id: u32,
        config: Arc<BrainConfig>,
        state: BrainState,
    ) -> Result<Brain, RestoreError> {
        if state.robot != id {
            return Err(RestoreError::Robot {
                expected: id,
                found: state.robot,
            });
        }
        let phase_ok = match config.selection {
            Selection::Epochs => state.phase == 0,
            Selection::Encounters => state.phase < config.t_repr,
        };
        if !phase_ok {
            return Err(RestoreError::Phase {
                phase: state.phase,
                t_repr: config.t_repr,
            });
        }
        let genomes = std::iter::once(("genome", &state.genome))
            .chain(state.heard.iter().map(|o| ("heard offer", &o.genome)))
            .chain(state.memory.iter().map(|(g, _)| ("remembered genome", g)));
        for (what, g) in genomes {
            g.check_bounds()
                .map_err(|bound| RestoreError::Bound { what, bound })?;
        }
        let reads = reads_of(&state.genome.behaviour);
        Ok(Brain {
            id,
            config,
            genome: state.genome,
            stale_behaviour: state.stale_behaviour,
            state: state.state,
            last_op: state.last_op,
            fitness: state.fitness,
            rng: state.rng,
            stats: state.stats,
            fitness_sum: state.fitness_sum,
            books_sum: state.books_sum,
            senses: OnceCell::new(),
            reads,
            phase: state.phase,
            heard: state.heard,
            memory: state.memory,
        })
    }

    /// Cycle `cycle` for a robot whose brain was off (its process down) while its body stood
    /// still: the fitness rules run as for a robot that does not move (the snapshot's
    /// non-moving punishment every `t_fit`, evaporation every `t_evap`) and the cycle counts in
    /// the fitness sum; no transition, no offer, no selection, no mutation (nothing was running).
    /// Counted in `cycles_stood_still`.
    pub fn stand_still(&mut self, cycle: u64) {
        if cycle.is_multiple_of(self.config.t_fit) {
            self.fitness.snapshot(false, &self.config.fitness);
        }
        if cycle.is_multiple_of(self.config.t_evap) {
            self.evaporate();
        }
        self.last_op = BehaviourOp::STOP;
        self.add_to_sums();
        self.stats.cycles_stood_still += 1;
    }

    /// Evaporation (step 4): the fitness halves, and with it what the robot remembers.
    fn evaporate(&mut self) {
        self.fitness.evaporate();
        // What the robot remembers ages with its own fitness: the memory genome's, and
        // (encounters) the fitness of the offers heard since its last reproduction, so a
        // stale offer cannot carry a fitness past an evaporation that its sender had.
        if let Some((_, f)) = &mut self.memory {
            *f /= 2.0;
        }
        for o in &mut self.heard {
            o.fitness /= 2.0;
        }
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
    /// fitness is the mean of these over robots, divided by the cycles (docs/MODEL.md D14).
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
            books: self.fitness.books,
            books_sum: self.books_sum,
        }
    }

    /// The IR sensors the next [`Brain::act`] may read (bit `k` for sensor `k + 1`); the
    /// others cannot change what it does.
    pub fn sensors_needed(&self) -> u8 {
        self.reads[self.state.unwrap_or(0) as usize]
    }

    /// Steps 1–4 of the cycle: events, transition, snapshot, evaporation (part of
    /// [`Brain::begin`]).
    pub fn act(&mut self, cycle: u64, p: &Perception) -> BehaviourOp {
        self.fitness.observe(p.collisions, p.passings);
        let (state, op) = self.genome.behaviour.act(self.state, &p.ir);
        self.state = state;
        self.last_op = op;
        if cycle.is_multiple_of(self.config.t_fit) {
            let f = &self.config.fitness;
            let moving = op.cmd == BehaviourCmd::Move
                && (f.moving == crate::config::Moving::Command || op.x > 0);
            self.fitness.snapshot(moving, f);
        }
        if cycle.is_multiple_of(self.config.t_evap) {
            self.evaporate();
        }
        op
    }

    /// Whether this robot reproduces at `cycle`: epochs, `t % t_repr == 0` for everybody;
    /// encounters, `(t + phase) % t_repr == 0` on its own timer.
    pub fn is_reproduction_cycle(&self, cycle: u64) -> bool {
        (cycle + self.phase).is_multiple_of(self.config.t_repr)
    }

    /// The phase of this robot's reproduction timer (0 with epoch selection).
    pub fn phase(&self) -> u64 {
        self.phase
    }

    /// Step 5: this robot's genome offer (part of [`Brain::begin`]; any cycle, for tools).
    pub fn offer(&self, cycle: u64) -> GenomeOffer {
        GenomeOffer {
            robot: self.id,
            cycle,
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
    /// belong to its body). With `fresh_fitness` other than `never`, a child whose genome
    /// differs from its own starts at fitness 0 instead.
    pub fn select<'a>(&mut self, offers: impl IntoIterator<Item = &'a GenomeOffer>) -> Option<u32> {
        let parent = selection::best(self.id, self.fitness.value, offers)?;
        // Beyond the paper (`adopt_margin`): a neighbour's genome must beat the own by more.
        if self
            .config
            .adopt_margin
            .is_some_and(|m| parent.fitness <= self.fitness.value + m)
        {
            return None;
        }
        let fresh =
            self.config.fresh_fitness != FreshFitness::Never && parent.genome != self.genome;
        self.genome
            .behaviour_gene
            .clone_from(&parent.genome.behaviour_gene);
        self.genome
            .translator_gene
            .clone_from(&parent.genome.translator_gene);
        self.genome.translator = Arc::clone(&parent.genome.translator);
        self.set_behaviour(Arc::clone(&parent.genome.behaviour));
        self.stale_behaviour = false;
        self.fitness.replace(
            if fresh { 0.0 } else { parent.fitness },
            Replaced::Inherited,
        );
        self.stats.adoptions += 1;
        Some(parent.robot)
    }

    /// Steps 7–8: translator mutation (flexible GPM, every t_trans) and behaviour mutation
    /// (every t_mut), each followed by its retranslation (part of [`Brain::finish`]).
    ///
    /// With `harden_above`, neither happens while the fitness is above it (a retranslation that
    /// a changed translator waits for comes at the first behaviour mutation cycle after).
    fn develop(&mut self, cycle: u64) {
        let c = Arc::clone(&self.config);
        if c.harden_above.is_some_and(|h| self.fitness.value > h) {
            return;
        }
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
                        self.mutant_fitness();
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
                            self.mutant_fitness();
                        }
                    }
                }
            }
        }
    }

    /// The fitness after a mutation changed the behaviour automaton: kept (the paper), or 0 with
    /// `fresh_fitness = change`.
    fn mutant_fitness(&mut self) {
        if self.config.fresh_fitness == FreshFitness::Change {
            self.fitness.replace(0.0, Replaced::Reset);
        }
    }

    /// Steps 1–5 of the cycle: the operation, and on reproduction cycles this robot's offer.
    pub fn begin(&mut self, cycle: u64, p: &Perception) -> (BehaviourOp, Option<GenomeOffer>) {
        let op = self.act(cycle, p);
        let offer = self.is_reproduction_cycle(cycle).then(|| self.offer(cycle));
        (op, offer)
    }

    /// Random search: a behaviour gene of a length uniform in `0..=max` bytes, each byte
    /// uniform, from the robot's own stream, decoded by its translator.
    fn random_gene(&mut self, max: usize) {
        let len = self.rng.random_range(0..=max);
        let gene: Vec<u8> = (0..len).map(|_| self.rng.random()).collect();
        self.stale_behaviour = false;
        self.set_behaviour_gene(gene);
    }

    /// Takes `g` as this robot's genome (genes and automata); the automaton restarts in its
    /// initial state.
    fn take_genome(&mut self, g: Genome) {
        let Genome {
            behaviour_gene,
            translator_gene,
            translator,
            behaviour,
        } = g;
        self.genome.behaviour_gene = behaviour_gene;
        self.genome.translator_gene = translator_gene;
        self.genome.translator = translator;
        self.set_behaviour(behaviour);
        self.stale_behaviour = false;
    }

    /// Encounter selection: keeps `offer` (heard from a robot in range) until the next
    /// reproduction; a newer offer of the same sender replaces an older one.
    fn hear(&mut self, offer: &GenomeOffer) {
        selection::hear(&mut self.heard, self.id, offer);
    }

    /// Step 6 at a reproduction: (a) the memory genome takes the own genome if its fitness is
    /// positive and higher than the memory's (`memory`); (b) selection among the own genome and
    /// `offers` ([`Brain::select`]); (c) with probability `recombination`, the child is the
    /// recombination of the two best candidates instead ([`crate::recombination`]); (d) the
    /// memory genome comes back, once (the memory is emptied), if it is fitter than the result.
    /// Returns the adopted neighbour, if any.
    ///
    /// The controls (`control`, issue 41) replace all of this: `no_selection` takes nothing,
    /// `random_search` takes a random behaviour gene ([`Brain::random_gene`]).
    fn reproduce(&mut self, offers: &[&GenomeOffer]) -> Option<u32> {
        let c = Arc::clone(&self.config);
        match c.control {
            Control::Off => {}
            Control::NoSelection => return None,
            Control::RandomSearch => {
                self.random_gene(c.random_gene_max);
                return None;
            }
        }
        let own_fitness = self.fitness.value;
        if c.memory
            && own_fitness > 0.0
            && self.memory.as_ref().is_none_or(|(_, f)| own_fitness > *f)
        {
            self.memory = Some((self.genome.clone(), self.fitness.value));
        }
        let own = (c.recombination > 0.0).then(|| (self.genome.clone(), self.fitness.value));
        let parent = self.select(offers.iter().copied());
        if let Some((own_genome, own_fitness)) = own
            && self.rng.random_bool(c.recombination)
            && let Some(other) =
                selection::runner_up(self.id, parent, (&own_genome, own_fitness), offers)
        {
            let (child, r) = recombine(
                &self.genome,
                other,
                c.mode,
                c.max_retranslations,
                &mut self.rng,
            );
            self.stats.recombinations += 1;
            self.stats.translator_decodings += r.decodings as u64;
            self.take_genome(child);
        }
        if self
            .memory
            .as_ref()
            .is_some_and(|(_, f)| *f > self.fitness.value)
            && let Some((g, f)) = self.memory.take()
        {
            self.take_genome(g);
            self.fitness.replace(f, Replaced::Inherited);
            self.stats.memory_restores += 1;
        }
        parent
    }

    /// Steps 6–9 of the cycle: on reproduction cycles the reproduction among `offers`, then
    /// mutation and the fitness sum. Returns the adopted parent, if any.
    ///
    /// `offers` are the offers that reached this robot for this cycle. Epoch selection: the
    /// offers of its k nearest robots made in step 5 of this cycle. Encounter selection: the
    /// offers broadcast in the previous cycle by robots in range (a robot hears in the cycle
    /// after its neighbour spoke); they are kept until this robot's next reproduction, where
    /// it selects among those heard since its last one.
    pub fn finish<'a>(
        &mut self,
        cycle: u64,
        offers: impl IntoIterator<Item = &'a GenomeOffer>,
    ) -> Option<u32> {
        let parent = match self.config.selection {
            Selection::Epochs => {
                if self.is_reproduction_cycle(cycle) {
                    let offers: Vec<&GenomeOffer> = offers.into_iter().collect();
                    self.reproduce(&offers)
                } else {
                    None
                }
            }
            Selection::Encounters => {
                for o in offers {
                    self.hear(o);
                }
                if self.is_reproduction_cycle(cycle) {
                    let heard = std::mem::take(&mut self.heard);
                    let offers: Vec<&GenomeOffer> = heard.iter().collect();
                    self.reproduce(&offers)
                } else {
                    None
                }
            }
        };
        if let Some(from) = parent {
            self.stats.last_adoption = Some(Adoption { cycle, from });
        }
        self.develop(cycle);
        self.add_to_sums();
        parent
    }

    /// Step 9: the fitness at the end of the cycle, and its stock by origin, added to their
    /// sums.
    fn add_to_sums(&mut self) {
        self.fitness_sum += self.fitness.value;
        self.books_sum = self.books_sum.add_scaled(&self.fitness.live, 1.0);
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
    use crate::universal::{encode_behaviour, initial_translator_gene, universal};
    use proptest::prelude::*;

    /// The configuration these tests were written for: the paper's periods with reproduction
    /// every 100 cycles and the byte reading of M, so that every mutation event changes a few
    /// bytes (the defaults, t_repr = 400 and the gene reading, are tested where they differ).
    fn config(mode: Mode) -> Arc<BrainConfig> {
        let byte = crate::config::Scope::Byte;
        let d = BrainConfig::default();
        Arc::new(BrainConfig {
            mode,
            t_repr: 100,
            behaviour_mutation: d.behaviour_mutation.with_scope(byte),
            translator_mutation: d.translator_mutation.with_scope(byte),
            ..d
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

    /// The cached table answers what the automaton answers, through mutations (flexible,
    /// fixed, M_old), adoptions and a restore.
    #[test]
    fn sensors_needed_is_what_the_current_state_reads() {
        for mode in [Mode::Flexible, Mode::Fixed, Mode::Mold] {
            let mut a = Brain::new(1, 5, config(mode));
            let mut b = Brain::new(2, 5, config(mode));
            let mut reading = 0;
            for t in 1..=20_000 {
                for x in [&mut a, &mut b] {
                    assert_eq!(
                        x.sensors_needed(),
                        x.behaviour().sensors_read(x.state()) as u8,
                        "{mode} cycle {t}"
                    );
                    reading += (x.sensors_needed() != 0) as u32;
                }
                let (_, oa) = a.begin(t, &perception(t));
                let (_, ob) = b.begin(t, &perception(t + 1));
                a.finish(t, ob.iter());
                b.finish(t, oa.iter());
                if t == 10_000 {
                    a = Brain::restore(1, config(mode), a.snapshot(t)).unwrap();
                }
            }
            assert!(
                reading > 100,
                "{mode}: the behaviours read sensors ({reading} cycles)"
            );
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

    /// Two brains in encounter selection that hear each other, with memory and recombination
    /// on: every part of the state is exercised.
    fn busy_config() -> Arc<BrainConfig> {
        Arc::new(BrainConfig {
            selection: Selection::Encounters,
            memory: true,
            recombination: 0.5,
            t_repr: 20,
            ..BrainConfig::default()
        })
    }

    fn busy_cycle(brains: &mut [Brain], t: u64, said: &mut Vec<GenomeOffer>) {
        let offers: Vec<GenomeOffer> = brains
            .iter_mut()
            .filter_map(|b| b.begin(t, &perception(t + b.id() as u64)).1)
            .collect();
        for b in brains.iter_mut() {
            b.finish(t, said.iter());
        }
        *said = offers;
    }

    #[test]
    fn a_restored_brain_continues_the_same_run() {
        let cfg = busy_config();
        let mut a = vec![
            Brain::new(0, 9, Arc::clone(&cfg)),
            Brain::new(1, 9, Arc::clone(&cfg)),
        ];
        let mut said = Vec::new();
        for t in 1..=3_000 {
            busy_cycle(&mut a, t, &mut said);
        }
        // Through the state file's format: every float and the generator's position survive.
        let mut b: Vec<Brain> = a
            .iter()
            .map(|x| {
                let text = serde_json::to_string(&x.snapshot(3_000)).unwrap();
                let state: BrainState = serde_json::from_str(&text).unwrap();
                assert_eq!(state, x.snapshot(3_000));
                Brain::restore(x.id(), Arc::clone(&cfg), state).unwrap()
            })
            .collect();
        let mut said_b = said.clone();
        for t in 3_001..=6_000 {
            busy_cycle(&mut a, t, &mut said);
            busy_cycle(&mut b, t, &mut said_b);
        }
        for (x, y) in a.iter().zip(&b) {
            assert_eq!(x.snapshot(6_000), y.snapshot(6_000));
        }
        assert!(
            a.iter()
                .any(|x| x.stats().adoptions + x.stats().recombinations > 0)
        );
    }

    #[test]
    fn a_state_of_another_robot_or_configuration_is_refused() {
        let cfg = busy_config();
        let b = Brain::new(1, 9, Arc::clone(&cfg));
        let e = Brain::restore(2, Arc::clone(&cfg), b.snapshot(0)).unwrap_err();
        assert_eq!(
            e,
            RestoreError::Robot {
                expected: 2,
                found: 1
            }
        );
        let mut st = b.snapshot(0);
        st.phase = 20;
        assert!(matches!(
            Brain::restore(1, Arc::clone(&cfg), st),
            Err(RestoreError::Phase {
                phase: 20,
                t_repr: 20
            })
        ));
        // Issue 12: a state file is input from outside; its genes are bounded like an offer's.
        let mut st = b.snapshot(0);
        st.genome.translator_gene = vec![0; crate::genome::MAX_GENE_LEN + 1];
        assert_eq!(
            Brain::restore(1, cfg, st).unwrap_err().to_string(),
            "the state's genome: the translator gene has 65537 bytes (allowed: 0..=65536)"
        );
    }

    #[test]
    fn standing_still_costs_the_non_moving_punishment_and_counts() {
        let mut b = Brain::new(0, 1, config(Mode::Flexible));
        let mut c = b.clone();
        for t in 1..=200 {
            b.act(t, &Perception::default());
            b.finish(t, []);
            c.stand_still(t);
        }
        // The empty automaton stands still too: the same fitness, but nothing mutated.
        assert_eq!(b.fitness(), c.fitness());
        assert_eq!(b.fitness_sum(), c.fitness_sum());
        assert!(c.fitness() < 0.0);
        assert_eq!(c.stats().cycles_stood_still, 200);
        assert_eq!(c.stats().behaviour_mutations, 0);
        assert!(b.stats().behaviour_mutations > 0);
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
    fn fresh_fitness_measures_a_changed_genome_from_zero() {
        // Issue 27 (beyond the paper): `child` starts a child with another genome at 0,
        // `change` also a mutant whose behaviour changed; `never` is the paper's rule.
        for fresh in [
            FreshFitness::Never,
            FreshFitness::Child,
            FreshFitness::Change,
        ] {
            let cfg = Arc::new(BrainConfig {
                fresh_fitness: fresh,
                t_mut: 1,
                behaviour_mutation: crate::config::MutationParams {
                    epsilon: 1.0,
                    ..crate::config::MutationParams::BEHAVIOUR
                },
                ..BrainConfig::clone(&config(Mode::Fixed))
            });
            let mk = |id: u32, fit: f64, gene: Vec<u8>| {
                let mut b = Brain::new(id, 9, Arc::clone(&cfg));
                b.set_behaviour_gene(gene);
                b.fitness.value = fit;
                b
            };
            let parent = mk(1, 7.0, vec![0, 2, 2, 1, 3, 4, 5]).offer(100);
            let mut other = mk(0, 2.0, vec![0, 1, 1]);
            assert_eq!(other.select([&parent]), Some(1));
            let want = if fresh == FreshFitness::Never {
                7.0
            } else {
                0.0
            };
            assert_eq!(
                other.fitness(),
                want,
                "{fresh}: a child with another genome"
            );
            // A child that takes the genome it already has keeps the parent's value.
            let mut same = mk(2, 2.0, vec![0, 2, 2, 1, 3, 4, 5]);
            assert_eq!(same.select([&parent]), Some(1));
            assert_eq!(same.fitness(), 7.0, "{fresh}: a child with its own genome");
            // A mutation (ε = 1: every byte) that changes the behaviour.
            let mut m = mk(3, 5.0, vec![0, 2, 2, 1, 3, 4, 5, 9, 9, 9, 9, 9, 9, 9]);
            let before = m.behaviour().clone();
            m.develop(100);
            assert_ne!(m.behaviour(), &before);
            let want = if fresh == FreshFitness::Change {
                0.0
            } else {
                5.0
            };
            assert_eq!(m.fitness(), want, "{fresh}: a mutant");
        }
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
        assert_eq!(own.map(|o| o.cycle), Some(100));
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

    fn with(f: impl FnOnce(&mut BrainConfig)) -> Arc<BrainConfig> {
        let mut c = BrainConfig::clone(&config(Mode::Fixed));
        f(&mut c);
        Arc::new(c)
    }

    /// An offer of robot `robot` made at `cycle` with `fitness`, carrying the genome of `b`.
    fn offer_of(b: &Brain, robot: u32, cycle: u64, fitness: f64) -> GenomeOffer {
        GenomeOffer {
            robot,
            cycle,
            fitness,
            genome: b.genome().clone(),
        }
    }

    #[test]
    fn encounter_timers_have_their_own_phases() {
        let cfg = with(|c| c.selection = Selection::Encounters);
        let phases: Vec<u64> = (0..30)
            .map(|i| Brain::new(i, 5, Arc::clone(&cfg)).phase())
            .collect();
        assert!(phases.iter().all(|&p| p < cfg.t_repr));
        let distinct: std::collections::BTreeSet<_> = phases.iter().collect();
        assert!(distinct.len() > 15, "{phases:?}");
        let b = Brain::new(3, 5, Arc::clone(&cfg));
        let repro: Vec<u64> = (1..=400).filter(|&t| b.is_reproduction_cycle(t)).collect();
        assert_eq!(repro.len(), 4);
        assert!(repro.windows(2).all(|w| w[1] - w[0] == cfg.t_repr));
        assert_eq!((repro[0] + b.phase()) % cfg.t_repr, 0);
        // Epoch selection draws no phase: the paper's streams stay as they were.
        assert_eq!(Brain::new(3, 5, config(Mode::Fixed)).phase(), 0);
    }

    #[test]
    fn encounters_select_at_the_own_time_among_the_newest_heard_per_sender() {
        let cfg = with(|c| c.selection = Selection::Encounters);
        let mut me = Brain::new(0, 1, Arc::clone(&cfg));
        let s = (1..=200).find(|&t| me.is_reproduction_cycle(t)).unwrap();
        let mut donor = Brain::new(1, 1, Arc::clone(&cfg));
        donor.set_behaviour_gene(vec![0, 3, 3]);
        let plain = Brain::new(2, 1, Arc::clone(&cfg));
        // Robot 1 first says it is rich, then (newer) that it is poor; robot 2 is middling.
        let rich_old = offer_of(&donor, 1, 1, 90.0);
        let poor_new = offer_of(&donor, 1, 2, -5.0);
        let middling = offer_of(&plain, 2, 2, 10.0);
        for t in 1..s {
            let heard: Vec<&GenomeOffer> = match t {
                2 => vec![&rich_old],
                3 => vec![&poor_new, &middling],
                _ => vec![],
            };
            me.begin(t, &Perception::default());
            assert_eq!(
                me.finish(t, heard),
                None,
                "no selection before the own time"
            );
        }
        me.begin(s, &Perception::default());
        // The newest of robot 1 (poor) replaced its older offer; robot 2 wins.
        assert_eq!(me.finish(s, []), Some(2));
        assert_eq!(me.fitness(), 10.0);
        // What was heard is forgotten at the reproduction: the next one has only itself.
        let next = s + cfg.t_repr;
        for t in s + 1..next {
            me.begin(t, &Perception::default());
            me.finish(t, []);
        }
        me.begin(next, &Perception::default());
        assert_eq!(me.finish(next, []), None);
    }

    #[test]
    fn the_memory_genome_comes_back_when_the_own_one_got_worse() {
        let cfg = with(|c| {
            c.memory = true;
            c.t_mut = 1_000_000;
            c.t_fit = 1_000_000;
            c.t_evap = 200;
        });
        let mut me = Brain::new(0, 1, Arc::clone(&cfg));
        let cycle = |me: &mut Brain, t: u64| {
            me.begin(t, &Perception::default());
            me.finish(t, [])
        };
        me.set_behaviour_gene(vec![0, 3, 3]);
        let good = me.genome().clone();
        me.fitness.value = 40.0;
        cycle(&mut me, 100);
        assert_eq!(
            me.memory.as_ref().map(|m| m.1),
            Some(40.0),
            "stored at the reproduction"
        );
        // The robot changes its behaviour and does badly.
        me.set_behaviour_gene(vec![0, 1, 1]);
        me.fitness.value = -10.0;
        for t in 101..200 {
            cycle(&mut me, t);
        }
        // Cycle 200 evaporates both (40 → 20, −10 → −5), then the memory comes back.
        cycle(&mut me, 200);
        assert_eq!(me.genome(), &good, "the memory genome is back");
        assert_eq!(me.fitness(), 20.0, "with the memory's evaporated fitness");
        assert_eq!(me.stats().memory_restores, 1);
        assert!(me.memory.is_none(), "a memory comes back once");
        // A genome that earned nothing is not remembered; a positive one is.
        me.fitness.value = -1.0;
        cycle(&mut me, 300);
        assert!(me.memory.is_none());
        me.fitness.value = 25.0;
        cycle(&mut me, 500);
        assert_eq!(me.memory.as_ref().map(|m| m.1), Some(25.0));
        assert_eq!(me.stats().memory_restores, 1);
    }

    #[test]
    fn recombination_needs_two_parents_and_is_deterministic() {
        let cfg = with(|c| {
            c.recombination = 1.0;
            c.t_mut = 1_000_000;
            c.t_fit = 1_000_000;
        });
        let run = |with_offer: bool| {
            let mut me = Brain::new(0, 4, Arc::clone(&cfg));
            me.set_behaviour_gene(vec![0, 3, 3, 0, 1, 1]);
            let mut other = Brain::new(1, 4, Arc::clone(&cfg));
            other.set_behaviour_gene(vec![9, 9, 9, 9]);
            let o = offer_of(&other, 1, 100, 5.0);
            me.begin(100, &Perception::default());
            let offers: Vec<&GenomeOffer> = if with_offer { vec![&o] } else { vec![] };
            me.finish(100, offers);
            me
        };
        let alone = run(false);
        assert_eq!(
            alone.stats().recombinations,
            0,
            "one parent: nothing to recombine"
        );
        assert_eq!(alone.behaviour_gene(), &[0, 3, 3, 0, 1, 1]);
        let (a, b) = (run(true), run(true));
        assert_eq!(a.stats().recombinations, 1);
        assert_eq!(a.genome(), b.genome(), "same seed, same child");
        assert_eq!(
            a.fitness(),
            5.0,
            "the child carries the better parent's fitness"
        );
        // The child is the better parent's gene (robot 1) with a segment of the other's.
        let g = a.behaviour_gene();
        assert_eq!(g.len(), 4);
        assert!(
            g.iter().zip([0, 3, 3, 0]).all(|(&x, y)| x == 9 || x == y),
            "{g:?}"
        );
        assert_eq!(*a.behaviour(), dec(a.behaviour_gene(), a.translator()));
    }
}
