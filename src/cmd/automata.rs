//! `evoswarm encode | decode | trace | draw`: tools on automata in the text form.

use crate::util::io::Limit;
use crate::util::io::format_gene;
use crate::util::io::parse_gene;
use crate::util::io::parse_sensor_rows;
use crate::util::io::read_input;
use anyhow::{Context, Result};
use clap::ValueEnum;
use robot_node::text::{self, print_op};
use robot_node::translate::decode;
use robot_node::{Automaton, Behaviour, Mapt, Space, Translation, Universal};
use std::path::{Path, PathBuf};

/// Which automaton space a file holds.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum Kind {
    /// A behaviour automaton (sensors h1..h7).
    Marb,
    /// A translator automaton (sensors h99..h103).
    Mapt,
}

impl Kind {
    /// The kind given, or the one the file name suggests (`.mapt` files are translators).
    pub fn resolve(kind: Option<Kind>, path: &Path) -> Kind {
        kind.unwrap_or_else(|| match path.extension().and_then(|e| e.to_str()) {
            Some("mapt") => Kind::Mapt,
            _ => Kind::Marb,
        })
    }
}

/// Parses an automaton file, naming the file in errors.
pub fn load<S: Space>(path: &Path) -> Result<Automaton<S>> {
    let text = read_input(path, Limit::AUTOMATON)?;
    text::parse::<S>(&text)
        .with_context(|| format!("{} is not a valid {} file", path.display(), S::KIND))
}

pub fn encode_cmd(file: &Path, kind: Option<Kind>, u: Universal) -> Result<()> {
    let gene = match Kind::resolve(kind, file) {
        Kind::Marb => u.encode(&load::<Behaviour>(file)?),
        Kind::Mapt => u.encode(&load::<Translation>(file)?),
    };
    // A gene no robot would carry is refused, not printed (it could not be used anywhere).
    robot_node::genome::check_gene("encoded", &gene)
        .with_context(|| format!("{} is too large for a robot", file.display()))?;
    println!("{}", format_gene(&gene));
    Ok(())
}

pub fn decode_cmd(
    gene: &Path,
    kind: Kind,
    translator: Option<&PathBuf>,
    u: Universal,
) -> Result<()> {
    let g = parse_gene(&read_input(gene, Limit::GENE)?, &gene.display().to_string())?;
    robot_node::genome::check_gene("given", &g).with_context(|| gene.display().to_string())?;
    let t: Mapt = match translator {
        Some(p) => load::<Translation>(p)?,
        None => u.translator().clone(),
    };
    let out = match kind {
        Kind::Marb => text::print(&decode::<Behaviour>(&g, &t)),
        Kind::Mapt => text::print(&decode::<Translation>(&g, &t)),
    };
    if out.is_empty() {
        // Said, not left blank: the empty automaton is a result (a comment, so the output
        // still parses as the text form).
        println!(
            "# the empty automaton: no states ({} gene bytes); a robot with it outputs Stop",
            g.len()
        );
    }
    print!("{out}");
    Ok(())
}

/// Runs a MARB on rows of sensor values: for each row, the transition out of the current state
/// (the first true one, else the initial state) and the operation of the state entered.
pub fn trace_lines(a: &Automaton<Behaviour>, rows: &[[u8; 7]]) -> Vec<String> {
    let mut q = None;
    rows.iter()
        .map(|row| {
            q = a.next(q, row);
            match q {
                Some(s) => format!("{s} {}", print_op(&a.op(s).expect("state exists"))),
                None => "- Stop".to_string(),
            }
        })
        .collect()
}

pub fn trace_cmd(file: &Path, sensors: &Path) -> Result<()> {
    let a = load::<Behaviour>(file)?;
    let rows = parse_sensor_rows(
        &read_input(sensors, Limit::SENSORS)?,
        &sensors.display().to_string(),
    )?;
    for line in trace_lines(&a, &rows) {
        println!("{line}");
    }
    Ok(())
}

/// DOT of an automaton file, optionally only its reachable part.
fn dot_of<S: Space>(file: &Path, reachable: bool) -> Result<String> {
    let a = load::<S>(file)?;
    Ok(text::dot(&if reachable { a.reachable() } else { a }))
}

pub fn draw_cmd(
    file: &Path,
    kind: Option<Kind>,
    svg: Option<&PathBuf>,
    reachable: bool,
) -> Result<()> {
    let dot = match Kind::resolve(kind, file) {
        Kind::Marb => dot_of::<Behaviour>(file, reachable)?,
        Kind::Mapt => dot_of::<Translation>(file, reachable)?,
    };
    print!("{dot}");
    let target = svg.cloned().unwrap_or_else(|| file.with_extension("svg"));
    if file.as_os_str() != "-" || svg.is_some() {
        if crate::util::draw::render_svg(&dot, &target)? {
            eprintln!("wrote {}", target.display());
        } else {
            eprintln!("Graphviz (`dot`) is not installed: no SVG written");
        }
    }
    Ok(())
}

/// `evoswarm encode`.
#[derive(clap::Args)]
pub struct EncodeArgs {
    /// Automaton in the text form (`-` for standard input).
    pub file: PathBuf,
    /// Automaton kind (default: mapt for *.mapt files, else marb).
    #[arg(long, value_enum)]
    pub kind: Option<Kind>,
    /// Which universal translator u: triples or blocks (brain.universal).
    #[arg(long, default_value_t = robot_node::Universal::default())]
    pub universal: robot_node::Universal,
}

impl EncodeArgs {
    pub fn run(self) -> Result<()> {
        encode_cmd(&self.file, self.kind, self.universal)
    }
}

/// `evoswarm decode`.
#[derive(clap::Args)]
pub struct DecodeArgs {
    /// File of decimal bytes separated by spaces, commas or newlines (`-` for standard input).
    pub gene: PathBuf,
    /// What to decode into.
    #[arg(long, value_enum, default_value = "marb")]
    pub kind: Kind,
    /// Translator (MAPT text form) to decode with (default: the universal translator u).
    #[arg(long)]
    pub translator: Option<PathBuf>,
    /// Which universal translator u without --translator: triples or blocks.
    #[arg(long, default_value_t = robot_node::Universal::default(), conflicts_with = "translator")]
    pub universal: robot_node::Universal,
}

impl DecodeArgs {
    pub fn run(self) -> Result<()> {
        decode_cmd(
            &self.gene,
            self.kind,
            self.translator.as_ref(),
            self.universal,
        )
    }
}

/// `evoswarm trace`.
#[derive(clap::Args)]
pub struct TraceArgs {
    /// Behaviour automaton (MARB text form).
    pub file: PathBuf,
    /// CSV with rows of 7 sensor values (h1..h7, each 0..=255).
    #[arg(long)]
    pub sensors: PathBuf,
}

impl TraceArgs {
    pub fn run(self) -> Result<()> {
        trace_cmd(&self.file, &self.sensors)
    }
}

/// `evoswarm draw`.
#[derive(clap::Args)]
pub struct DrawArgs {
    pub file: PathBuf,
    #[arg(long, value_enum)]
    pub kind: Option<Kind>,
    /// SVG output path (default: FILE with extension .svg).
    #[arg(long)]
    pub svg: Option<PathBuf>,
    /// Only the states reachable from the initial state (the part that can ever run).
    #[arg(long)]
    pub reachable: bool,
}

impl DrawArgs {
    pub fn run(self) -> Result<()> {
        draw_cmd(&self.file, self.kind, self.svg.as_ref(), self.reachable)
    }
}

/// `evoswarm universal`.
#[derive(clap::Args)]
pub struct UniversalArgs {
    /// Print g0 instead of u.
    #[arg(long)]
    pub gene: bool,
    /// Which one: triples or blocks (brain.universal).
    #[arg(long, default_value_t = robot_node::Universal::default())]
    pub name: robot_node::Universal,
}

impl UniversalArgs {
    pub fn run(self) -> Result<()> {
        if self.gene {
            println!("{}", format_gene(self.name.initial_gene()));
        } else {
            print!("{}", text::print(self.name.translator()));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn trace_takes_first_true_transition_or_initial() {
        let a = text::parse::<Behaviour>(
            "state 1 Move(1)\nstate 2 TurnLeft(1)\n1 -> 2 : h1 > 30\n2 -> 2 : h1 > 30\n",
        )
        .unwrap();
        let rows = [
            [0; 7],
            [31, 0, 0, 0, 0, 0, 0],
            [40, 0, 0, 0, 0, 0, 0],
            [3, 0, 0, 0, 0, 0, 0],
        ];
        assert_eq!(
            trace_lines(&a, &rows),
            vec!["1 Move(1)", "2 TurnLeft(1)", "2 TurnLeft(1)", "1 Move(1)"]
        );
        assert_eq!(trace_lines(&Automaton::new(), &rows[..1]), vec!["- Stop"]);
    }
}
