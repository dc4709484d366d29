//! Transition conditions of MARB and MAPT automata (paper Sec. 2, "Conditions").
//!
//! The grammar is `c ::= true | false | z1 ◁ z2 | (c1 AND c2) | (c1 OR c2)` with operands
//! `z ∈ {1..255} ∪ H` and `◁ ∈ {<, >, ≤, ≥, =, ≠, ≈, ≉}`, where `a ≈ b` iff `|a − b| ≤ 5`.
//!
//! A [`Condition`] is stored flat, in postfix order, as the script language builds it
//! ([`crate::script`]): a sequence of [`Token`]s that are either atoms ([`Atom`]: `true`,
//! `false` or one comparison) or connectives. Flat storage keeps evaluation, cloning and
//! dropping iterative, so a condition of any depth (a gene of any length can build one) never
//! overflows the call stack. [`CondBuilder`] is the postfix stack of the script interpreter with
//! the syntax rules that decide whether a symbol is "syntactically correct here".
//!
//! Sensor operands are stored by *index* into the automaton's sensor tuple (0-based); the
//! automaton's [`crate::automaton::Space`] gives them their paper names (`h1..h7` or
//! `h99..h103`).

use serde::{Deserialize, Serialize};
use std::fmt;

/// An operand `z ∈ B₊ ∪ H` of an atomic comparison.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Operand {
    /// The value of the sensor with this 0-based index (`h1` is index 0 for MARBs, `h99` is
    /// index 0 for MAPTs).
    Sensor(u8),
    /// A constant in `1..=255`; 0 is excluded by the paper ("for technical reasons").
    Const(u8),
}

impl Operand {
    #[inline]
    fn value(self, sensors: &[u8]) -> u8 {
        match self {
            Operand::Sensor(i) => sensors[i as usize],
            Operand::Const(c) => c,
        }
    }
}

/// The comparison operators `◁` of the paper, in the order the script's `TO` selects them
/// (`TO(X)` picks `ALL[X mod 8]`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum CmpOp {
    Lt,
    Gt,
    Le,
    Ge,
    Eq,
    Ne,
    /// `≈`: `|a − b| ≤ 5`.
    Approx,
    /// `≉`: not `≈`.
    NotApprox,
}

impl CmpOp {
    pub const ALL: [CmpOp; 8] = [
        CmpOp::Lt,
        CmpOp::Gt,
        CmpOp::Le,
        CmpOp::Ge,
        CmpOp::Eq,
        CmpOp::Ne,
        CmpOp::Approx,
        CmpOp::NotApprox,
    ];

    /// The ASCII spelling used by the text form.
    pub fn symbol(self) -> &'static str {
        match self {
            CmpOp::Lt => "<",
            CmpOp::Gt => ">",
            CmpOp::Le => "<=",
            CmpOp::Ge => ">=",
            CmpOp::Eq => "=",
            CmpOp::Ne => "!=",
            CmpOp::Approx => "~",
            CmpOp::NotApprox => "!~",
        }
    }

    /// The paper's spelling, used in DOT drawings.
    pub fn math_symbol(self) -> &'static str {
        match self {
            CmpOp::Lt => "<",
            CmpOp::Gt => ">",
            CmpOp::Le => "≤",
            CmpOp::Ge => "≥",
            CmpOp::Eq => "=",
            CmpOp::Ne => "≠",
            CmpOp::Approx => "≈",
            CmpOp::NotApprox => "≉",
        }
    }

    pub fn index(self) -> u8 {
        CmpOp::ALL.iter().position(|&o| o == self).expect("in ALL") as u8
    }

    #[inline]
    pub fn apply(self, a: u8, b: u8) -> bool {
        match self {
            CmpOp::Lt => a < b,
            CmpOp::Gt => a > b,
            CmpOp::Le => a <= b,
            CmpOp::Ge => a >= b,
            CmpOp::Eq => a == b,
            CmpOp::Ne => a != b,
            CmpOp::Approx => a.abs_diff(b) <= 5,
            CmpOp::NotApprox => a.abs_diff(b) > 5,
        }
    }
}

/// The connectives `∘ ∈ {AND, OR}`, in the order `TO` selects them (`ALL[X mod 2]`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Connective {
    And,
    Or,
}

impl Connective {
    pub const ALL: [Connective; 2] = [Connective::And, Connective::Or];

    pub fn word(self) -> &'static str {
        match self {
            Connective::And => "AND",
            Connective::Or => "OR",
        }
    }
}

/// An atomic condition: an atomic constant or an atomic comparison.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Atom {
    True,
    False,
    Cmp(Operand, CmpOp, Operand),
}

impl Atom {
    #[inline]
    fn eval(self, sensors: &[u8]) -> bool {
        match self {
            Atom::True => true,
            Atom::False => false,
            Atom::Cmp(a, op, b) => op.apply(a.value(sensors), b.value(sensors)),
        }
    }
}

/// One postfix symbol of a condition.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Token {
    Atom(Atom),
    Join(Connective),
}

/// A complete condition in postfix order (always exactly one value on the stack at the end).
#[derive(Clone, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(try_from = "Vec<Token>", into = "Vec<Token>")]
pub struct Condition {
    tokens: Vec<Token>,
}

/// Why a token sequence is not a condition.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum ConditionError {
    #[error("a condition needs at least one atom")]
    Empty,
    #[error("connective at postfix position {0} has fewer than two operands")]
    MissingOperand(usize),
    #[error("postfix sequence leaves {0} conditions unjoined")]
    Unjoined(usize),
    #[error("constant 0 is not allowed in a condition (use 1..=255)")]
    ZeroConstant,
    #[error("sensor index {index} out of range (the automaton has {count} sensors)")]
    SensorOutOfRange { index: u8, count: u8 },
}

impl TryFrom<Vec<Token>> for Condition {
    type Error = ConditionError;
    fn try_from(tokens: Vec<Token>) -> Result<Self, Self::Error> {
        let mut depth = 0usize;
        for (i, t) in tokens.iter().enumerate() {
            match t {
                Token::Atom(a) => {
                    if let Atom::Cmp(x, _, y) = a {
                        for z in [x, y] {
                            if *z == Operand::Const(0) {
                                return Err(ConditionError::ZeroConstant);
                            }
                        }
                    }
                    depth += 1;
                }
                Token::Join(_) => {
                    if depth < 2 {
                        return Err(ConditionError::MissingOperand(i));
                    }
                    depth -= 1;
                }
            }
        }
        match depth {
            0 => Err(ConditionError::Empty),
            1 => Ok(Condition { tokens }),
            n => Err(ConditionError::Unjoined(n)),
        }
    }
}

impl From<Condition> for Vec<Token> {
    fn from(c: Condition) -> Self {
        c.tokens
    }
}

impl Condition {
    /// The condition `true`.
    pub fn always() -> Self {
        Condition {
            tokens: vec![Token::Atom(Atom::True)],
        }
    }

    /// A single atom.
    pub fn atom(a: Atom) -> Self {
        Condition {
            tokens: vec![Token::Atom(a)],
        }
    }

    /// `(self ∘ other)`.
    pub fn join(mut self, con: Connective, other: Condition) -> Self {
        self.tokens.extend(other.tokens);
        self.tokens.push(Token::Join(con));
        self
    }

    pub fn tokens(&self) -> &[Token] {
        &self.tokens
    }

    /// Number of postfix symbols (atoms plus connectives).
    pub fn len(&self) -> usize {
        self.tokens.len()
    }

    /// Always false: a condition holds at least one atom. Present for API symmetry.
    pub fn is_empty(&self) -> bool {
        self.tokens.is_empty()
    }

    /// The sensors the condition reads, as a bit mask (bit `i` for sensor index `i`).
    pub fn sensor_mask(&self) -> u32 {
        let mut m = 0u32;
        for t in &self.tokens {
            if let Token::Atom(Atom::Cmp(a, _, b)) = t {
                for z in [a, b] {
                    if let Operand::Sensor(i) = *z {
                        m |= 1 << i;
                    }
                }
            }
        }
        m
    }

    /// Checks that every sensor operand indexes into a tuple of `count` sensors.
    pub fn check_sensors(&self, count: u8) -> Result<(), ConditionError> {
        for t in &self.tokens {
            if let Token::Atom(Atom::Cmp(a, _, b)) = t {
                for z in [a, b] {
                    if let Operand::Sensor(index) = *z
                        && index >= count
                    {
                        return Err(ConditionError::SensorOutOfRange { index, count });
                    }
                }
            }
        }
        Ok(())
    }

    /// `E(c, v)`: evaluates the condition on the sensor tuple `sensors`.
    ///
    /// Every sensor index must be in range of `sensors` (guaranteed for conditions inside an
    /// [`crate::automaton::Automaton`] evaluated on that automaton's sensor tuple).
    #[inline]
    pub fn eval(&self, sensors: &[u8]) -> bool {
        // Fast path: a lone atom (the common case in evolved automata).
        if let [Token::Atom(a)] = self.tokens.as_slice() {
            return a.eval(sensors);
        }
        // Bit stack for the first 64 levels, spilling into a Vec only for deeper conditions.
        let mut bits: u64 = 0;
        let mut len: usize = 0;
        let mut spill: Vec<bool> = Vec::new();
        for t in &self.tokens {
            match *t {
                Token::Atom(a) => {
                    let v = a.eval(sensors);
                    if len >= 64 {
                        spill.push(bits >> 63 == 1);
                    }
                    bits = (bits << 1) | v as u64;
                    len += 1;
                }
                Token::Join(c) => {
                    let b = bits & 1 == 1;
                    bits >>= 1;
                    len -= 1;
                    if len >= 64 {
                        bits |= (spill.pop().expect("spilled") as u64) << 63;
                    }
                    let a = bits & 1 == 1;
                    let v = match c {
                        Connective::And => a && b,
                        Connective::Or => a || b,
                    };
                    bits = (bits & !1) | v as u64;
                }
            }
        }
        bits & 1 == 1
    }

    /// Renders the condition in infix notation with an operand-naming function, in time
    /// linear in its size (an explicit stack, no recursion).
    pub fn render(
        &self,
        name: &dyn Fn(Operand) -> String,
        ops: &dyn Fn(CmpOp) -> &'static str,
    ) -> String {
        // Children of every connective, found from the postfix order.
        let mut children: Vec<(usize, usize)> = vec![(0, 0); self.tokens.len()];
        let mut roots: Vec<usize> = Vec::new();
        for (i, t) in self.tokens.iter().enumerate() {
            if let Token::Join(_) = t {
                let b = roots.pop().expect("valid postfix");
                let a = roots.pop().expect("valid postfix");
                children[i] = (a, b);
            }
            roots.push(i);
        }
        enum Step {
            Node(usize),
            Text(&'static str),
        }
        let mut out = String::new();
        let mut todo = vec![Step::Node(roots.pop().expect("valid postfix"))];
        while let Some(step) = todo.pop() {
            match step {
                Step::Text(s) => out.push_str(s),
                Step::Node(i) => match self.tokens[i] {
                    Token::Atom(Atom::True) => out.push_str("true"),
                    Token::Atom(Atom::False) => out.push_str("false"),
                    Token::Atom(Atom::Cmp(a, op, b)) => {
                        out.push_str(&name(a));
                        out.push(' ');
                        out.push_str(ops(op));
                        out.push(' ');
                        out.push_str(&name(b));
                    }
                    Token::Join(c) => {
                        let (a, b) = children[i];
                        out.push('(');
                        todo.push(Step::Text(")"));
                        todo.push(Step::Node(b));
                        todo.push(Step::Text(match c {
                            Connective::And => " AND ",
                            Connective::Or => " OR ",
                        }));
                        todo.push(Step::Node(a));
                    }
                },
            }
        }
        out
    }
}

/// What kind of postfix symbol is syntactically correct at a point of condition building.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Slot {
    Operand,
    Constant,
    Comparison,
    Connective,
}

/// The condition memory of the script interpreter: a postfix stack `C^k Z^m` with `k`
/// finished sub-conditions and `m ∈ {0, 1, 2}` pending operands.
///
/// Syntax rules (what "correct here" means for `TH`, `TC`, `TO`):
/// - an operand (`TH`) fits unless two operands are pending (`m < 2`);
/// - an atomic constant (`TC`) fits when no operand is pending (`m = 0`);
/// - a comparison (`TO`) fits when two operands are pending (`m = 2`);
/// - a connective (`TO`) fits when two conditions are on top (`m = 0, k ≥ 2`).
///
/// Comparisons and connectives are never possible at the same time, so `TO(X)` maps `X` by
/// modulo onto whichever of the two fits.
#[derive(Clone, Debug, Default)]
pub struct CondBuilder {
    tokens: Vec<Token>,
    /// Number of finished sub-conditions on the stack (`k`).
    finished: usize,
    /// Pending operands (`m` = `pending.len()`).
    pending: Vec<Operand>,
}

impl CondBuilder {
    pub fn fits(&self, slot: Slot) -> bool {
        let m = self.pending.len();
        match slot {
            Slot::Operand => m < 2,
            Slot::Constant => m == 0,
            Slot::Comparison => m == 2,
            Slot::Connective => m == 0 && self.finished >= 2,
        }
    }

    /// True when the memory holds exactly one finished condition.
    pub fn is_finished(&self) -> bool {
        self.pending.is_empty() && self.finished == 1
    }

    pub fn is_empty(&self) -> bool {
        self.pending.is_empty() && self.finished == 0
    }

    /// The slot that finishing must fill next, or `None` when finished: an operand while fewer
    /// than two are pending and nothing is finished (so an empty memory becomes a whole
    /// comparison, the paper's "finish cond by using standard values"; see `docs/MODEL.md`),
    /// the comparison over two pending operands, connectives while two or more conditions are
    /// on the stack.
    pub fn next_missing(&self) -> Option<Slot> {
        match self.pending.len() {
            1 => Some(Slot::Operand),
            2 => Some(Slot::Comparison),
            _ if self.finished == 0 => Some(Slot::Operand),
            _ if self.finished >= 2 => Some(Slot::Connective),
            _ => None,
        }
    }

    /// The operands pushed and not yet compared (at most two).
    pub fn pending(&self) -> &[Operand] {
        &self.pending
    }

    /// Pushes an operand. Caller checks [`Slot::Operand`] fits.
    pub fn push_operand(&mut self, z: Operand) {
        debug_assert!(self.fits(Slot::Operand));
        self.pending.push(z);
    }

    /// Pushes `true` or `false`. Caller checks [`Slot::Constant`] fits.
    pub fn push_constant(&mut self, value: bool) {
        debug_assert!(self.fits(Slot::Constant));
        self.tokens
            .push(Token::Atom(if value { Atom::True } else { Atom::False }));
        self.finished += 1;
    }

    /// Pushes a comparison over the two pending operands. Caller checks it fits.
    pub fn push_comparison(&mut self, op: CmpOp) {
        debug_assert!(self.fits(Slot::Comparison));
        let b = self.pending.pop().expect("two pending");
        let a = self.pending.pop().expect("two pending");
        self.tokens.push(Token::Atom(Atom::Cmp(a, op, b)));
        self.finished += 1;
    }

    /// Pushes a connective joining the two topmost conditions. Caller checks it fits.
    pub fn push_connective(&mut self, c: Connective) {
        debug_assert!(self.fits(Slot::Connective));
        self.tokens.push(Token::Join(c));
        self.finished -= 1;
    }

    /// Takes the finished condition out and empties the memory. Caller checks
    /// [`CondBuilder::is_finished`].
    pub fn take(&mut self) -> Condition {
        debug_assert!(self.is_finished());
        self.finished = 0;
        Condition {
            tokens: std::mem::take(&mut self.tokens),
        }
    }
}

impl fmt::Display for Condition {
    /// Infix with 0-based sensor indices (`s0`); automata print with their own sensor names.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let s = self.render(
            &|z| match z {
                Operand::Sensor(i) => format!("s{i}"),
                Operand::Const(c) => c.to_string(),
            },
            &|o| o.symbol(),
        );
        f.write_str(&s)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cmp(a: Operand, op: CmpOp, b: Operand) -> Condition {
        Condition::atom(Atom::Cmp(a, op, b))
    }

    #[test]
    fn approx_is_within_five() {
        assert!(CmpOp::Approx.apply(10, 15));
        assert!(CmpOp::Approx.apply(15, 10));
        assert!(!CmpOp::Approx.apply(10, 16));
        assert!(CmpOp::NotApprox.apply(10, 16));
        assert!(!CmpOp::NotApprox.apply(0, 5));
    }

    #[test]
    fn paper_examples_of_sec_2_evaluate_as_stated() {
        // h1 < h2, 20 > h7 over V = (v1..v7)
        let v = [10, 20, 0, 0, 0, 0, 19];
        assert!(cmp(Operand::Sensor(0), CmpOp::Lt, Operand::Sensor(1)).eval(&v));
        assert!(cmp(Operand::Const(20), CmpOp::Gt, Operand::Sensor(6)).eval(&v));
        let v2 = [10, 20, 0, 0, 0, 0, 20];
        assert!(!cmp(Operand::Const(20), CmpOp::Gt, Operand::Sensor(6)).eval(&v2));
        // (h100 ≈ h99 OR h102 ≉ 120) over V_trans = (v99, v100, v101, v102, v103)
        let c = cmp(Operand::Sensor(1), CmpOp::Approx, Operand::Sensor(0)).join(
            Connective::Or,
            cmp(Operand::Sensor(3), CmpOp::NotApprox, Operand::Const(120)),
        );
        assert!(c.eval(&[50, 54, 0, 120, 0])); // first disjunct
        assert!(c.eval(&[50, 60, 0, 100, 0])); // second disjunct
        assert!(!c.eval(&[50, 60, 0, 118, 0])); // neither
        // h1 > 0 is written h1 ≥ 1.
        let ge1 = cmp(Operand::Sensor(0), CmpOp::Ge, Operand::Const(1));
        for x in 0..=255u8 {
            assert_eq!(ge1.eval(&[x, 0, 0, 0, 0, 0, 0]), x > 0);
        }
    }

    #[test]
    fn zero_constant_is_rejected() {
        let toks = vec![Token::Atom(Atom::Cmp(
            Operand::Sensor(0),
            CmpOp::Gt,
            Operand::Const(0),
        ))];
        assert_eq!(Condition::try_from(toks), Err(ConditionError::ZeroConstant));
    }

    #[test]
    fn malformed_postfix_is_rejected() {
        let t = Token::Atom(Atom::True);
        let and = Token::Join(Connective::And);
        assert_eq!(Condition::try_from(vec![]), Err(ConditionError::Empty));
        assert_eq!(
            Condition::try_from(vec![t, and]),
            Err(ConditionError::MissingOperand(1))
        );
        assert_eq!(
            Condition::try_from(vec![t, t]),
            Err(ConditionError::Unjoined(2))
        );
        assert!(Condition::try_from(vec![t, t, and]).is_ok());
    }

    #[test]
    fn deep_conditions_evaluate_like_shallow_reasoning() {
        // true AND true AND ... AND false (right-deep, 200 levels) is false; with OR it is true.
        for (con, expect) in [(Connective::And, false), (Connective::Or, true)] {
            let mut toks = Vec::new();
            for _ in 0..200 {
                toks.push(Token::Atom(Atom::True));
            }
            toks.push(Token::Atom(Atom::False));
            for _ in 0..200 {
                toks.push(Token::Join(con));
            }
            let c = Condition::try_from(toks).unwrap();
            assert_eq!(c.eval(&[]), expect);
        }
    }

    /// Reference evaluator on a plain `Vec<bool>` stack.
    fn reference(c: &Condition, v: &[u8]) -> bool {
        let mut st = Vec::new();
        for t in c.tokens() {
            match *t {
                Token::Atom(a) => st.push(a.eval(v)),
                Token::Join(j) => {
                    let b = st.pop().unwrap();
                    let a = st.pop().unwrap();
                    st.push(match j {
                        Connective::And => a && b,
                        Connective::Or => a || b,
                    });
                }
            }
        }
        st.pop().unwrap()
    }

    proptest::proptest! {
        #[test]
        fn bit_stack_matches_reference(atoms in proptest::collection::vec(0u8..=255, 1..300), joins in proptest::collection::vec(proptest::bool::ANY, 300), split in 0usize..300) {
            // Push a prefix of atoms deep, then interleave joins: exercises the 64-level spill.
            let mut toks = Vec::new();
            let split = split.min(atoms.len());
            let mut depth = 0;
            let atom = |x: u8| Token::Atom(Atom::Cmp(Operand::Sensor(0), CmpOp::Lt, Operand::Const(x.max(1))));
            for &x in &atoms[..split] { toks.push(atom(x)); depth += 1; }
            for (i, &x) in atoms[split..].iter().enumerate() {
                toks.push(atom(x)); depth += 1;
                if depth >= 2 && joins[i] { toks.push(Token::Join(Connective::And)); depth -= 1; }
            }
            let mut j = 0;
            while depth > 1 { toks.push(Token::Join(if joins[j % 300] { Connective::Or } else { Connective::And })); depth -= 1; j += 1; }
            let c = Condition::try_from(toks).unwrap();
            for v in [0u8, 64, 128, 200, 255] {
                proptest::prop_assert_eq!(c.eval(&[v]), reference(&c, &[v]));
            }
        }
    }

    #[test]
    fn builder_follows_syntax_rules() {
        let mut b = CondBuilder::default();
        assert!(b.fits(Slot::Operand) && b.fits(Slot::Constant));
        assert!(!b.fits(Slot::Comparison) && !b.fits(Slot::Connective));
        b.push_operand(Operand::Sensor(0));
        assert!(!b.fits(Slot::Constant) && !b.fits(Slot::Comparison));
        b.push_operand(Operand::Const(30));
        assert!(!b.fits(Slot::Operand) && b.fits(Slot::Comparison));
        b.push_comparison(CmpOp::Gt);
        assert!(b.is_finished());
        b.push_constant(false);
        assert!(b.fits(Slot::Connective));
        b.push_connective(Connective::Or);
        let c = b.take();
        assert!(b.is_empty());
        assert_eq!(c.to_string(), "(s0 > 30 OR false)");
        assert!(c.eval(&[31]));
        assert!(!c.eval(&[30]));
    }
}
