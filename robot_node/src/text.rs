//! The text form of automata, in the paper's notation, and its Graphviz drawing.
//!
//! ```text
//! # comment
//! state 1 Move(1)
//! state 2 TurnLeft(1)
//! 1 -> 2 : h1 > 30
//! 2 -> 1 : (h1 <= 30 OR h2 ~ 40)
//! ```
//!
//! - `state <name> <Command>[(<param>[, <additional>])]`: the first `state` line is the initial
//!   state; omitted parameters are 0, so parentheses are optional for `Stop`, `Idle`, `NXT`.
//! - `<from> -> <to> : <condition>`: per source state, the lines keep their order as the
//!   insertion order of the transitions. States may be declared after the lines that use them.
//! - Conditions follow the grammar of Sec. 2: `true`, `false`, `z1 ◁ z2` with `z` a sensor
//!   (`h1..h7` for MARBs, `h99..h103` for MAPTs) or a constant `1..255`, and `(c1 AND c2)`,
//!   `(c1 OR c2)` (connectives always inside parentheses; redundant parentheses are accepted).
//!   Comparisons: `< > <= >= = != ~ !~` (`~` is ≈, `!~` is ≉); `≤ ≥ ≠ ≈ ≉` are accepted too.
//!
//! [`print`] writes states in insertion order, then transitions grouped by source state in
//! state order; `parse(print(a)) == a` for every automaton.

use crate::automaton::{Automaton, CommandSet, Operation, Space, State, Transition};
use crate::condition::{Atom, CmpOp, Condition, Connective, Operand, Token};
use std::fmt::Write;

/// A syntax or consistency error, with the 1-based line it was found on (0: the whole text).
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("{}{message}", if *.line == 0 { String::new() } else { format!("line {}: ", .line) })]
pub struct ParseError {
    pub line: usize,
    pub message: String,
}

/// The longest text [`parse`] reads, in bytes: an automaton of [`MAX_TRANSITIONS`] transitions
/// with conditions of a few comparisons each fits, and parsing it takes about 160 MB (parsing
/// needs some 40 bytes per byte of text; a 50 MB file took 2.3 GB).
///
/// [`MAX_TRANSITIONS`]: crate::genome::MAX_TRANSITIONS
pub const MAX_TEXT_LEN: usize = 4 << 20;

fn err<T>(line: usize, message: impl Into<String>) -> Result<T, ParseError> {
    Err(ParseError {
        line,
        message: message.into(),
    })
}

/// Writes an operation: at least as many parameters as the command reads, more when nonzero.
pub fn print_op<C: CommandSet>(op: &Operation<C>) -> String {
    let needed = if op.y != 0 {
        2
    } else if op.x != 0 {
        1
    } else {
        0
    };
    match needed.max(op.cmd.arity()) {
        0 => op.cmd.name().to_string(),
        1 => format!("{}({})", op.cmd.name(), op.x),
        _ => format!("{}({}, {})", op.cmd.name(), op.x, op.y),
    }
}

fn operand_name<S: Space>(z: Operand) -> String {
    match z {
        Operand::Sensor(i) => Automaton::<S>::sensor_name(i),
        Operand::Const(c) => c.to_string(),
    }
}

/// A condition in the text form.
pub fn print_condition<S: Space>(c: &Condition) -> String {
    c.render(&operand_name::<S>, &|o| o.symbol())
}

/// An automaton in the text form.
pub fn print<S: Space>(a: &Automaton<S>) -> String {
    let mut out = String::new();
    for s in a.states() {
        let _ = writeln!(out, "state {} {}", s.name, print_op(&s.op));
    }
    for s in a.states() {
        for t in &s.out {
            let _ = writeln!(
                out,
                "{} -> {} : {}",
                s.name,
                t.to,
                print_condition::<S>(&t.cond)
            );
        }
    }
    out
}

fn parse_u8(word: &str, what: &str, line: usize) -> Result<u8, ParseError> {
    match word.trim().parse::<u8>() {
        Ok(v) => Ok(v),
        Err(_) => err(
            line,
            format!("expected {what} (0..=255), found `{}`", word.trim()),
        ),
    }
}

fn parse_name(word: &str, line: usize) -> Result<u8, ParseError> {
    match word.trim().parse::<u8>() {
        Ok(v) if v >= 1 => Ok(v),
        _ => err(
            line,
            format!("expected a state name (1..=255), found `{}`", word.trim()),
        ),
    }
}

fn parse_op<S: Space>(text: &str, line: usize) -> Result<Operation<S::Cmd>, ParseError> {
    let text = text.trim();
    let (name, params) = match text.find('(') {
        Some(p) => {
            let Some(inner) = text[p + 1..].strip_suffix(')') else {
                return err(line, format!("expected `)` at the end of `{text}`"));
            };
            (text[..p].trim(), Some(inner))
        }
        None => (text, None),
    };
    let Some(cmd) = S::Cmd::from_name(name) else {
        let all: Vec<_> = S::Cmd::ALL.iter().map(|c| c.name()).collect();
        return err(
            line,
            format!(
                "unknown {} command `{name}` (expected one of {})",
                S::KIND,
                all.join(", ")
            ),
        );
    };
    let mut xy = [0u8; 2];
    if let Some(inner) = params {
        let parts: Vec<&str> = inner.split(',').collect();
        if parts.len() > 2 {
            return err(line, format!("`{name}` takes at most 2 parameters"));
        }
        if !(parts.len() == 1 && parts[0].trim().is_empty()) {
            for (k, p) in parts.iter().enumerate() {
                xy[k] = parse_u8(p, "a parameter", line)?;
            }
        }
    }
    Ok(Operation::new(cmd, xy[0], xy[1]))
}

#[derive(Clone, Debug, PartialEq)]
enum Tok {
    Open,
    Close,
    Cmp(CmpOp),
    Word(String),
}

fn tokenize(s: &str, line: usize) -> Result<Vec<Tok>, ParseError> {
    let mut out = Vec::new();
    let chars: Vec<char> = s.chars().collect();
    let mut i = 0;
    while i < chars.len() {
        let c = chars[i];
        let next = chars.get(i + 1).copied();
        let two = |op| (op, 2);
        let (tok, len) = match (c, next) {
            (c, _) if c.is_whitespace() => {
                i += 1;
                continue;
            }
            ('(', _) => (Tok::Open, 1),
            (')', _) => (Tok::Close, 1),
            ('<', Some('=')) => two(Tok::Cmp(CmpOp::Le)),
            ('>', Some('=')) => two(Tok::Cmp(CmpOp::Ge)),
            ('!', Some('=')) => two(Tok::Cmp(CmpOp::Ne)),
            ('!', Some('~')) => two(Tok::Cmp(CmpOp::NotApprox)),
            ('=', Some('=')) => two(Tok::Cmp(CmpOp::Eq)),
            ('<', _) => (Tok::Cmp(CmpOp::Lt), 1),
            ('>', _) => (Tok::Cmp(CmpOp::Gt), 1),
            ('=', _) => (Tok::Cmp(CmpOp::Eq), 1),
            ('~', _) => (Tok::Cmp(CmpOp::Approx), 1),
            ('≤', _) => (Tok::Cmp(CmpOp::Le), 1),
            ('≥', _) => (Tok::Cmp(CmpOp::Ge), 1),
            ('≠', _) => (Tok::Cmp(CmpOp::Ne), 1),
            ('≈', _) => (Tok::Cmp(CmpOp::Approx), 1),
            ('≉', _) => (Tok::Cmp(CmpOp::NotApprox), 1),
            (c, _) if c.is_ascii_alphanumeric() || c == '_' => {
                let start = i;
                while i < chars.len() && (chars[i].is_ascii_alphanumeric() || chars[i] == '_') {
                    i += 1;
                }
                out.push(Tok::Word(chars[start..i].iter().collect()));
                continue;
            }
            (c, _) => return err(line, format!("unexpected character `{c}` in condition")),
        };
        out.push(tok);
        i += len;
    }
    Ok(out)
}

fn parse_operand<S: Space>(tok: Option<&Tok>, line: usize) -> Result<Operand, ParseError> {
    let lo = S::SENSOR_FIRST as u16;
    let hi = lo + S::SENSOR_COUNT as u16 - 1;
    let expected = format!("an operand (h{lo}..h{hi} or a constant 1..255)");
    let Some(Tok::Word(w)) = tok else {
        return err(line, format!("expected {expected}"));
    };
    if let Some(n) = w.strip_prefix('h') {
        match n.parse::<u16>() {
            Ok(k) if (lo..=hi).contains(&k) => Ok(Operand::Sensor((k - lo) as u8)),
            _ => err(
                line,
                format!(
                    "unknown sensor `{w}` for a {} (sensors are h{lo}..h{hi})",
                    S::KIND
                ),
            ),
        }
    } else {
        match w.parse::<u16>() {
            Ok(0) => err(
                line,
                "constant 0 is not allowed in a condition (use 1..255)",
            ),
            Ok(k) if k <= 255 => Ok(Operand::Const(k as u8)),
            _ => err(line, format!("expected {expected}, found `{w}`")),
        }
    }
}

/// An open parenthesis of a condition being parsed: its connective once seen, and how many
/// complete operands it has.
struct Frame {
    conn: Option<Connective>,
    parts: u8,
}

/// The state of [`parse_condition`]: the open parentheses, the postfix output so far, and how
/// many complete conditions stand at the top level.
struct ConditionParser {
    line: usize,
    frames: Vec<Frame>,
    out: Vec<Token>,
    top_level: usize,
}

impl ConditionParser {
    /// A complete operand ended (an atom, or a closed parenthesis).
    fn operand_done(&mut self) {
        match self.frames.last_mut() {
            Some(f) => f.parts += 1,
            None => self.top_level += 1,
        }
    }

    /// Where a condition is expected, at `toks[i]`; returns how many tokens it took and whether
    /// a condition is still expected after them.
    fn expression<S: Space>(
        &mut self,
        toks: &[Tok],
        i: usize,
    ) -> Result<(usize, bool), ParseError> {
        let line = self.line;
        match &toks[i] {
            Tok::Open => {
                self.frames.push(Frame {
                    conn: None,
                    parts: 0,
                });
                Ok((1, true))
            }
            Tok::Word(w) if w == "true" || w == "false" => {
                let atom = if w == "true" { Atom::True } else { Atom::False };
                self.out.push(Token::Atom(atom));
                self.operand_done();
                Ok((1, false))
            }
            t @ Tok::Word(_) => {
                let a = parse_operand::<S>(Some(t), line)?;
                let Some(Tok::Cmp(op)) = toks.get(i + 1) else {
                    return err(
                        line,
                        "expected a comparison (< > <= >= = != ~ !~) after an operand",
                    );
                };
                let b = parse_operand::<S>(toks.get(i + 2), line)?;
                self.out.push(Token::Atom(Atom::Cmp(a, *op, b)));
                self.operand_done();
                Ok((3, false))
            }
            _ => err(
                line,
                "expected a condition (true, false, a comparison or `(`)",
            ),
        }
    }

    /// After a complete condition, at `t`; returns whether a condition is expected next.
    fn after_expression(&mut self, t: &Tok) -> Result<bool, ParseError> {
        let line = self.line;
        match t {
            Tok::Word(w) if w.eq_ignore_ascii_case("and") || w.eq_ignore_ascii_case("or") => {
                let conn = if w.eq_ignore_ascii_case("and") {
                    Connective::And
                } else {
                    Connective::Or
                };
                match self.frames.last_mut() {
                    Some(f) if f.conn.is_none() && f.parts == 1 => f.conn = Some(conn),
                    Some(_) => {
                        return err(
                            line,
                            format!("`{w}` needs its own parentheses: write ((a AND b) OR c)"),
                        );
                    }
                    None => {
                        return err(
                            line,
                            format!("`{w}` must be inside parentheses: write (a {w} b)"),
                        );
                    }
                }
                Ok(true)
            }
            Tok::Close => {
                let Some(f) = self.frames.pop() else {
                    return err(line, "unbalanced `)`");
                };
                match (f.conn, f.parts) {
                    (Some(c), 2) => self.out.push(Token::Join(c)),
                    (None, 1) => {}
                    _ => return err(line, "incomplete condition before `)`"),
                }
                self.operand_done();
                Ok(false)
            }
            _ => err(line, "expected AND, OR or `)` after a condition"),
        }
    }
}

/// Parses a condition (iteratively: nesting depth is only limited by memory).
pub fn parse_condition<S: Space>(s: &str, line: usize) -> Result<Condition, ParseError> {
    let toks = tokenize(s, line)?;
    let mut p = ConditionParser {
        line,
        frames: Vec::new(),
        out: Vec::new(),
        top_level: 0,
    };
    let mut expect_expr = true;
    let mut i = 0;
    while i < toks.len() {
        if expect_expr {
            let (took, expect) = p.expression::<S>(&toks, i)?;
            i += took;
            expect_expr = expect;
        } else {
            expect_expr = p.after_expression(&toks[i])?;
            i += 1;
        }
    }
    if !p.frames.is_empty() {
        return err(line, "missing `)`");
    }
    if expect_expr || p.top_level != 1 {
        return err(line, "expected one complete condition");
    }
    Condition::try_from(p.out).map_err(|e| ParseError {
        line,
        message: e.to_string(),
    })
}

/// The state declared by `state <rest>` on `line`: its name and operation; `declared` holds
/// the line each state was declared on (0: not yet), and a second declaration is refused.
fn parse_state<S: Space>(
    rest: &str,
    line: usize,
    declared: &mut [usize; 256],
) -> Result<State<S>, ParseError> {
    let rest = rest.trim_start();
    let (name, op) = rest.split_once(char::is_whitespace).unwrap_or((rest, ""));
    let name = parse_name(name, line)?;
    if declared[name as usize] != 0 {
        return err(
            line,
            format!(
                "state {name} is already declared on line {}",
                declared[name as usize]
            ),
        );
    }
    if op.trim().is_empty() {
        return err(
            line,
            format!("state {name} needs an operation, e.g. `state {name} Stop`"),
        );
    }
    declared[name as usize] = line;
    Ok(State {
        name,
        op: parse_op::<S>(op, line)?,
        out: Vec::new(),
    })
}

/// Parses an automaton of space `S` from the text form.
pub fn parse<S: Space>(text: &str) -> Result<Automaton<S>, ParseError> {
    use crate::genome::MAX_TRANSITIONS;
    if text.len() > MAX_TEXT_LEN {
        return err(
            0,
            format!(
                "the text has {} bytes (allowed: 0..={MAX_TEXT_LEN})",
                text.len()
            ),
        );
    }
    let mut states: Vec<State<S>> = Vec::new();
    let mut declared = [0usize; 256]; // line of declaration
    let mut edges: Vec<(usize, u8, u8, Condition)> = Vec::new();
    for (k, raw) in text.lines().enumerate() {
        let line = k + 1;
        let content = raw.split('#').next().unwrap_or("").trim();
        if content.is_empty() {
            continue;
        }
        if let Some(rest) = content
            .strip_prefix("state ")
            .or_else(|| content.strip_prefix("state\t"))
        {
            states.push(parse_state::<S>(rest, line, &mut declared)?);
        } else if let Some((head, cond)) = content.split_once(':') {
            let Some((from, to)) = head.split_once("->") else {
                return err(line, "expected `<from> -> <to> : <condition>`");
            };
            let from = parse_name(from, line)?;
            let to = parse_name(to, line)?;
            if edges.len() == MAX_TRANSITIONS {
                return err(
                    line,
                    format!(
                        "more than {MAX_TRANSITIONS} transitions (allowed: 0..={MAX_TRANSITIONS})"
                    ),
                );
            }
            edges.push((line, from, to, parse_condition::<S>(cond, line)?));
        } else {
            return err(
                line,
                format!(
                    "expected `state <name> <Command>(..)` or `<from> -> <to> : <condition>`, found `{content}`"
                ),
            );
        }
    }
    for (line, from, to, cond) in edges {
        for s in [from, to] {
            if declared[s as usize] == 0 {
                return err(
                    line,
                    format!("state {s} is not declared (add `state {s} <Command>(..)`)"),
                );
            }
        }
        let src = states
            .iter_mut()
            .find(|s| s.name == from)
            .expect("declared");
        src.out.push(Transition { to, cond });
    }
    Automaton::from_states(states).map_err(|e| ParseError {
        line: 0,
        message: e.to_string(),
    })
}

/// Graphviz DOT, drawn like the paper's Fig. 5 and Fig. 10: each state a circle with its name
/// on top, the additional parameter in brackets in the middle, command and parameter at the
/// bottom; conditions on the edges; an arrow into the initial state.
pub fn dot<S: Space>(a: &Automaton<S>) -> String {
    let mut out = String::new();
    let _ = writeln!(out, "digraph {} {{", S::KIND);
    let _ = writeln!(out, "  rankdir=LR;");
    let _ = writeln!(
        out,
        "  node [shape=circle, fontname=\"Helvetica\", fontsize=11];"
    );
    let _ = writeln!(out, "  edge [fontname=\"Helvetica\", fontsize=10];");
    if let Some(q0) = a.initial() {
        let _ = writeln!(out, "  start [shape=point, width=0.08];");
        let _ = writeln!(out, "  start -> q{q0};");
    }
    for s in a.states() {
        let _ = writeln!(
            out,
            "  q{} [label=\"{}\\n({})\\n{} {}\"];",
            s.name,
            s.name,
            s.op.y,
            s.op.cmd.name(),
            s.op.x
        );
    }
    for s in a.states() {
        for t in &s.out {
            let label = t.cond.render(&operand_name::<S>, &|o| o.math_symbol());
            let _ = writeln!(out, "  q{} -> q{} [label=\"{}\"];", s.name, t.to, label);
        }
    }
    out.push_str("}\n");
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::automaton::{Behaviour, BehaviourCmd, Translation, TranslatorCmd};

    const EXAMPLE: &str = "# comment\nstate 1 Move(1)\nstate 2 TurnLeft(1)\n1 -> 2 : h1 > 30\n2 -> 1 : (h1 <= 30 OR h2 ~ 40)\n";

    #[test]
    fn parses_the_issue_example() {
        let a = parse::<Behaviour>(EXAMPLE).unwrap();
        assert_eq!(a.initial(), Some(1));
        assert_eq!(
            a.op(2).unwrap(),
            Operation::new(BehaviourCmd::TurnLeft, 1, 0)
        );
        assert_eq!(a.transition_count(), 2);
        let c = &a.state(2).unwrap().out[0].cond;
        assert!(c.eval(&[30, 0, 0, 0, 0, 0, 0]));
        assert!(c.eval(&[99, 44, 0, 0, 0, 0, 0]));
        assert!(!c.eval(&[99, 46, 0, 0, 0, 0, 0]));
        let printed = print(&a);
        assert_eq!(printed, EXAMPLE.trim_start_matches("# comment\n"));
        assert_eq!(parse::<Behaviour>(&printed).unwrap(), a);
    }

    #[test]
    fn parses_translators_and_bare_commands() {
        let t = parse::<Translation>(
            "state 1 edg(99, 100)\nstate 2 NXT\nstate 3 RC(101, 7)\n1 -> 2 : h99 != h100\n",
        )
        .unwrap();
        assert_eq!(t.op(2).unwrap().cmd, TranslatorCmd::NXT);
        assert_eq!(t.op(3).unwrap(), Operation::new(TranslatorCmd::RC, 101, 7));
        assert!(print(&t).contains("state 2 NXT\n"));
    }

    #[test]
    fn texts_and_automata_past_their_bounds_are_refused() {
        // Issue 12: encoding a 50 MB automaton took 2.3 GB.
        let big = format!("state 1 Stop\n{}", " ".repeat(MAX_TEXT_LEN));
        assert_eq!(
            parse::<Behaviour>(&big).unwrap_err().to_string(),
            format!(
                "the text has {} bytes (allowed: 0..=4194304)",
                MAX_TEXT_LEN + 13
            )
        );
        let many = format!(
            "state 1 Stop\n{}",
            "1 -> 1 : true\n".repeat(crate::genome::MAX_TRANSITIONS + 1)
        );
        assert_eq!(
            parse::<Behaviour>(&many).unwrap_err().to_string(),
            "line 65538: more than 65536 transitions (allowed: 0..=65536)"
        );
        let at_bound = format!(
            "state 1 Stop\n{}",
            "1 -> 1 : true\n".repeat(crate::genome::MAX_TRANSITIONS)
        );
        assert_eq!(
            parse::<Behaviour>(&at_bound).unwrap().transition_count(),
            65536
        );
    }

    #[test]
    fn errors_name_the_line_and_what_was_expected() {
        let cases = [
            ("state 1 Fly(2)", "line 1: unknown marb command `Fly`"),
            (
                "state 1 Move(1)\nstate 1 Stop",
                "line 2: state 1 is already declared on line 1",
            ),
            (
                "state 1 Move(1)\n1 -> 2 : true",
                "line 2: state 2 is not declared",
            ),
            (
                "state 1 Move(1)\n1 -> 1 : h8 > 3",
                "line 2: unknown sensor `h8`",
            ),
            (
                "state 1 Move(1)\n1 -> 1 : h1 > 0",
                "line 2: constant 0 is not allowed",
            ),
            (
                "state 1 Move(1)\n1 -> 1 : h1 > 3 AND true",
                "must be inside parentheses",
            ),
            (
                "state 1 Move(1)\n1 -> 1 : (h1 > 3 AND true",
                "line 2: missing `)`",
            ),
            ("state 0 Move(1)", "line 1: expected a state name (1..=255)"),
            (
                "state 1 Move(300)",
                "line 1: expected a parameter (0..=255), found `300`",
            ),
            ("hello", "line 1: expected `state"),
        ];
        for (text, want) in cases {
            let e = parse::<Behaviour>(text).unwrap_err().to_string();
            assert!(e.contains(want), "{text:?}: got {e:?}, want {want:?}");
        }
    }

    #[test]
    fn nested_and_redundant_parentheses() {
        let c = parse_condition::<Behaviour>("((h1 > 3 AND (true)) OR (h2 = 7))", 1).unwrap();
        assert_eq!(
            print_condition::<Behaviour>(&c),
            "((h1 > 3 AND true) OR h2 = 7)"
        );
        // Very deep nesting parses without recursion.
        let deep = format!("{}true{}", "(".repeat(50_000), ")".repeat(50_000));
        assert!(
            parse_condition::<Behaviour>(&deep, 1)
                .unwrap()
                .eval(&[0; 7])
        );
    }

    #[test]
    fn dot_draws_initial_arrow_and_labels() {
        let d = dot(&parse::<Behaviour>(EXAMPLE).unwrap());
        assert!(d.contains("start -> q1;"));
        assert!(d.contains("q2 [label=\"2\\n(0)\\nTurnLeft 1\"];"));
        assert!(d.contains("q2 -> q1 [label=\"(h1 ≤ 30 OR h2 ≈ 40)\"];"));
    }
}
