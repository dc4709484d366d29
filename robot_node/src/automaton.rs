//! Moore automata for robot behaviour (MARB) and for protected translation (MAPT), paper Sec. 2.
//!
//! One generic [`Automaton<S>`] serves both; the [`Space`] `S` fixes the sensor variables and
//! the command set:
//!
//! | space         | sensors          | commands                                            |
//! |---------------|------------------|-----------------------------------------------------|
//! | [`Behaviour`] | `h1..h7` (IR)    | [`BehaviourCmd`]: Move, TurnLeft, TurnRight, Stop, Idle |
//! | [`Translation`] | `h99..h103` (virtual) | [`TranslatorCmd`]: nod cmd par add TH TC TO edg RC RV NXT |
//!
//! The paper's rules, implemented here:
//! - states are named `1..=255`; the first inserted state is the initial state `q0`;
//! - every state carries one [`Operation`] `A(X, Y)`;
//! - each state's outgoing transitions are kept in insertion order, and the *first* whose
//!   condition is true is taken; when none is true the automaton goes to the initial state.
//!
//! Execution order (one call of [`Automaton::next`]): read the sensor tuple, take the transition
//! out of the current state, and the caller executes the operation of the state entered. The
//! same order drives behaviours (one transition per cycle) and translators (one transition per
//! gene symbol, [`crate::translate`]).

use crate::condition::{Condition, ConditionError};
use serde::{Deserialize, Serialize};
use std::fmt::Debug;
use std::hash::Hash;
use std::marker::PhantomData;

/// A command set `Cmd` or `Cmd_trans`, "internally mapped into B" by its index.
pub trait CommandSet:
    Copy + Eq + Hash + Debug + Send + Sync + Serialize + for<'de> Deserialize<'de> + 'static
{
    /// All commands in index order; a byte `Y` selects `ALL[Y mod ALL.len()]`.
    const ALL: &'static [Self];
    /// The first command the standard value generator gives a state created by `nod` alone:
    /// a harmless default (`Move` for behaviours, `NXT` for translators; see `docs/MODEL.md`).
    const STANDARD: Self;
    /// The name used by the text form and by the paper.
    fn name(self) -> &'static str;
    /// How many of `(X, Y)` the command reads (0, 1 or 2); the text form prints at least these.
    fn arity(self) -> u8;

    fn index(self) -> u8 {
        Self::ALL.iter().position(|&c| c == self).expect("in ALL") as u8
    }
    /// The command a byte selects by the paper's modulo repair.
    fn from_byte(y: u8) -> Self {
        Self::ALL[y as usize % Self::ALL.len()]
    }
    fn from_name(name: &str) -> Option<Self> {
        Self::ALL.iter().copied().find(|c| c.name() == name)
    }
}

/// The operation and sensor space of an automaton.
pub trait Space: Copy + Eq + Hash + Debug + Default + Send + Sync + 'static {
    type Cmd: CommandSet;
    /// The paper's number of the first sensor variable (`h1` → 1, `h99` → 99).
    const SENSOR_FIRST: u8;
    /// Number of sensor variables (7 real IR sensors, 5 virtual sensors).
    const SENSOR_COUNT: u8;
    /// Short name for messages and file kinds.
    const KIND: &'static str;
    /// The order in which the standard value generator names sensors when it finishes an
    /// unfinished condition (0-based indices; a permutation of `0..SENSOR_COUNT`; see
    /// [`crate::script::StandardValues::sensor`]).
    const STANDARD_SENSORS: &'static [u8];
}

/// Behavioural commands `Cmd` (Sec. 2, "Operations for behavioral automata").
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum BehaviourCmd {
    /// Drive forward for at most X mm.
    Move,
    /// Turn left for at most X degrees.
    TurnLeft,
    /// Turn right for at most X degrees.
    TurnRight,
    /// Stop performing the current operation.
    Stop,
    /// Keep performing the current operation.
    Idle,
}

impl CommandSet for BehaviourCmd {
    const ALL: &'static [Self] = &[
        BehaviourCmd::Move,
        BehaviourCmd::TurnLeft,
        BehaviourCmd::TurnRight,
        BehaviourCmd::Stop,
        BehaviourCmd::Idle,
    ];
    const STANDARD: Self = BehaviourCmd::Move;
    fn name(self) -> &'static str {
        match self {
            BehaviourCmd::Move => "Move",
            BehaviourCmd::TurnLeft => "TurnLeft",
            BehaviourCmd::TurnRight => "TurnRight",
            BehaviourCmd::Stop => "Stop",
            BehaviourCmd::Idle => "Idle",
        }
    }
    fn arity(self) -> u8 {
        match self {
            BehaviourCmd::Move | BehaviourCmd::TurnLeft | BehaviourCmd::TurnRight => 1,
            BehaviourCmd::Stop | BehaviourCmd::Idle => 0,
        }
    }
}

/// Translator commands `Cmd_trans = Cmd_scr ∪ {RC, RV, NXT}` (Sec. 2).
///
/// The first eight are script commands: a translator state with one of them inserts that
/// instruction into the script, its parameters read as virtual-sensor references.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum TranslatorCmd {
    Nod,
    Cmd,
    Par,
    Add,
    TH,
    TC,
    TO,
    Edg,
    /// Register := constant.
    RC,
    /// Register := value of a virtual sensor.
    RV,
    /// No action; the head moves on.
    NXT,
}

impl CommandSet for TranslatorCmd {
    const ALL: &'static [Self] = &[
        TranslatorCmd::Nod,
        TranslatorCmd::Cmd,
        TranslatorCmd::Par,
        TranslatorCmd::Add,
        TranslatorCmd::TH,
        TranslatorCmd::TC,
        TranslatorCmd::TO,
        TranslatorCmd::Edg,
        TranslatorCmd::RC,
        TranslatorCmd::RV,
        TranslatorCmd::NXT,
    ];
    const STANDARD: Self = TranslatorCmd::NXT;
    fn name(self) -> &'static str {
        match self {
            TranslatorCmd::Nod => "nod",
            TranslatorCmd::Cmd => "cmd",
            TranslatorCmd::Par => "par",
            TranslatorCmd::Add => "add",
            TranslatorCmd::TH => "TH",
            TranslatorCmd::TC => "TC",
            TranslatorCmd::TO => "TO",
            TranslatorCmd::Edg => "edg",
            TranslatorCmd::RC => "RC",
            TranslatorCmd::RV => "RV",
            TranslatorCmd::NXT => "NXT",
        }
    }
    fn arity(self) -> u8 {
        match self {
            TranslatorCmd::Nod | TranslatorCmd::TC | TranslatorCmd::TO => 1,
            TranslatorCmd::NXT => 0,
            _ => 2,
        }
    }
}

/// The space of behavioural automata (MARB): sensors `h1..h7`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
pub struct Behaviour;
impl Space for Behaviour {
    type Cmd = BehaviourCmd;
    const SENSOR_FIRST: u8 = 1;
    const SENSOR_COUNT: u8 = 7;
    const KIND: &'static str = "marb";
    /// Front first, then outwards in alternating sides, the back last: `h1` (forward, 20°,
    /// long range), `h2` (forward, 60°), `h3` / `h7` (front left / front right), `h4` / `h6`
    /// (back left / back right), `h5` (back). The standard command is `Move` (a new state
    /// drives forward), and a robot that drives forward meets what lies ahead first.
    const STANDARD_SENSORS: &'static [u8] = &[0, 1, 2, 6, 3, 5, 4];
}

/// The space of translator automata (MAPT): sensors `h99..h103`.
///
/// `h99` is the next symbol (0 at the end of the gene), `h100` the current symbol, and
/// `h101..h103` the three registers (Fig. 4).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
pub struct Translation;
impl Space for Translation {
    type Cmd = TranslatorCmd;
    const SENSOR_FIRST: u8 = 99;
    const SENSOR_COUNT: u8 = 5;
    const KIND: &'static str = "mapt";
    /// `h100` (the current symbol, what a translator reads first), `h99` (the next symbol),
    /// then the registers `h101..h103`.
    const STANDARD_SENSORS: &'static [u8] = &[1, 0, 2, 3, 4];
}

/// A behavioural automaton.
pub type Marb = Automaton<Behaviour>;
/// A translator automaton.
pub type Mapt = Automaton<Translation>;

impl Marb {
    /// One behaviour step (docs/MODEL.md, Sec. 2): the state entered from `current` on the IR
    /// values `ir` and its operation; `Stop` for the empty automaton.
    pub fn act(&self, current: Option<u8>, ir: &[u8]) -> (Option<u8>, BehaviourOp) {
        let q = self.next(current, ir);
        let op = q.and_then(|q| self.op(q)).unwrap_or(BehaviourOp::STOP);
        (q, op)
    }
}

/// An operation `A(X, Y)`: command, parameter and additional parameter.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(bound = "")]
pub struct Operation<C: CommandSet> {
    pub cmd: C,
    pub x: u8,
    pub y: u8,
}

impl<C: CommandSet> Operation<C> {
    pub fn new(cmd: C, x: u8, y: u8) -> Self {
        Operation { cmd, x, y }
    }
}

/// A behavioural operation.
pub type BehaviourOp = Operation<BehaviourCmd>;

impl BehaviourOp {
    /// The output of a robot without a behaviour (empty automaton): `Stop`.
    pub const STOP: BehaviourOp = Operation {
        cmd: BehaviourCmd::Stop,
        x: 0,
        y: 0,
    };
}

/// A transition (edge) to the state named `to`, taken when `cond` is true.
#[derive(Clone, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub struct Transition {
    pub to: u8,
    pub cond: Condition,
}

/// A state: its name, its operation and its outgoing transitions in insertion order.
#[derive(Clone, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(bound = "")]
pub struct State<S: Space> {
    pub name: u8,
    pub op: Operation<S::Cmd>,
    pub out: Vec<Transition>,
}

/// Why a description is not an automaton (from a file, a message or direct construction).
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum AutomatonError {
    #[error("state name 0 is not allowed (states are named 1..=255)")]
    ZeroName,
    #[error("state {0} is defined twice")]
    Duplicate(u8),
    #[error("transition from state {from} leads to state {to}, which does not exist")]
    UnknownTarget { from: u8, to: u8 },
    #[error("transition from state {from}: {source}")]
    Condition {
        from: u8,
        #[source]
        source: ConditionError,
    },
}

/// A Moore automaton over the space `S` (see the module docs for the rules).
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(bound = "", try_from = "AutomatonRepr<S>", into = "AutomatonRepr<S>")]
pub struct Automaton<S: Space> {
    /// States in insertion order; `states[0]` is the initial state.
    states: Vec<State<S>>,
    /// `index[name]` is 1 + the position of state `name` in `states`, 0 when absent.
    index: Box<[u8; 256]>,
    _space: PhantomData<S>,
}

impl<S: Space> PartialEq for Automaton<S> {
    fn eq(&self, other: &Self) -> bool {
        self.states == other.states
    }
}
impl<S: Space> Eq for Automaton<S> {}
impl<S: Space> Hash for Automaton<S> {
    fn hash<H: std::hash::Hasher>(&self, h: &mut H) {
        self.states.hash(h)
    }
}

impl<S: Space> Default for Automaton<S> {
    fn default() -> Self {
        Automaton {
            states: Vec::new(),
            index: Box::new([0; 256]),
            _space: PhantomData,
        }
    }
}

/// Serialized form: just the states (the index is rebuilt and everything validated).
#[derive(Serialize, Deserialize)]
#[serde(bound = "", deny_unknown_fields)]
struct AutomatonRepr<S: Space> {
    states: Vec<State<S>>,
}

impl<S: Space> TryFrom<AutomatonRepr<S>> for Automaton<S> {
    type Error = AutomatonError;
    fn try_from(r: AutomatonRepr<S>) -> Result<Self, Self::Error> {
        Automaton::from_states(r.states)
    }
}
impl<S: Space> From<Automaton<S>> for AutomatonRepr<S> {
    fn from(a: Automaton<S>) -> Self {
        AutomatonRepr { states: a.states }
    }
}

impl<S: Space> Automaton<S> {
    /// The empty automaton (no states).
    pub fn new() -> Self {
        Self::default()
    }

    /// Builds and validates an automaton from states in insertion order.
    pub fn from_states(states: Vec<State<S>>) -> Result<Self, AutomatonError> {
        let mut a = Automaton::new();
        for s in &states {
            if s.name == 0 {
                return Err(AutomatonError::ZeroName);
            }
            if a.contains(s.name) {
                return Err(AutomatonError::Duplicate(s.name));
            }
            a.index[s.name as usize] = (a.states.len() + 1) as u8;
            a.states.push(State {
                name: s.name,
                op: s.op,
                out: Vec::new(),
            });
        }
        for (i, s) in states.into_iter().enumerate() {
            for t in &s.out {
                if !a.contains(t.to) {
                    return Err(AutomatonError::UnknownTarget {
                        from: s.name,
                        to: t.to,
                    });
                }
                t.cond.check_sensors(S::SENSOR_COUNT).map_err(|source| {
                    AutomatonError::Condition {
                        from: s.name,
                        source,
                    }
                })?;
            }
            a.states[i].out = s.out;
        }
        Ok(a)
    }

    pub fn is_empty(&self) -> bool {
        self.states.is_empty()
    }

    /// Number of states.
    pub fn len(&self) -> usize {
        self.states.len()
    }

    /// Total number of transitions.
    pub fn transition_count(&self) -> usize {
        self.states.iter().map(|s| s.out.len()).sum()
    }

    pub fn states(&self) -> &[State<S>] {
        &self.states
    }

    /// The initial state's name, `None` for the empty automaton.
    pub fn initial(&self) -> Option<u8> {
        self.states.first().map(|s| s.name)
    }

    #[inline]
    pub fn contains(&self, name: u8) -> bool {
        self.index[name as usize] != 0
    }

    #[inline]
    pub fn state(&self, name: u8) -> Option<&State<S>> {
        match self.index[name as usize] {
            0 => None,
            i => Some(&self.states[i as usize - 1]),
        }
    }

    fn state_mut(&mut self, name: u8) -> Option<&mut State<S>> {
        match self.index[name as usize] {
            0 => None,
            i => Some(&mut self.states[i as usize - 1]),
        }
    }

    /// Inserts state `name` with operation `op` unless it exists; returns whether it was new.
    /// `name` must be in `1..=255`.
    pub fn insert_state(&mut self, name: u8, op: Operation<S::Cmd>) -> bool {
        assert!(name != 0, "state names are 1..=255");
        if self.contains(name) {
            return false;
        }
        self.states.push(State {
            name,
            op,
            out: Vec::new(),
        });
        self.index[name as usize] = self.states.len() as u8;
        true
    }

    /// Mutable access to the operation of an existing state.
    pub fn op_mut(&mut self, name: u8) -> Option<&mut Operation<S::Cmd>> {
        self.state_mut(name).map(|s| &mut s.op)
    }

    /// Appends a transition `from → to`; both states must exist and `cond` must only name
    /// sensors of this space.
    pub fn insert_transition(&mut self, from: u8, to: u8, cond: Condition) {
        assert!(self.contains(to), "target state {to} exists");
        debug_assert!(cond.check_sensors(S::SENSOR_COUNT).is_ok());
        self.state_mut(from)
            .expect("source state exists")
            .out
            .push(Transition { to, cond });
    }

    /// Removes state `name` and every transition into it; the next state in insertion order
    /// becomes initial if `name` was. Returns whether it existed.
    pub fn remove_state(&mut self, name: u8) -> bool {
        let Some(pos) = self.index[name as usize].checked_sub(1) else {
            return false;
        };
        self.states.remove(pos as usize);
        for s in &mut self.states {
            s.out.retain(|t| t.to != name);
        }
        self.reindex();
        true
    }

    /// Removes the `k`-th outgoing transition of state `from`.
    pub fn remove_transition(&mut self, from: u8, k: usize) -> Option<Transition> {
        let s = self.state_mut(from)?;
        (k < s.out.len()).then(|| s.out.remove(k))
    }

    /// Mutable access to the outgoing transitions of a state (conditions may be edited; targets
    /// must stay existing states).
    pub fn transitions_mut(&mut self, from: u8) -> Option<&mut Vec<Transition>> {
        self.state_mut(from).map(|s| &mut s.out)
    }

    fn reindex(&mut self) {
        self.index.fill(0);
        for (i, s) in self.states.iter().enumerate() {
            self.index[s.name as usize] = (i + 1) as u8;
        }
    }

    /// The transition function `δ(q, v)`: the first true outgoing transition of `current`
    /// (or of the initial state when `current` is `None`, i.e. before the first step), else the
    /// initial state. `None` only for the empty automaton.
    #[inline]
    pub fn next(&self, current: Option<u8>, sensors: &[u8]) -> Option<u8> {
        let initial = self.states.first()?;
        let from = current.and_then(|c| self.state(c)).unwrap_or(initial);
        for t in &from.out {
            if t.cond.eval(sensors) {
                return Some(t.to);
            }
        }
        Some(initial.name)
    }

    /// The sensors that the next transition out of `current` may read, as a bit mask (bit `i`
    /// for the sensor with index `i`): the sensors named in that state's outgoing conditions
    /// (the initial state's when `current` is `None`). A caller that computes sensor values
    /// lazily needs only these; the others cannot influence the transition.
    pub fn sensors_read(&self, current: Option<u8>) -> u32 {
        let Some(initial) = self.states.first() else {
            return 0;
        };
        let from = current.and_then(|c| self.state(c)).unwrap_or(initial);
        let mut mask = 0u32;
        for t in &from.out {
            mask |= t.cond.sensor_mask();
        }
        mask
    }

    /// [`Automaton::sensors_read`] for every current state at once: entry `c` is
    /// `sensors_read(Some(c))`, entry 0 (no state is named 0) `sensors_read(None)`. For callers
    /// that ask every cycle and see the automaton change rarely.
    pub fn sensors_read_table(&self) -> [u32; 256] {
        let mut table = [self.sensors_read(None); 256];
        for s in &self.states {
            table[s.name as usize] = self.sensors_read(Some(s.name));
        }
        table
    }

    /// The output function `λ(q)`.
    #[inline]
    pub fn op(&self, name: u8) -> Option<Operation<S::Cmd>> {
        self.state(name).map(|s| s.op)
    }

    /// The part of the automaton that can ever run: the states reachable from the initial state
    /// along transitions (whatever their conditions), with their transitions, in insertion
    /// order. It behaves exactly like the whole automaton.
    pub fn reachable(&self) -> Automaton<S> {
        let Some(q0) = self.initial() else {
            return Automaton::new();
        };
        let mut seen = [false; 256];
        seen[q0 as usize] = true;
        let mut todo = vec![q0];
        while let Some(q) = todo.pop() {
            for t in &self.state(q).expect("reachable states exist").out {
                if !seen[t.to as usize] {
                    seen[t.to as usize] = true;
                    todo.push(t.to);
                }
            }
        }
        let states = self
            .states
            .iter()
            .filter(|s| seen[s.name as usize])
            .cloned()
            .collect();
        Automaton::from_states(states).expect("a closed subset of a valid automaton")
    }

    /// The paper name of the sensor with 0-based index `i` (`h1`, `h99`, …).
    pub fn sensor_name(i: u8) -> String {
        format!("h{}", S::SENSOR_FIRST as u16 + i as u16)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::condition::{Atom, CmpOp, Connective, Operand};

    /// Fig. 5 (a): move forward while h1 ≤ 30, turn left when h1 > 30.
    pub(crate) fn fig5a() -> Marb {
        let mut a = Marb::new();
        a.insert_state(1, Operation::new(BehaviourCmd::Move, 1, 0));
        a.insert_state(2, Operation::new(BehaviourCmd::TurnLeft, 1, 0));
        let gt30 = Condition::atom(Atom::Cmp(Operand::Sensor(0), CmpOp::Gt, Operand::Const(30)));
        let le30 = Condition::atom(Atom::Cmp(Operand::Sensor(0), CmpOp::Le, Operand::Const(30)));
        a.insert_transition(1, 1, le30.clone());
        a.insert_transition(1, 2, gt30.clone());
        a.insert_transition(2, 2, gt30);
        a.insert_transition(2, 1, le30);
        a
    }

    #[test]
    fn fig5a_moves_until_obstacle_then_turns() {
        let a = fig5a();
        let free = [10, 0, 0, 0, 0, 0, 0];
        let blocked = [31, 0, 0, 0, 0, 0, 0];
        let mut q = a.next(None, &free);
        assert_eq!(q, Some(1));
        assert_eq!(a.op(1).unwrap().cmd, BehaviourCmd::Move);
        q = a.next(q, &blocked);
        assert_eq!(q, Some(2));
        assert_eq!(a.op(2).unwrap().cmd, BehaviourCmd::TurnLeft);
        q = a.next(q, &blocked);
        assert_eq!(q, Some(2));
        q = a.next(q, &free);
        assert_eq!(q, Some(1));
    }

    #[test]
    fn no_true_transition_goes_to_initial_and_first_true_wins() {
        let mut a = Marb::new();
        a.insert_state(5, Operation::new(BehaviourCmd::Stop, 0, 0));
        a.insert_state(6, Operation::new(BehaviourCmd::Move, 4, 0));
        a.insert_state(7, Operation::new(BehaviourCmd::Idle, 0, 0));
        a.insert_transition(6, 7, Condition::always());
        a.insert_transition(6, 5, Condition::always());
        assert_eq!(a.initial(), Some(5));
        assert_eq!(
            a.next(Some(6), &[0; 7]),
            Some(7),
            "first true transition wins"
        );
        assert_eq!(a.next(Some(7), &[0; 7]), Some(5), "none true → initial");
        let f = Condition::atom(Atom::False).join(Connective::Or, Condition::atom(Atom::False));
        a.insert_transition(5, 6, f);
        assert_eq!(a.next(Some(5), &[0; 7]), Some(5));
        assert_eq!(Marb::new().next(None, &[0; 7]), None);
    }

    #[test]
    fn remove_state_drops_incoming_edges_and_moves_initial() {
        let mut a = fig5a();
        assert!(a.remove_state(1));
        assert_eq!(a.initial(), Some(2));
        assert_eq!(a.transition_count(), 1);
        assert!(!a.contains(1));
        assert!(a.state(2).unwrap().out.iter().all(|t| t.to == 2));
    }

    #[test]
    fn reachable_keeps_what_can_run() {
        let mut a = fig5a();
        a.insert_state(9, Operation::new(BehaviourCmd::Stop, 0, 0));
        a.insert_transition(9, 1, Condition::always());
        let r = a.reachable();
        assert_eq!(r, fig5a(), "state 9 is never entered");
        let v = [40, 0, 0, 0, 0, 0, 0];
        assert_eq!(r.next(Some(1), &v), a.next(Some(1), &v));
        assert!(Marb::new().reachable().is_empty());
    }

    #[test]
    fn deserialization_validates() {
        let good = serde_json::to_string(&fig5a()).unwrap();
        let back: Marb = serde_json::from_str(&good).unwrap();
        assert_eq!(back, fig5a());
        let bad = good.replace("\"to\":2", "\"to\":9");
        let err = serde_json::from_str::<Marb>(&bad).unwrap_err().to_string();
        assert!(err.contains("state 9, which does not exist"), "{err}");
        let bad_sensor = good.replace("{\"Sensor\":0}", "{\"Sensor\":7}");
        let err = serde_json::from_str::<Marb>(&bad_sensor)
            .unwrap_err()
            .to_string();
        assert!(err.contains("sensor index 7 out of range"), "{err}");
    }
}
