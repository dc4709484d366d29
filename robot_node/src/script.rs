//! The repairing script language that translators emit (paper Sec. 2, "Operations for
//! translator automata").
//!
//! A script is a sequence of [`Instr`] `A(X, Y)` with `A ∈ {nod, cmd, par, add, TH, TC, TO,
//! edg}`. [`Interpreter`] executes one instruction at a time against an automaton under
//! construction; *every* instruction sequence is valid and yields an automaton, because
//! invalid instructions are repaired:
//!
//! - out-of-range parameters are mapped into range by modulo ([`wrap`]): state names into
//!   `1..=255` (0 ≡ 255), commands by `Y mod |Cmd|`, sensors into `h1..h7` or `h99..h103`,
//!   constants into `1..=255`;
//! - `nod` gives a new state the command, parameter and additional parameter of the
//!   [`StandardValues`] generator; `cmd`/`par`/`add`/`edg` first `nod` the states they name;
//! - `TH`, `TC`, `TO` add one postfix symbol to the condition memory
//!   ([`crate::condition::CondBuilder`]) if it is syntactically correct there, else fall back:
//!   `TH → TO`, `TC → TO`, `TO →` "randomly `TH` or `TC`" (the choice comes from the standard
//!   value generator, not from an RNG, so that decoding stays a pure function, docs/MODEL.md D5);
//! - `edg` finishes an unfinished condition with standard values before using it, then
//!   empties the condition memory ([`FinishRule`]). "If the current condition cond is
//!   unfinished: finish cond by using standard values": an *empty* memory is unfinished too and
//!   becomes a whole standard comparison `h_s ◁ c` (standard sensor, comparison and constant),
//!   so `true` edges come only from scripts that build them with `TC`.
//!
//! Operands: the paper's `TH(X)` only adds sensor variables, which would leave the constants
//! `z ∈ 1..255` of comparisons unreachable. Here `TH(X, Y)` adds a sensor variable (`X` mapped
//! onto the sensors) when `Y < 128` and the constant `X` (0 ≡ 255) when `Y ≥ 128`; see
//! `docs/MODEL.md`.

use crate::automaton::{Automaton, CommandSet, Operation, Space, TranslatorCmd};
use crate::condition::{CmpOp, CondBuilder, Connective, Operand, Slot};
use serde::{Deserialize, Serialize};
use std::fmt;

/// The script commands `Cmd_scr`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum ScriptCmd {
    Nod,
    Cmd,
    Par,
    Add,
    TH,
    TC,
    TO,
    Edg,
}

impl ScriptCmd {
    pub const ALL: [ScriptCmd; 8] = [
        ScriptCmd::Nod,
        ScriptCmd::Cmd,
        ScriptCmd::Par,
        ScriptCmd::Add,
        ScriptCmd::TH,
        ScriptCmd::TC,
        ScriptCmd::TO,
        ScriptCmd::Edg,
    ];

    /// The script command a translator command inserts, `None` for RC, RV and NXT.
    pub fn of_translator(c: TranslatorCmd) -> Option<ScriptCmd> {
        Some(match c {
            TranslatorCmd::Nod => ScriptCmd::Nod,
            TranslatorCmd::Cmd => ScriptCmd::Cmd,
            TranslatorCmd::Par => ScriptCmd::Par,
            TranslatorCmd::Add => ScriptCmd::Add,
            TranslatorCmd::TH => ScriptCmd::TH,
            TranslatorCmd::TC => ScriptCmd::TC,
            TranslatorCmd::TO => ScriptCmd::TO,
            TranslatorCmd::Edg => ScriptCmd::Edg,
            TranslatorCmd::RC | TranslatorCmd::RV | TranslatorCmd::NXT => return None,
        })
    }

    /// The translator command that inserts this script command.
    pub fn translator(self) -> TranslatorCmd {
        TranslatorCmd::ALL[self as usize]
    }
}

/// One script instruction `A(X, Y)`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub struct Instr {
    pub cmd: ScriptCmd,
    pub x: u8,
    pub y: u8,
}

impl Instr {
    pub fn new(cmd: ScriptCmd, x: u8, y: u8) -> Self {
        Instr { cmd, x, y }
    }
}

impl fmt::Display for Instr {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{}({}, {})",
            self.cmd.translator().name(),
            self.x,
            self.y
        )
    }
}

/// Maps `x` into the `n` consecutive values starting at `lo` by modulo, leaving values already
/// in range unchanged: `lo + (x − lo) mod n`.
#[inline]
pub fn wrap(x: u8, lo: u8, n: u8) -> u8 {
    (lo as i16 + (x as i16 - lo as i16).rem_euclid(n as i16)) as u8
}

/// A state name from a byte: `1..=255`, with 0 ≡ 255.
#[inline]
pub fn state_name(x: u8) -> u8 {
    wrap(x, 1, 255)
}

/// The standard value generator: one counter per value space, each stepping through a fixed
/// permutation `v_k = (offset + k · step) mod n` (step coprime to n) of its range, starting
/// afresh for every translation (docs/MODEL.md D4). Deterministic, but diverse.
#[derive(Clone, Debug, Default)]
pub struct StandardValues {
    command: u16,
    sensor: u16,
    parameter: u16,
    additional: u16,
    constant: u16,
    comparison: u16,
    connective: u16,
    choice: u16,
}

fn step(counter: &mut u16, offset: u32, stride: u32, n: u32) -> u32 {
    let v = (offset + *counter as u32 * stride) % n;
    *counter = ((*counter as u32 + 1) % n) as u16;
    v
}

impl StandardValues {
    /// Commands, starting with [`CommandSet::STANDARD`] (`Move` / `NXT`), stride 2:
    /// `Move, TurnRight, Idle, TurnLeft, Stop` and `NXT, cmd, add, TC, edg, RV, nod, par, TH, TO, RC`.
    pub fn command<C: CommandSet>(&mut self) -> C {
        let n = C::ALL.len() as u32;
        C::ALL[step(&mut self.command, C::STANDARD.index() as u32, 2, n) as usize]
    }
    /// Parameters `0..=255`: 4, 41, 78, … (stride 37).
    pub fn parameter(&mut self) -> u8 {
        step(&mut self.parameter, 4, 37, 256) as u8
    }
    /// Additional parameters `0..=255`: 0, 59, 118, … (stride 59).
    pub fn additional(&mut self) -> u8 {
        step(&mut self.additional, 0, 59, 256) as u8
    }
    /// Sensor variables (0-based index) in the order [`Space::STANDARD_SENSORS`]: for MARBs
    /// `h1, h2, h3, h7, h4, h6, h5` (front first), for MAPTs `h100, h99, h101, h102, h103`.
    pub fn sensor<S: Space>(&mut self) -> u8 {
        let order = S::STANDARD_SENSORS;
        order[step(&mut self.sensor, 0, 1, order.len() as u32) as usize]
    }
    /// Constants `1..=255`: 30, 94, 158, … (stride 64).
    pub fn constant(&mut self) -> u8 {
        1 + step(&mut self.constant, 29, 64, 255) as u8
    }
    /// Comparisons: <, ≥, ≈, >, =, ≉, ≤, ≠ (stride 3).
    pub fn comparison(&mut self) -> CmpOp {
        CmpOp::ALL[step(&mut self.comparison, 0, 3, 8) as usize]
    }
    /// Connectives: AND, OR, AND, …
    pub fn connective(&mut self) -> Connective {
        Connective::ALL[step(&mut self.connective, 0, 1, 2) as usize]
    }
    /// The `TO` fallback between `TH` (false) and `TC` (true): TH, TC, TH, …
    pub fn choose_constant(&mut self) -> bool {
        step(&mut self.choice, 0, 1, 2) == 1
    }
}

/// How `edg` finishes an unfinished condition.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum FinishRule {
    /// The paper's rule (Sec. 2, `edg`): every unfinished condition, the empty one included, is
    /// finished with standard values. A missing operand is a standard sensor when no operand or
    /// a constant is pending, and a standard constant when a sensor is pending, so that a
    /// finished comparison always compares a sensor with a constant.
    #[default]
    Standard,
    /// The rule of evoswarm before issue 10, kept only to measure what the paper's rule changes
    /// (`evoswarm gpm-stats`): an empty memory becomes `true`, and a missing operand is always
    /// a standard constant.
    LegacyTrue,
}

/// Executes script instructions against an automaton under construction.
#[derive(Clone, Debug, Default)]
pub struct Interpreter<S: Space> {
    automaton: Automaton<S>,
    cond: CondBuilder,
    standard: StandardValues,
    rule: FinishRule,
}

impl<S: Space> Interpreter<S> {
    pub fn new() -> Self {
        Self::default()
    }

    /// An interpreter that finishes conditions by `rule` (the model always uses
    /// [`FinishRule::Standard`]).
    pub fn with_rule(rule: FinishRule) -> Self {
        Interpreter {
            rule,
            ..Self::default()
        }
    }

    /// Runs a whole script from scratch.
    pub fn run(script: &[Instr]) -> Automaton<S> {
        let mut i = Self::new();
        for &ins in script {
            i.exec(ins);
        }
        i.finish()
    }

    /// The automaton built so far (an unfinished condition is dropped).
    pub fn finish(self) -> Automaton<S> {
        self.automaton
    }

    fn nod(&mut self, x: u8) -> u8 {
        let name = state_name(x);
        if !self.automaton.contains(name) {
            let op = Operation::new(
                self.standard.command::<S::Cmd>(),
                self.standard.parameter(),
                self.standard.additional(),
            );
            self.automaton.insert_state(name, op);
        }
        name
    }

    fn operand(x: u8, y: u8) -> Operand {
        if y < 128 {
            Operand::Sensor(wrap(x, S::SENSOR_FIRST, S::SENSOR_COUNT) - S::SENSOR_FIRST)
        } else {
            Operand::Const(state_name(x))
        }
    }

    fn th(&mut self, x: u8, y: u8) {
        if self.cond.fits(Slot::Operand) {
            self.cond.push_operand(Self::operand(x, y));
        } else {
            self.to(x, y);
        }
    }

    fn tc(&mut self, x: u8, y: u8) {
        if self.cond.fits(Slot::Constant) {
            self.cond.push_constant(x.is_multiple_of(2));
        } else {
            self.to(x, y);
        }
    }

    fn to(&mut self, x: u8, y: u8) {
        if self.cond.fits(Slot::Comparison) {
            self.cond.push_comparison(CmpOp::ALL[x as usize % 8]);
        } else if self.cond.fits(Slot::Connective) {
            self.cond.push_connective(Connective::ALL[x as usize % 2]);
        } else {
            // No operator fits: TH or TC. An operand always fits here (m < 2 since no
            // comparison fits); a constant fits only without pending operands.
            let constant_fits = self.cond.fits(Slot::Constant);
            if constant_fits && self.standard.choose_constant() {
                self.cond.push_constant(x.is_multiple_of(2));
            } else {
                self.cond.push_operand(Self::operand(x, y));
            }
        }
    }

    fn finish_condition(&mut self) {
        if self.rule == FinishRule::LegacyTrue && self.cond.is_empty() {
            self.cond.push_constant(true);
        }
        while let Some(slot) = self.cond.next_missing() {
            match slot {
                Slot::Operand => {
                    let z = match (self.rule, self.cond.pending()) {
                        (FinishRule::Standard, [] | [Operand::Const(_)]) => {
                            Operand::Sensor(self.standard.sensor::<S>())
                        }
                        _ => Operand::Const(self.standard.constant()),
                    };
                    self.cond.push_operand(z);
                }
                Slot::Comparison => self.cond.push_comparison(self.standard.comparison()),
                Slot::Connective => self.cond.push_connective(self.standard.connective()),
                Slot::Constant => unreachable!("finishing never needs an atomic constant"),
            }
        }
    }

    /// Executes one instruction with all repair rules.
    pub fn exec(&mut self, ins: Instr) {
        let Instr { cmd, x, y } = ins;
        match cmd {
            ScriptCmd::Nod => {
                self.nod(x);
            }
            ScriptCmd::Cmd => {
                let n = self.nod(x);
                self.automaton.op_mut(n).expect("nod").cmd = S::Cmd::from_byte(y);
            }
            ScriptCmd::Par => {
                let n = self.nod(x);
                self.automaton.op_mut(n).expect("nod").x = y;
            }
            ScriptCmd::Add => {
                let n = self.nod(x);
                self.automaton.op_mut(n).expect("nod").y = y;
            }
            ScriptCmd::TH => self.th(x, y),
            ScriptCmd::TC => self.tc(x, y),
            ScriptCmd::TO => self.to(x, y),
            ScriptCmd::Edg => {
                let from = self.nod(x);
                let to = self.nod(y);
                self.finish_condition();
                let cond = self.cond.take();
                self.automaton.insert_transition(from, to, cond);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::automaton::{BehaviourCmd, Mapt, Marb};

    fn i(cmd: ScriptCmd, x: u8, y: u8) -> Instr {
        Instr::new(cmd, x, y)
    }
    use ScriptCmd::*;

    #[test]
    fn wrap_is_modulo_that_keeps_in_range_values() {
        assert_eq!(wrap(0, 1, 255), 255);
        assert_eq!(wrap(1, 1, 255), 1);
        assert_eq!(wrap(255, 1, 255), 255);
        assert_eq!(wrap(3, 1, 7), 3);
        assert_eq!(wrap(8, 1, 7), 1);
        assert_eq!(wrap(0, 1, 7), 7);
        assert_eq!(wrap(100, 99, 5), 100);
        assert_eq!(wrap(104, 99, 5), 99);
        assert_eq!(wrap(0, 101, 3), 102); // 101 + (-101 mod 3) = 101 + 1
    }

    #[test]
    fn fig6_style_script_builds_fig5a() {
        // cmd/par create the states, TH/TH/TO build "h1 > 30", edg inserts the transition.
        let script = [
            i(Cmd, 1, 0),
            i(Par, 1, 1),
            i(Cmd, 2, 1),
            i(Par, 2, 1),
            i(TH, 1, 0),
            i(TH, 30, 200),
            i(TO, 1, 0),
            i(Edg, 1, 2),
        ];
        let a = Interpreter::<crate::automaton::Behaviour>::run(&script);
        let text = crate::text::print(&a);
        assert!(text.contains("state 1 Move(1"), "{text}");
        assert!(text.contains("state 2 TurnLeft(1"), "{text}");
        assert!(text.contains("1 -> 2 : h1 > 30"), "{text}");
    }

    #[test]
    fn nod_uses_standard_values_and_first_state_is_initial() {
        let a: Marb = Interpreter::run(&[i(Nod, 9, 0), i(Nod, 3, 0), i(Nod, 9, 0)]);
        assert_eq!(a.initial(), Some(9));
        assert_eq!(a.len(), 2);
        assert_eq!(a.op(9).unwrap(), Operation::new(BehaviourCmd::Move, 4, 0));
        assert_eq!(
            a.op(3).unwrap(),
            Operation::new(BehaviourCmd::TurnRight, 41, 59)
        );
        // State name 0 is repaired to 255, command 7 to 7 mod 5 = 2 (TurnRight).
        let b: Marb = Interpreter::run(&[i(Cmd, 0, 7)]);
        assert_eq!(b.initial(), Some(255));
        assert_eq!(b.op(255).unwrap().cmd, BehaviourCmd::TurnRight);
    }

    #[test]
    fn fallbacks_always_add_exactly_one_symbol() {
        // TC on a pending operand falls back to TO, which falls back to TH (the only fit).
        let a: Marb = Interpreter::run(&[i(TH, 2, 0), i(TC, 5, 0), i(TO, 3, 0), i(Edg, 1, 1)]);
        let text = crate::text::print(&a);
        // h2, then TC→TO→TH(5,0) = h5, then TO(3) = >=.
        assert!(text.contains("1 -> 1 : h2 >= h5"), "{text}");
        // TH on two pending operands becomes TO: h1 h2 TH(4) → h1 = h2.
        let b: Marb = Interpreter::run(&[i(TH, 1, 0), i(TH, 2, 0), i(TH, 4, 0), i(Edg, 1, 1)]);
        assert!(crate::text::print(&b).contains("1 -> 1 : h1 = h2"));
    }

    #[test]
    fn edg_finishes_unfinished_conditions_with_standard_values() {
        // Empty memory: a whole standard comparison (first standard sensor h1, constant 30,
        // comparison <), never true. A pending sensor: the next standard constant (94) and
        // comparison (>=). A pending constant: the next standard sensor (h2) and comparison (~).
        let a: Marb = Interpreter::run(&[
            i(Edg, 1, 2),
            i(TH, 3, 0),
            i(Edg, 2, 1),
            i(TH, 50, 200),
            i(Edg, 2, 2),
        ]);
        let text = crate::text::print(&a);
        assert!(text.contains("1 -> 2 : h1 < 30"), "{text}");
        assert!(text.contains("2 -> 1 : h3 >= 94"), "{text}");
        assert!(text.contains("2 -> 2 : 50 ~ h2"), "{text}");
        assert!(!text.contains("true"), "{text}");
        // The rule before issue 10 (kept for measurements): empty memory → true, a missing
        // operand is always a constant.
        let mut old = Interpreter::<crate::automaton::Behaviour>::with_rule(FinishRule::LegacyTrue);
        for ins in [i(Edg, 1, 2), i(TH, 50, 200), i(Edg, 2, 1)] {
            old.exec(ins);
        }
        let text = crate::text::print(&old.finish());
        assert!(text.contains("1 -> 2 : true"), "{text}");
        assert!(text.contains("2 -> 1 : 50 < 30"), "{text}");
        // Sensors of the translator space: h100 first.
        let t: Mapt = Interpreter::run(&[i(Edg, 1, 1)]);
        assert!(crate::text::print(&t).contains("1 -> 1 : h100 < 30"));
        // Three finished atoms: joined by standard connectives AND then OR.
        let b: Marb = Interpreter::run(&[i(TC, 0, 0), i(TC, 1, 0), i(TC, 0, 0), i(Edg, 1, 1)]);
        assert!(crate::text::print(&b).contains("1 -> 1 : (true OR (false AND true))"));
    }

    #[test]
    fn translator_space_maps_sensors_into_virtual_range() {
        let a: Mapt = Interpreter::run(&[i(TH, 100, 0), i(TH, 0, 0), i(TO, 6, 0), i(Edg, 1, 1)]);
        // 0 maps to 99 + (0 − 99 mod 5) = 99 + 1 = h100.
        assert!(crate::text::print(&a).contains("1 -> 1 : h100 ~ h100"));
    }
}
