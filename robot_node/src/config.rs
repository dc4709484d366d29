//! Typed configuration of one robot's brain, with the defaults of the paper's Table 1.
//!
//! Table 1 lost its per-mille signs in print; the values are ε = 5‰ = 0.005 and ε_trans from
//! 0.01‰ to 2.00‰ (docs/MODEL.md D1). Probabilities are stored as plain probabilities here
//! (`epsilon = 0.005`), periods in cycles.
//!
//! The same struct is filled from a TOML file, the command line or ROS parameters; it rejects
//! unknown keys, and [`BrainConfig::validate`] names the offending field and its allowed range.

pub use crate::universal::Universal;
use serde::{Deserialize, Serialize};

/// Which genotype-phenotype mapping and mutation operator a run uses (paper Sec. 5, the three
/// blocks of Table 1).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum Mode {
    /// Flexible GPM with mutation M: the translator gene evolves and the translator with it.
    #[default]
    Flexible,
    /// Fixed GPM with mutation M: the translator stays the universal translator `u`.
    Fixed,
    /// Fixed GPM with the automaton-level mutation M_old (a documented stand-in, see
    /// [`crate::mutation::mutate_automaton`]).
    Mold,
}

impl std::str::FromStr for Mode {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "flexible" => Ok(Mode::Flexible),
            "fixed" => Ok(Mode::Fixed),
            "mold" => Ok(Mode::Mold),
            _ => Err(format!(
                "unknown mode `{s}` (expected flexible, fixed or mold)"
            )),
        }
    }
}

impl std::fmt::Display for Mode {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Mode::Flexible => "flexible",
            Mode::Fixed => "fixed",
            Mode::Mold => "mold",
        })
    }
}

/// A length-dependent factor `f(|g|) = max(0, base + per_byte · |g|)` (Table 1's f⁺, f⁻).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LengthFactor {
    /// `f(0)`.
    pub base: f64,
    /// Change of `f` per byte of gene length.
    pub per_byte: f64,
}

impl LengthFactor {
    pub fn at(&self, len: usize) -> f64 {
        (self.base + self.per_byte * len as f64).max(0.0)
    }
}

/// How the sentence of Sec. 4 "by a small probability ε, a value R … is added to every byte of
/// the gene" is read (docs/MODEL.md, "Sec. 4 — Mutation").
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum Scope {
    /// Each byte, independently, with probability ε gets its own `R`.
    #[default]
    Byte,
    /// With probability ε a mutation event happens, and then every byte gets its own `R`.
    Gene,
}

impl std::fmt::Display for Scope {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Scope::Byte => "byte",
            Scope::Gene => "gene",
        })
    }
}

/// Parameters of mutation M on one gene (paper Sec. 4).
///
/// No field defaults on deserialization: the two genes have different defaults, so a partial
/// table would be ambiguous. Layered configuration (defaults, then a file, then `--set`) merges
/// at the value level before deserializing (see the `evoswarm` config loader).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MutationParams {
    /// ε: probability per byte of adding `round(N(0,1) · d)`; also scales append and delete.
    pub epsilon: f64,
    /// d: standard deviation of the added value.
    pub d: f64,
    /// f⁺(|g|): the append probability is `ε · f⁺(|g|)`.
    pub grow: LengthFactor,
    /// f⁻(|g|): the delete probability is `ε · f⁻(|g|)`.
    pub shrink: LengthFactor,
    /// Which bytes a Gaussian change reaches: each with probability ε, or all of them in an
    /// event of probability ε (default: `gene`). Absent from a configuration written before the
    /// key existed, which meant `byte`, and is read so.
    #[serde(default)]
    pub scope: Scope,
}

impl MutationParams {
    /// These parameters under the other reading of M.
    pub fn with_scope(self, scope: Scope) -> MutationParams {
        MutationParams { scope, ..self }
    }

    /// Table 1, behavioural gene: ε = 5‰, d = 2, f⁺ = 20 − |g|/30, f⁻ = 1 + |g|/30; the gene
    /// reading of "by a small probability ε, a value R … is added to every byte" (chosen by
    /// measured evolvability, docs/MODEL.md "Sec. 4 — Mutation").
    pub const BEHAVIOUR: MutationParams = MutationParams {
        epsilon: 0.005,
        d: 2.0,
        grow: LengthFactor {
            base: 20.0,
            per_byte: -1.0 / 30.0,
        },
        shrink: LengthFactor {
            base: 1.0,
            per_byte: 1.0 / 30.0,
        },
        scope: Scope::Gene,
    };
    /// Table 1, translator gene: ε_trans = 1‰ (inside the paper's sweep 0.01‰..2.00‰ and its
    /// best range 0.42‰..1.15‰), d_trans = 1, f⁺_trans = f⁻_trans = 10; the same reading of M
    /// as the behavioural gene.
    pub const TRANSLATOR: MutationParams = MutationParams {
        epsilon: 0.001,
        d: 1.0,
        grow: LengthFactor {
            base: 10.0,
            per_byte: 0.0,
        },
        shrink: LengthFactor {
            base: 10.0,
            per_byte: 0.0,
        },
        scope: Scope::Gene,
    };
}

/// The fitness snapshot of Sec. 4.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct FitnessParams {
    /// Added per collision since the last snapshot (paper: −3).
    pub collision: f64,
    /// Added once if the gate was passed since the last snapshot (paper: +10).
    pub gate: f64,
    /// Added if the current operation is not a Move (paper: −1).
    pub not_moving: f64,
    /// What "not a Move(X) operation" punishes (default: the command, the paper's words).
    pub moving: Moving,
}

impl Default for FitnessParams {
    fn default() -> Self {
        FitnessParams {
            collision: -3.0,
            gate: 10.0,
            not_moving: -1.0,
            moving: Moving::Command,
        }
    }
}

/// Which operations escape the snapshot's "punishment for not moving" (Sec. 4; issue 41,
/// docs/MODEL.md "Sec. 4 — Fitness").
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum Moving {
    /// Every Move, whatever X: "if current operation is not a Move(X) operation" read as the
    /// command alone, so `Move(0)`, which drives 0 mm, is not punished.
    #[default]
    Command,
    /// A Move that drives: `Move(X)` with X ≥ 1 (the punishment's own comment: "for not
    /// moving"); `Move(0)` is punished like a turn or a Stop.
    Motion,
}

impl std::fmt::Display for Moving {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Moving::Command => "command",
            Moving::Motion => "motion",
        })
    }
}

/// Relative weights of the six operations of the M_old stand-in.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MoldParams {
    pub insert_state: f64,
    pub delete_state: f64,
    pub insert_transition: f64,
    pub delete_transition: f64,
    pub change_condition: f64,
    pub change_operation: f64,
    /// Standard deviation of the change of a constant or parameter.
    pub d: f64,
}

impl Default for MoldParams {
    fn default() -> Self {
        MoldParams {
            insert_state: 1.0,
            delete_state: 1.0,
            insert_transition: 1.0,
            delete_transition: 1.0,
            change_condition: 1.0,
            change_operation: 1.0,
            d: 10.0,
        }
    }
}

/// How a robot finds the genomes it selects among (paper Sec. 4 "Selection"; issue 16).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum Selection {
    /// The paper's semi-decentralized scheme: every robot reproduces at the same cycles
    /// (`t % t_repr == 0`) and selects among its own genome and the offers of its k nearest
    /// robots made at that cycle.
    #[default]
    Epochs,
    /// Clock-free (after roborobo's mEDEA): each robot reproduces on its own timer (every
    /// `t_repr` of its cycles, at a phase drawn from its own random stream), broadcasting its
    /// genome then to the robots in range, and selects among its own genome and the offers it
    /// heard since its last reproduction (the newest per sender).
    Encounters,
}

impl std::fmt::Display for Selection {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Selection::Epochs => "epochs",
            Selection::Encounters => "encounters",
        })
    }
}

/// The controls beside evolution (issue 41): how far does evolution rise above what mutation
/// alone, or chance, gives? Each keeps the cycle, the offers and the fitness rule as they are
/// (so a distributed run is the same run), and changes only what a reproduction does.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum Control {
    /// Evolution as configured (the paper): selection at every reproduction.
    #[default]
    Off,
    /// Mutation only: reproductions take nothing (no selection, no memory genome, no
    /// recombination); genes and translators drift under mutation.
    NoSelection,
    /// Random search: at every reproduction the behaviour gene is replaced by a random one
    /// (a length uniform in `0..=random_gene_max` bytes, each byte uniform), decoded by the
    /// robot's translator; the fitness goes on by its rule. Mutation goes on as configured.
    RandomSearch,
}

impl std::fmt::Display for Control {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Control::Off => "off",
            Control::NoSelection => "no_selection",
            Control::RandomSearch => "random_search",
        })
    }
}

/// When a robot's fitness starts again from 0 instead of being carried over (Sec. 4 "After
/// mutation, the fitness is not changed. After reproduction, the fitness of the selected parent
/// is taken."; the other two values go beyond the paper, docs/MODEL.md).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum FreshFitness {
    /// The paper: a child takes its parent's fitness, a mutant keeps its own.
    #[default]
    Never,
    /// A child whose genome differs from the one it had starts at 0: its fitness is measured
    /// afresh over its own periods instead of inherited. A mutant keeps its fitness.
    Child,
    /// As `child`, and a mutation that changes the behaviour automaton starts it at 0 too: a
    /// robot's fitness always measures the behaviour it runs.
    Change,
}

impl std::fmt::Display for FreshFitness {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            FreshFitness::Never => "never",
            FreshFitness::Child => "child",
            FreshFitness::Change => "change",
        })
    }
}

/// Everything one robot's brain needs to know (Table 1 defaults).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct BrainConfig {
    pub mode: Mode,
    /// The universal translator robots start from (Sec. 3 gives none; docs/MODEL.md).
    pub universal: Universal,
    /// t^mut: cycles between behavioural mutations (Table 1: 100).
    pub t_mut: u64,
    /// t^mut_trans: cycles between translator mutations (Table 1: 1000; flexible GPM only).
    pub t_trans: u64,
    /// t^fit: cycles between fitness snapshots (Table 1: 50).
    pub t_fit: u64,
    /// t^evap: cycles between halvings of the fitness (Table 1: 300).
    pub t_evap: u64,
    /// Cycles between reproduction epochs (not in Table 1; default 400, chosen by measured
    /// evolvability: docs/MODEL.md "Sec. 4 — Reproduction and selection").
    pub t_repr: u64,
    /// Upper bound of the translator fixpoint iteration (Sec. 4: 100).
    pub max_retranslations: u32,
    pub behaviour_mutation: MutationParams,
    pub translator_mutation: MutationParams,
    pub fitness: FitnessParams,
    pub mold: MoldParams,
    /// How genomes are found for selection (default: the paper's epochs).
    pub selection: Selection,
    /// The memory genome of the paper's reference [12] ("a decentralized elitism"): the best
    /// genome this robot has had, with its (evaporating) fitness, competes at every
    /// reproduction (docs/MODEL.md). Off in the paper's experiments.
    pub memory: bool,
    /// Probability that a reproduction makes its child by recombining the two best parents'
    /// genes instead of copying the best one (docs/MODEL.md). 0 in the paper's experiments.
    pub recombination: f64,
    /// When the fitness starts again from 0 (default: never, the paper).
    pub fresh_fitness: FreshFitness,
    /// A control instead of evolution (default `off`: evolution; docs/MODEL.md "Controls").
    pub control: Control,
    /// Random search (`control = "random_search"`): the longest random behaviour gene, bytes.
    pub random_gene_max: usize,
    /// Hardening (beyond the paper; issue 41, docs/MODEL.md "Beyond the paper: hardening"):
    /// while a robot's fitness is above this value its genes do not mutate (neither the
    /// behaviour's nor the translator's); unset: mutation as the paper has it.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub harden_above: Option<f64>,
    /// Adoption margin (beyond the paper; issue 41, docs/MODEL.md "Beyond the paper: hardening
    /// and the adoption margin"): a reproduction takes a neighbour's genome only when its
    /// fitness exceeds the robot's own by more than this; unset: the best wins (the paper).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub adopt_margin: Option<f64>,
}

impl Default for BrainConfig {
    fn default() -> Self {
        BrainConfig {
            mode: Mode::Flexible,
            universal: Universal::default(),
            t_mut: 100,
            t_trans: 1000,
            t_fit: 50,
            t_evap: 300,
            t_repr: 400,
            max_retranslations: 100,
            behaviour_mutation: MutationParams::BEHAVIOUR,
            translator_mutation: MutationParams::TRANSLATOR,
            fitness: FitnessParams::default(),
            mold: MoldParams::default(),
            selection: Selection::Epochs,
            memory: false,
            recombination: 0.0,
            fresh_fitness: FreshFitness::Never,
            control: Control::Off,
            random_gene_max: RANDOM_GENE_MAX,
            harden_above: None,
            adopt_margin: None,
        }
    }
}

/// The default longest gene of random search, bytes: evolution with the defaults grows the
/// swarm's mean behaviour gene to 150–206 bytes at the end of a run (at most 207 in any row of
/// the 60 runs on seeds 11–40; docs/MODEL.md "Controls"), so random search draws from at least
/// the lengths evolution explores.
pub const RANDOM_GENE_MAX: usize = 300;

/// The longest `random_gene_max`: the longest gene a genome may hold (`genome::MAX_GENE_LEN`,
/// which a test there holds equal; named here so that the configuration needs no genome).
pub const RANDOM_GENE_LIMIT: usize = 65_536;

/// A configuration value outside its allowed range.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("{field} = {value} is out of range (allowed: {allowed})")]
pub struct ConfigError {
    pub field: String,
    pub value: String,
    pub allowed: &'static str,
}

fn check(
    ok: bool,
    field: String,
    value: impl ToString,
    allowed: &'static str,
) -> Result<(), ConfigError> {
    if ok {
        Ok(())
    } else {
        Err(ConfigError {
            field,
            value: value.to_string(),
            allowed,
        })
    }
}

fn check_factor(prefix: &str, f: &LengthFactor) -> Result<(), ConfigError> {
    check(
        f.base.is_finite() && f.base >= 0.0,
        format!("{prefix}.base"),
        f.base,
        "finite, >= 0",
    )?;
    check(
        f.per_byte.is_finite(),
        format!("{prefix}.per_byte"),
        f.per_byte,
        "finite",
    )
}

fn check_mutation(prefix: &str, m: &MutationParams) -> Result<(), ConfigError> {
    check(
        (0.0..=1.0).contains(&m.epsilon),
        format!("{prefix}.epsilon"),
        m.epsilon,
        "0..=1 (a probability; 5‰ is 0.005)",
    )?;
    check(
        m.d.is_finite() && m.d >= 0.0,
        format!("{prefix}.d"),
        m.d,
        "finite, >= 0",
    )?;
    check_factor(&format!("{prefix}.grow"), &m.grow)?;
    check_factor(&format!("{prefix}.shrink"), &m.shrink)
}

impl BrainConfig {
    /// The range in which every fitness that this configuration's rules can produce lies
    /// (Sec. 4; docs/MODEL.md, "Fitness bounds"). A snapshot adds at most `s⁺ = gate⁺ +
    /// not_moving⁺ + t_fit · collision⁺` and at least `s⁻ = gate⁻ + not_moving⁻ + t_fit ·
    /// collision⁻` (x⁺ = max(x, 0), x⁻ = min(x, 0); at most one collision per cycle, as the
    /// arena reports them). At most `m = ⌈t_evap / t_fit⌉` snapshots fall between two halvings,
    /// and a snapshot followed by e halvings counts 2⁻ᵉ of itself, so a fitness is a sum of at
    /// most m snapshots per power of ½: it lies in `[2m · s⁻, 2m · s⁺]` (paper: [−1,812, 120]).
    /// Epoch selection and recombination hand on another robot's value of the same cycle, and
    /// the memory genome's value evaporates with the robot's own, so they stay inside. (With
    /// encounter selection an offer made in the cycle before a halving is heard after it and
    /// escapes that halving; chains of such adoptions are bounded by nothing proved here.)
    pub fn fitness_bounds(&self) -> (f64, f64) {
        let f = &self.fitness;
        let per_cycle = self.t_fit as f64;
        let hi = f.gate.max(0.0) + f.not_moving.max(0.0) + per_cycle * f.collision.max(0.0);
        let lo = f.gate.min(0.0) + f.not_moving.min(0.0) + per_cycle * f.collision.min(0.0);
        let m = self.t_evap.div_ceil(self.t_fit) as f64;
        (2.0 * m * lo, 2.0 * m * hi)
    }

    /// Checks the controls and the variants beyond the paper (issue 41).
    fn validate_beyond_the_paper(&self) -> Result<(), ConfigError> {
        if let Some(h) = self.harden_above {
            check(
                h.is_finite(),
                "harden_above".into(),
                h,
                "finite (or unset: off)",
            )?;
        }
        if let Some(m) = self.adopt_margin {
            check(
                m.is_finite() && m >= 0.0,
                "adopt_margin".into(),
                m,
                "finite, >= 0 (or unset: off)",
            )?;
        }
        check(
            self.control != Control::RandomSearch || self.mode != Mode::Mold,
            "control".into(),
            self.control,
            "off or no_selection in mold mode (random search draws genes; M_old has none)",
        )?;
        check(
            self.random_gene_max <= RANDOM_GENE_LIMIT,
            "random_gene_max".into(),
            self.random_gene_max,
            "0..=65536 bytes (the longest gene)",
        )
    }

    /// Checks every field against its allowed range.
    pub fn validate(&self) -> Result<(), ConfigError> {
        for (name, v) in [
            ("t_mut", self.t_mut),
            ("t_trans", self.t_trans),
            ("t_fit", self.t_fit),
            ("t_evap", self.t_evap),
            ("t_repr", self.t_repr),
        ] {
            check(v >= 1, name.into(), v, "1.. cycles")?;
        }
        check(
            (1..=10_000).contains(&self.max_retranslations),
            "max_retranslations".into(),
            self.max_retranslations,
            "1..=10000",
        )?;
        check_mutation("behaviour_mutation", &self.behaviour_mutation)?;
        check_mutation("translator_mutation", &self.translator_mutation)?;
        for (name, v) in [
            ("fitness.collision", self.fitness.collision),
            ("fitness.gate", self.fitness.gate),
            ("fitness.not_moving", self.fitness.not_moving),
        ] {
            check(v.is_finite(), name.into(), v, "finite")?;
        }
        let m = &self.mold;
        let weights = [
            ("mold.insert_state", m.insert_state),
            ("mold.delete_state", m.delete_state),
            ("mold.insert_transition", m.insert_transition),
            ("mold.delete_transition", m.delete_transition),
            ("mold.change_condition", m.change_condition),
            ("mold.change_operation", m.change_operation),
        ];
        for (name, w) in weights {
            check(w.is_finite() && w >= 0.0, name.into(), w, "finite, >= 0")?;
        }
        check(
            weights.iter().map(|w| w.1).sum::<f64>() > 0.0,
            "mold.*".into(),
            "all 0",
            "at least one weight > 0",
        )?;
        check(
            m.d.is_finite() && m.d >= 0.0,
            "mold.d".into(),
            m.d,
            "finite, >= 0",
        )?;
        check(
            (0.0..=1.0).contains(&self.recombination),
            "recombination".into(),
            self.recombination,
            "0..=1 (a probability)",
        )?;
        self.validate_beyond_the_paper()?;
        check(
            self.recombination == 0.0 || self.mode != Mode::Mold,
            "recombination".into(),
            self.recombination,
            "0 in mold mode (recombination acts on genes; M_old mutates automata)",
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_table_1() {
        let c = BrainConfig::default();
        assert_eq!(
            (c.t_mut, c.t_trans, c.t_fit, c.t_evap),
            (100, 1000, 50, 300)
        );
        let b = c.behaviour_mutation;
        assert_eq!((b.epsilon, b.d), (0.005, 2.0));
        assert!((b.grow.at(30) - 19.0).abs() < 1e-12);
        assert!((b.shrink.at(30) - 2.0).abs() < 1e-12);
        assert_eq!(b.grow.at(900), 0.0, "f⁺ is clamped at 0");
        let t = c.translator_mutation;
        assert_eq!((t.d, t.grow.at(500), t.shrink.at(0)), (1.0, 10.0, 10.0));
        assert!(c.validate().is_ok());
    }

    #[test]
    fn unknown_keys_and_bad_values_are_named() {
        let e = toml::from_str::<BrainConfig>("t_mutt = 3")
            .unwrap_err()
            .to_string();
        assert!(e.contains("unknown field `t_mutt`"), "{e}");
        let mut c = BrainConfig::default();
        c.behaviour_mutation.epsilon = 1.5;
        let e = c.validate().unwrap_err().to_string();
        assert_eq!(
            e,
            "behaviour_mutation.epsilon = 1.5 is out of range (allowed: 0..=1 (a probability; 5‰ is 0.005))"
        );
        let c: BrainConfig = toml::from_str("t_fit = 0").unwrap();
        assert_eq!(c.validate().unwrap_err().field, "t_fit");
        let c: BrainConfig = toml::from_str("mode = \"fixed\"").unwrap();
        assert_eq!(c.mode, Mode::Fixed);
        assert_eq!(c.translator_mutation, MutationParams::TRANSLATOR);
        let e = toml::from_str::<BrainConfig>("[translator_mutation]\nd = 3.0").unwrap_err();
        assert!(e.to_string().contains("missing field `epsilon`"), "{e}");
    }
}
