//! Exact questions about what an automaton can do, decided from its conditions, not by sampling
//! sensor values (issue 10's behaviour diagnostics; `docs/MODEL.md`, Sec. 2 "Conditions").
//!
//! From a state `q` with outgoing transitions `c_1 → q_1, …, c_n → q_n` in insertion order, the
//! first true condition wins and none true means the initial state (Sec. 2). So:
//! - transition `k` is *live* when some sensor tuple `V ∈ B^m` makes `c_1 … c_{k−1}` false and
//!   `c_k` true; the implicit default is live when some `V` makes every `c_i` false;
//! - [`next_states`]`(q)` is the set of states entered by live transitions (the default gives
//!   the initial state);
//! - a state *senses* when [`next_states`] has two or more members: which state comes next
//!   depends on the sensor values;
//! - an automaton *senses* ([`senses`]) when some state reachable from the initial state along
//!   live transitions senses. Such an automaton does something different when it sees
//!   something; one that does not senses nothing, whatever sensors its conditions name
//!   (`h1 < 300`-like tautologies, transitions shadowed by an earlier `true`).
//!
//! Each liveness question is a satisfiability problem over the sensor values, solved by a
//! DPLL-style search over the truth values of the distinct atomic comparisons, each partial
//! assignment checked for feasibility over `B^m`: a comparison with a constant narrows one
//! sensor's set of possible values (a 256-bit set), and comparisons between two sensors are
//! checked by arc consistency over those sets (each comparison's supports are intervals, a
//! dilation or a complement) with the domains split in halves until every sensor named has one
//! value. Exact. A step
//! budget bounds pathological conditions; a question that exhausts it is answered "live" (the
//! analysis may then over-report sensing) and counted in [`Analysis::undecided`], which evolved
//! automata have not been seen to reach.

use crate::automaton::{Automaton, Space};
use crate::condition::{Atom, CmpOp, Condition, Connective, Operand, Token};

/// Search steps allowed for one liveness question before it is answered "live".
const BUDGET: u64 = 20_000;

/// A set of byte values.
type Set = [u64; 4];

const FULL: Set = [u64::MAX; 4];

fn set_where(f: impl Fn(u8) -> bool) -> Set {
    let mut s = [0u64; 4];
    for v in 0..=255u8 {
        if f(v) {
            s[v as usize / 64] |= 1 << (v % 64);
        }
    }
    s
}

fn and(a: &Set, b: &Set) -> Set {
    [a[0] & b[0], a[1] & b[1], a[2] & b[2], a[3] & b[3]]
}

fn is_empty(s: &Set) -> bool {
    s.iter().all(|&w| w == 0)
}

fn count(s: &Set) -> u32 {
    s.iter().map(|w| w.count_ones()).sum()
}

/// The operator that is true exactly where `op` is false.
fn negate(op: CmpOp) -> CmpOp {
    match op {
        CmpOp::Lt => CmpOp::Ge,
        CmpOp::Ge => CmpOp::Lt,
        CmpOp::Gt => CmpOp::Le,
        CmpOp::Le => CmpOp::Gt,
        CmpOp::Eq => CmpOp::Ne,
        CmpOp::Ne => CmpOp::Eq,
        CmpOp::Approx => CmpOp::NotApprox,
        CmpOp::NotApprox => CmpOp::Approx,
    }
}

/// An atom with a truth value that depends on the sensors.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Var {
    /// Sensor `i` lies in the set when true (its complement when false).
    Unary { sensor: u8, when_true: Set },
    /// `h_a op h_b`.
    Binary { a: u8, op: CmpOp, b: u8 },
}

/// A condition token compiled against the atom table.
#[derive(Clone, Copy, Debug)]
enum Tok {
    Fixed(bool),
    Var(usize),
    Join(Connective),
}

/// The conditions of one state, compiled.
struct Compiled {
    vars: Vec<Var>,
    conds: Vec<Vec<Tok>>,
}

fn compile(conds: &[&Condition]) -> Compiled {
    let mut vars: Vec<Var> = Vec::new();
    let mut index = |v: Var| match vars.iter().position(|&w| w == v) {
        Some(k) => k,
        None => {
            vars.push(v);
            vars.len() - 1
        }
    };
    let conds = conds
        .iter()
        .map(|c| {
            c.tokens()
                .iter()
                .map(|t| match *t {
                    Token::Join(j) => Tok::Join(j),
                    Token::Atom(Atom::True) => Tok::Fixed(true),
                    Token::Atom(Atom::False) => Tok::Fixed(false),
                    Token::Atom(Atom::Cmp(x, op, y)) => match (x, y) {
                        (Operand::Const(a), Operand::Const(b)) => Tok::Fixed(op.apply(a, b)),
                        (Operand::Sensor(i), Operand::Sensor(j)) if i == j => {
                            Tok::Fixed(op.apply(0, 0))
                        }
                        (Operand::Sensor(i), Operand::Const(c)) => Tok::Var(index(Var::Unary {
                            sensor: i,
                            when_true: set_where(|v| op.apply(v, c)),
                        })),
                        (Operand::Const(c), Operand::Sensor(i)) => Tok::Var(index(Var::Unary {
                            sensor: i,
                            when_true: set_where(|v| op.apply(c, v)),
                        })),
                        (Operand::Sensor(a), Operand::Sensor(b)) => {
                            Tok::Var(index(Var::Binary { a, op, b }))
                        }
                    },
                })
                .collect()
        })
        .collect();
    Compiled { vars, conds }
}

/// Three-valued evaluation of a compiled condition under a partial assignment.
fn eval3(cond: &[Tok], assign: &[Option<bool>], stack: &mut Vec<Option<bool>>) -> Option<bool> {
    stack.clear();
    for t in cond {
        let v = match *t {
            Tok::Fixed(b) => Some(b),
            Tok::Var(k) => assign[k],
            Tok::Join(j) => {
                let b = stack.pop().expect("postfix");
                let a = stack.pop().expect("postfix");
                match (j, a, b) {
                    (Connective::And, Some(false), _) | (Connective::And, _, Some(false)) => {
                        Some(false)
                    }
                    (Connective::And, Some(true), Some(true)) => Some(true),
                    (Connective::Or, Some(true), _) | (Connective::Or, _, Some(true)) => Some(true),
                    (Connective::Or, Some(false), Some(false)) => Some(false),
                    _ => None,
                }
            }
        };
        stack.push(v);
    }
    stack.pop().expect("a condition has a value")
}

/// One satisfiability question: are there sensor values under which every condition `k` of
/// `conds` evaluates to `want[k]`?
struct Solver<'a> {
    vars: &'a [Var],
    conds: &'a [Vec<Tok>],
    want: &'a [bool],
    steps: u64,
    stack: Vec<Option<bool>>,
}

impl Solver<'_> {
    /// `Err` when the question exhausted the budget.
    fn solve(vars: &[Var], conds: &[Vec<Tok>], want: &[bool]) -> Result<bool, ()> {
        let mut s = Solver {
            vars,
            conds,
            want,
            steps: 0,
            stack: Vec::new(),
        };
        let mut assign = vec![None; vars.len()];
        s.dpll(&mut assign, [FULL; 8], &mut Vec::new())
    }

    fn tick(&mut self) -> Result<(), ()> {
        self.steps += 1;
        if self.steps > BUDGET { Err(()) } else { Ok(()) }
    }

    fn dpll(
        &mut self,
        assign: &mut Vec<Option<bool>>,
        domains: [Set; 8],
        binary: &mut Vec<(u8, CmpOp, u8)>,
    ) -> Result<bool, ()> {
        self.tick()?;
        let mut open = None;
        for (k, cond) in self.conds.iter().enumerate() {
            match eval3(cond, assign, &mut self.stack) {
                Some(v) if v != self.want[k] => return Ok(false),
                Some(_) => {}
                None => {
                    open.get_or_insert(k);
                }
            }
        }
        let Some(k) = open else {
            return Ok(true);
        };
        let var = self.conds[k]
            .iter()
            .find_map(|t| match *t {
                Tok::Var(v) if assign[v].is_none() => Some(v),
                _ => None,
            })
            .expect("an undetermined condition has an unassigned atom");
        for value in [true, false] {
            assign[var] = Some(value);
            let mut d = domains;
            let pushed = match self.vars[var] {
                Var::Unary { sensor, when_true } => {
                    let s = &mut d[sensor as usize];
                    *s = if value {
                        and(s, &when_true)
                    } else {
                        and(s, &when_true.map(|w| !w))
                    };
                    false
                }
                Var::Binary { a, op, b } => {
                    binary.push((a, if value { op } else { negate(op) }, b));
                    true
                }
            };
            let feasible = !d.iter().any(is_empty) && self.feasible(d, binary)?;
            let found = feasible && self.dpll(assign, d, binary)?;
            if pushed {
                binary.pop();
            }
            if found {
                return Ok(true);
            }
        }
        assign[var] = None;
        Ok(false)
    }

    /// Whether some values of the sensors, each in its set, meet every binary comparison:
    /// arc consistency to a fixpoint, then the smallest open domain split in halves. Once
    /// every named sensor has one value that survived propagation, each comparison holds.
    fn feasible(&mut self, mut d: [Set; 8], binary: &[(u8, CmpOp, u8)]) -> Result<bool, ()> {
        if binary.is_empty() {
            return Ok(true);
        }
        self.tick()?;
        if !propagate(&mut d, binary) {
            return Ok(false);
        }
        let mut pick: Option<(usize, u32)> = None;
        for &(a, _, b) in binary {
            for v in [a as usize, b as usize] {
                let n = count(&d[v]);
                if n > 1 && pick.is_none_or(|(_, m)| n < m) {
                    pick = Some((v, n));
                }
            }
        }
        let Some((v, _)) = pick else {
            return Ok(true);
        };
        let (lo, hi) = (min(&d[v]), max(&d[v]));
        let mid = lo + (hi - lo) / 2;
        for half in [range(lo, mid), range(mid + 1, hi)] {
            let mut e = d;
            e[v] = and(&e[v], &half);
            if !is_empty(&e[v]) && self.feasible(e, binary)? {
                return Ok(true);
            }
        }
        Ok(false)
    }
}

/// Removes from every domain the values that some comparison cannot support, until nothing
/// changes; false when a domain runs empty.
fn propagate(d: &mut [Set; 8], binary: &[(u8, CmpOp, u8)]) -> bool {
    loop {
        let mut changed = false;
        for &(a, op, b) in binary {
            let (a, b) = (a as usize, b as usize);
            let na = and(&d[a], &supported(op, &d[b]));
            let nb = and(&d[b], &supported(flip(op), &d[a]));
            if is_empty(&na) || is_empty(&nb) {
                return false;
            }
            changed |= na != d[a] || nb != d[b];
            d[a] = na;
            d[b] = nb;
        }
        if !changed {
            return true;
        }
    }
}

/// The operator with its operands swapped: `a op b` iff `b flip(op) a`.
fn flip(op: CmpOp) -> CmpOp {
    match op {
        CmpOp::Lt => CmpOp::Gt,
        CmpOp::Gt => CmpOp::Lt,
        CmpOp::Le => CmpOp::Ge,
        CmpOp::Ge => CmpOp::Le,
        o => o,
    }
}

/// The values `x` for which some `y` in `ys` makes `x op y` true.
fn supported(op: CmpOp, ys: &Set) -> Set {
    let (lo, hi) = (min(ys), max(ys));
    match op {
        CmpOp::Lt => range(0, hi - 1),
        CmpOp::Le => range(0, hi),
        CmpOp::Gt => range(lo + 1, 255),
        CmpOp::Ge => range(lo, 255),
        CmpOp::Eq => *ys,
        // Only a lone y = v leaves x = v without support.
        CmpOp::Ne if lo == hi => and(&FULL, &range(lo, lo).map(|w| !w)),
        CmpOp::Ne => FULL,
        CmpOp::Approx => (-5..=5).fold([0; 4], |acc, k| or(&acc, &shift(ys, k))),
        // x is unsupported when every y lies within 5 of it: hi − 5 ≤ x ≤ lo + 5.
        CmpOp::NotApprox => range(hi - 5, lo + 5).map(|w| !w),
    }
}

/// The values `lo..=hi` (clamped to a byte; empty when `lo > hi`).
fn range(lo: i32, hi: i32) -> Set {
    let (lo, hi) = (lo.max(0), hi.min(255));
    let mut s = [0u64; 4];
    if lo > hi {
        return s;
    }
    for (w, word) in s.iter_mut().enumerate() {
        let (base, top) = (w as i32 * 64, w as i32 * 64 + 63);
        let (a, b) = (lo.max(base), hi.min(top));
        if a <= b {
            let n = (b - a + 1) as u32;
            let bits = if n == 64 { u64::MAX } else { (1u64 << n) - 1 };
            *word = bits << (a - base);
        }
    }
    s
}

fn or(a: &Set, b: &Set) -> Set {
    [a[0] | b[0], a[1] | b[1], a[2] | b[2], a[3] | b[3]]
}

/// `{v + k : v ∈ s} ∩ B`.
fn shift(s: &Set, k: i32) -> Set {
    let wide = (
        s[0] as u128 | (s[1] as u128) << 64,
        s[2] as u128 | (s[3] as u128) << 64,
    );
    // As a 256-bit number: bit v is value v.
    let (lo, hi) = wide;
    let (lo, hi) = match k {
        0 => (lo, hi),
        k if k > 0 => {
            let k = k as u32;
            (lo << k, hi << k | lo >> (128 - k))
        }
        k => {
            let k = (-k) as u32;
            (lo >> k | hi << (128 - k), hi >> k)
        }
    };
    [lo as u64, (lo >> 64) as u64, hi as u64, (hi >> 64) as u64]
}

fn min(s: &Set) -> i32 {
    s.iter()
        .enumerate()
        .find(|(_, w)| **w != 0)
        .map_or(256, |(i, w)| i as i32 * 64 + w.trailing_zeros() as i32)
}

fn max(s: &Set) -> i32 {
    s.iter()
        .enumerate()
        .rev()
        .find(|(_, w)| **w != 0)
        .map_or(-1, |(i, w)| i as i32 * 64 + 63 - w.leading_zeros() as i32)
}

/// The states that can follow `q` for some sensor values, and whether every question was
/// decided within the budget.
pub fn next_states<S: Space>(a: &Automaton<S>, q: u8) -> (Vec<u8>, bool) {
    let (Some(initial), Some(state)) = (a.initial(), a.state(q)) else {
        return (Vec::new(), true);
    };
    let conds: Vec<&Condition> = state.out.iter().map(|t| &t.cond).collect();
    let Compiled { vars, conds } = compile(&conds);
    let mut exact = true;
    // Conditions c_1..c_k with c_k the last: are the first false and the last as `last`?
    let mut live = |k: usize, last: bool| {
        let mut want = vec![false; k];
        if let Some(w) = want.last_mut() {
            *w = last;
        }
        Solver::solve(&vars, &conds[..k], &want).unwrap_or_else(|()| {
            exact = false;
            true
        })
    };
    let mut out: Vec<u8> = Vec::new();
    for (k, t) in state.out.iter().enumerate() {
        if !out.contains(&t.to) && live(k + 1, true) {
            out.push(t.to);
        }
    }
    if !out.contains(&initial) && live(state.out.len(), false) {
        out.push(initial);
    }
    (out, exact)
}

/// What [`analyse`] found out about an automaton.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Analysis {
    /// Some reachable state has two or more possible next states.
    pub senses: bool,
    /// The states reachable from the initial state along live transitions, in visiting order.
    pub reachable: Vec<u8>,
    /// The reachable states that sense.
    pub sensing_states: Vec<u8>,
    /// Liveness questions that exhausted the search budget (answered "live").
    pub undecided: u32,
}

/// Decides, for every reachable state, which states can follow it (see the module docs).
pub fn analyse<S: Space>(a: &Automaton<S>) -> Analysis {
    let mut out = Analysis::default();
    let Some(q0) = a.initial() else {
        return out;
    };
    let mut seen = [false; 256];
    seen[q0 as usize] = true;
    let mut todo = vec![q0];
    while let Some(q) = todo.pop() {
        out.reachable.push(q);
        let (next, exact) = next_states(a, q);
        out.undecided += (!exact) as u32;
        if next.len() >= 2 {
            out.sensing_states.push(q);
        }
        for n in next {
            if !seen[n as usize] {
                seen[n as usize] = true;
                todo.push(n);
            }
        }
    }
    out.senses = !out.sensing_states.is_empty();
    out
}

/// Whether what the automaton does next ever depends on its sensors (see the module docs).
pub fn senses<S: Space>(a: &Automaton<S>) -> bool {
    analyse(a).senses
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::automaton::{Behaviour, Marb};

    fn marb(text: &str) -> Marb {
        crate::text::parse::<Behaviour>(text).unwrap()
    }

    #[test]
    fn fig5a_senses_and_a_blind_automaton_does_not() {
        let fig5a = marb(
            "state 1 Move(1)\nstate 2 TurnLeft(1)\n1 -> 2 : h1 > 30\n2 -> 1 : (h1 <= 30 OR h2 ~ 40)\n",
        );
        let a = analyse(&fig5a);
        assert!(a.senses);
        assert_eq!(a.reachable, vec![1, 2]);
        // State 2's only edge and the implicit default both lead to state 1: it does not sense.
        assert_eq!(a.sensing_states, vec![1]);
        assert_eq!(a.undecided, 0);
        // Alternating Move / Turn without looking: true edges only.
        assert!(!senses(&marb(
            "state 1 Move(4)\nstate 2 TurnLeft(10)\n1 -> 2 : true\n2 -> 1 : true\n"
        )));
        assert!(!senses(&Marb::new()));
    }

    #[test]
    fn tautologies_and_shadowed_edges_do_not_sense() {
        // (transitions out of state 1, whether the automaton senses)
        let cases = [
            // h1 <= 255 is always true: the next state never depends on h1.
            ("1 -> 2 : h1 <= 255", false),
            // A tautology spread over two atoms.
            ("1 -> 2 : (h1 < 30 OR h1 >= 30)", false),
            // An edge after a true edge never fires.
            ("1 -> 2 : true\n1 -> 3 : h1 > 30", false),
            // Two live edges to the same state: the next state does not depend on the sensors.
            ("1 -> 2 : h1 > 30\n1 -> 2 : h1 <= 30", false),
            // Contradictions between sensors: h1 < h2 AND h2 < h1 never holds.
            ("1 -> 2 : (h1 < h2 AND h2 < h1)", false),
            // A chain h1 < h2 < h3 with h1 > 253 is impossible (h3 would exceed 255) ...
            ("1 -> 2 : ((h1 < h2 AND h2 < h3) AND h1 > 253)", false),
            // ... and with h1 > 252 possible (253 < 254 < 255).
            ("1 -> 2 : ((h1 < h2 AND h2 < h3) AND h1 > 252)", true),
        ];
        for (edges, expected) in cases {
            let a = marb(&format!(
                "state 1 Move(4)\nstate 2 Stop\nstate 3 Stop\n{edges}\n"
            ));
            assert_eq!(senses(&a), expected, "{edges}");
        }
    }

    #[test]
    fn only_reachable_states_count() {
        // State 3 senses but nothing leads to it: state 1 goes to 2 unconditionally, 2 to 1.
        let a = marb(
            "state 1 Move(4)\nstate 2 TurnLeft(10)\nstate 3 Stop\n1 -> 2 : true\n2 -> 1 : true\n3 -> 1 : h1 > 30\n",
        );
        let r = analyse(&a);
        assert!(!r.senses);
        assert_eq!(r.reachable, vec![1, 2]);
        // An edge to 3 that can fire makes it reachable, and then the automaton senses.
        let b = marb(
            "state 1 Move(4)\nstate 2 TurnLeft(10)\nstate 3 Stop\n1 -> 3 : 40 > 30\n3 -> 2 : h1 > 30\n",
        );
        assert_eq!(analyse(&b).sensing_states, vec![3]);
    }

    #[test]
    fn the_analysis_agrees_with_evaluation_on_every_value() {
        // One-sensor automata: enumerate all 256 values and compare with the exact answer.
        let cases = [
            "1 -> 2 : h3 ~ 200",
            "1 -> 2 : (h3 !~ 200 AND h3 > 190)",
            "1 -> 2 : (h3 != 7 OR h3 = 7)",
            "1 -> 2 : (h3 > 250 AND h3 < 251)",
            "1 -> 2 : h3 >= 1\n1 -> 1 : h3 < 1",
            "1 -> 1 : h3 < 9\n1 -> 2 : h3 < 5",
        ];
        for c in cases {
            let a = marb(&format!("state 1 Move(4)\nstate 2 Stop\n{c}\n"));
            let mut next: Vec<u8> = (0..=255u8)
                .map(|v| a.next(Some(1), &[0, 0, v, 0, 0, 0, 0]).unwrap())
                .collect();
            next.sort();
            next.dedup();
            let (mut exact, decided) = next_states(&a, 1);
            exact.sort();
            assert!(decided);
            assert_eq!(exact, next, "{c}");
        }
    }
}
