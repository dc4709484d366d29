//! Conversions between the model's types (`robot_node`, `arena_sim`) and the messages of
//! `evoswarm_msgs`; an error names what did not convert.

use anyhow::{Result, anyhow};
use evoswarm_msgs as msg;
use robot_node::automaton::CommandSet;
use robot_node::{BehaviourCmd, BehaviourOp, Genome, Status};
use std::sync::Arc;

/// The `Operation.msg` constant of a behavioural command.
fn code(c: BehaviourCmd) -> u8 {
    match c {
        BehaviourCmd::Move => msg::Operation::MOVE,
        BehaviourCmd::TurnLeft => msg::Operation::TURN_LEFT,
        BehaviourCmd::TurnRight => msg::Operation::TURN_RIGHT,
        BehaviourCmd::Stop => msg::Operation::STOP,
        BehaviourCmd::Idle => msg::Operation::IDLE,
    }
}

/// The operation message of robot `robot` for `cycle`; `offered`: it broadcast a genome offer
/// in that cycle.
pub fn operation(robot: u32, cycle: u64, op: &BehaviourOp, offered: bool) -> msg::Operation {
    msg::Operation {
        robot,
        cycle,
        command: code(op.cmd),
        parameter: op.x,
        additional: op.y,
        offered,
    }
}

/// Robot `i`'s perception opening cycle `cycle` (stamped `stamp`, in its body frame) from its
/// world report: what the arena sends, and what an embedded run's tap records.
pub fn perception_msg(
    i: usize,
    cycle: u64,
    stamp: msg::Time,
    r: &arena_sim::Report,
    neighbours: Vec<u32>,
    heard: Vec<u32>,
) -> msg::Perception {
    msg::Perception {
        header: evoswarm_msgs::standard::Header {
            stamp,
            frame_id: crate::protocol::markers::base_link(i),
        },
        cycle,
        ir: r.ir,
        collisions: r.collided as u32,
        gate_passings: r.passed as u32,
        neighbours,
        heard,
    }
}

/// The behavioural operation of a message; `None` for an unknown command.
pub fn behaviour_op(m: &msg::Operation) -> Option<BehaviourOp> {
    let cmd = BehaviourCmd::ALL.iter().find(|c| code(**c) == m.command)?;
    Some(BehaviourOp::new(*cmd, m.parameter, m.additional))
}

/// The arena's action for an operation message; `None` for an unknown command.
pub fn action(m: &msg::Operation) -> Option<arena_sim::Action> {
    behaviour_op(m).map(|op| crate::swarm::contract::action_of(&op))
}

pub fn perception(p: &msg::Perception) -> robot_node::Perception {
    robot_node::Perception {
        ir: p.ir,
        collisions: p.collisions,
        passings: p.gate_passings,
    }
}

pub fn offer_msg(o: &robot_node::GenomeOffer) -> msg::GenomeOffer {
    msg::GenomeOffer {
        robot: o.robot,
        cycle: o.cycle,
        fitness: o.fitness,
        behaviour_gene: o.genome.behaviour_gene.clone(),
        translator_gene: o.genome.translator_gene.clone(),
        translator: robot_node::text::print(&*o.genome.translator),
        behaviour: robot_node::text::print(&*o.genome.behaviour),
    }
}

/// The genome of a message's genes and automata in the text form; an error names the automaton
/// that did not parse.
fn genome(
    behaviour_gene: &[u8],
    translator_gene: &[u8],
    behaviour: &str,
    translator: &str,
) -> Result<Genome> {
    robot_node::genome::check_gene("behaviour", behaviour_gene)?;
    robot_node::genome::check_gene("translator", translator_gene)?;
    let translator: robot_node::Mapt =
        robot_node::text::parse(translator).map_err(|e| anyhow!("translator: {e}"))?;
    let behaviour: robot_node::Marb =
        robot_node::text::parse(behaviour).map_err(|e| anyhow!("behaviour: {e}"))?;
    Ok(Genome {
        behaviour_gene: behaviour_gene.to_vec(),
        translator_gene: translator_gene.to_vec(),
        translator: Arc::new(translator),
        behaviour: Arc::new(behaviour),
    })
}

/// The model's offer from a message; an error names what did not parse.
pub fn offer(m: &msg::GenomeOffer) -> Result<robot_node::GenomeOffer> {
    let genome = genome(
        &m.behaviour_gene,
        &m.translator_gene,
        &m.behaviour,
        &m.translator,
    )
    .map_err(|e| anyhow!("offer of robot {}: {e}", m.robot))?;
    Ok(robot_node::GenomeOffer {
        robot: m.robot,
        cycle: m.cycle,
        fitness: m.fitness,
        genome,
    })
}

/// Why the offer `m` cannot be an honest robot's (issue 13, whatever the security setting): a
/// fitness that is not finite or, with epoch selection, outside what the fitness rules allow
/// ([`robot_node::BrainConfig::fitness_bounds`]); or, given `now` (the cycle of a lockstep robot
/// that hears it), a cycle more than `max(t_repr / 2, 1)` ahead: in lockstep the robots are
/// within one cycle of each other, so an offer for an epoch to come is a forgery. (Older offers
/// are honest re-sends and late deliveries; the inbox forgets them unused. A realtime robot
/// may lag the swarm by any number of cycles after a pause, so it passes `None`.) `None`:
/// plausible.
pub fn implausible(
    m: &msg::GenomeOffer,
    now: Option<u64>,
    b: &robot_node::BrainConfig,
) -> Option<String> {
    let (lo, hi) = b.fitness_bounds();
    let bounded = b.selection == robot_node::Selection::Epochs;
    if !m.fitness.is_finite() || (bounded && !(lo..=hi).contains(&m.fitness)) {
        let allowed = if bounded {
            format!("{lo}..={hi} (brain.fitness, t_fit, t_evap)")
        } else {
            "finite".into()
        };
        return Some(format!(
            "the offer of robot {} for cycle {} claims fitness {} (allowed: {allowed})",
            m.robot, m.cycle, m.fitness
        ));
    }
    let ahead = (b.t_repr / 2).max(1);
    match now {
        Some(now) if m.cycle > now + ahead => Some(format!(
            "the offer of robot {} is for cycle {}, this robot is at cycle {now} (allowed: up to \
             {}: t_repr / 2 ahead)",
            m.robot,
            m.cycle,
            now + ahead
        )),
        _ => None,
    }
}

pub fn status_msg(
    robot: u32,
    cycle: u64,
    fitness_sum: f64,
    s: &Status,
    g: &Genome,
) -> msg::RobotStatus {
    msg::RobotStatus {
        robot,
        cycle,
        fitness: s.fitness,
        fitness_sum,
        books: s.books.to_array(),
        books_sum: s.books_sum.to_array(),
        states: s.states as u32,
        transitions: s.transitions as u32,
        translator_states: s.translator_states as u32,
        state: s.state.map_or(-1, i16::from),
        senses: s.senses,
        behaviour_mutations: s.stats.behaviour_mutations,
        behaviour_changes: s.stats.behaviour_changes,
        translator_mutations: s.stats.translator_mutations,
        translator_changes: s.stats.translator_changes,
        translator_undone: s.stats.translator_undone,
        translator_unstable: s.stats.translator_unstable,
        translator_decodings: s.stats.translator_decodings,
        adoptions: s.stats.adoptions,
        recombinations: s.stats.recombinations,
        memory_restores: s.stats.memory_restores,
        cycles_stood_still: s.stats.cycles_stood_still,
        dropped_messages: 0,
        offers_missed: 0,
        offers_heard: 0,
        restarts: 0,
        handshake: false,
        peers: 0,
        behaviour_gene: g.behaviour_gene.clone(),
        translator_gene: g.translator_gene.clone(),
        behaviour: robot_node::text::print(&*g.behaviour),
        translator: robot_node::text::print(&*g.translator),
        adopted_cycle: s.stats.last_adoption.map_or(0, |a| a.cycle),
        adopted_from: s.stats.last_adoption.map_or(0, |a| a.from),
    }
}

pub use crate::swarm::contract::Report;

/// The report of a status message; an error names the field that is out of range or the
/// automaton that did not parse.
pub fn report(m: &msg::RobotStatus) -> Result<Report> {
    let state = match m.state {
        -1 => None,
        s => Some(
            u8::try_from(s).map_err(|_| anyhow!("state {s} is outside -1..=255 (-1: no state)"))?,
        ),
    };
    let status = Status {
        fitness: m.fitness,
        states: m.states as usize,
        transitions: m.transitions as usize,
        translator_states: m.translator_states as usize,
        behaviour_gene_len: m.behaviour_gene.len(),
        translator_gene_len: m.translator_gene.len(),
        state,
        senses: m.senses,
        stats: robot_node::BrainStats {
            behaviour_mutations: m.behaviour_mutations,
            behaviour_changes: m.behaviour_changes,
            translator_mutations: m.translator_mutations,
            translator_changes: m.translator_changes,
            translator_undone: m.translator_undone,
            translator_unstable: m.translator_unstable,
            translator_decodings: m.translator_decodings,
            adoptions: m.adoptions,
            recombinations: m.recombinations,
            memory_restores: m.memory_restores,
            cycles_stood_still: m.cycles_stood_still,
            last_adoption: (m.adopted_cycle > 0).then_some(robot_node::Adoption {
                cycle: m.adopted_cycle,
                from: m.adopted_from,
            }),
        },
        books: robot_node::fitness::Books::from_array(m.books),
        books_sum: robot_node::fitness::Books::from_array(m.books_sum),
    };
    let genome = genome(
        &m.behaviour_gene,
        &m.translator_gene,
        &m.behaviour,
        &m.translator,
    )?;
    Ok(Report {
        cycle: m.cycle,
        status,
        fitness_sum: m.fitness_sum,
        genome,
        offers_missed: m.offers_missed,
        offers_heard: m.offers_heard,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn offer_of(genome: Genome) -> msg::GenomeOffer {
        offer_msg(&robot_node::GenomeOffer {
            robot: 4,
            cycle: 100,
            fitness: 2.5,
            genome,
        })
    }

    /// Issue 13: the forged offers of the outsider's attack (fitness 10⁹, epochs to come) are
    /// refused by name; honest ones at the bounds are not.
    #[test]
    fn implausible_offers_are_named_and_honest_ones_pass() {
        let epochs = robot_node::BrainConfig {
            t_repr: 100,
            ..robot_node::BrainConfig::default()
        };
        let encounters = robot_node::BrainConfig {
            selection: robot_node::Selection::Encounters,
            ..epochs.clone()
        };
        let m = |cycle: u64, fitness: f64| msg::GenomeOffer {
            robot: 3,
            cycle,
            fitness,
            ..msg::GenomeOffer::default()
        };
        let now = Some(500);
        for f in [-1812.0, -3.5, 0.0, 110.0, 120.0] {
            assert_eq!(implausible(&m(500, f), now, &epochs), None, "{f}");
        }
        let why = implausible(&m(500, 1e9), now, &epochs).unwrap();
        assert!(
            why.contains("fitness 1000000000 (allowed: -1812..=120"),
            "{why}"
        );
        assert!(implausible(&m(500, 120.001), now, &epochs).is_some());
        assert!(implausible(&m(500, -1812.5), None, &epochs).is_some());
        // Encounters: a heard offer may have escaped a halving, so only a finite fitness is asked.
        assert_eq!(implausible(&m(500, 1e9), now, &encounters), None);
        for f in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            assert!(implausible(&m(500, f), now, &encounters).is_some(), "{f}");
            assert!(implausible(&m(500, f), now, &epochs).is_some(), "{f}");
        }
        // Cycles (lockstep): up to half a period ahead, so the next epoch's offer is refused;
        // old ones pass (they are forgotten unused); realtime robots do not ask.
        assert_eq!(implausible(&m(550, 1.0), now, &epochs), None);
        assert_eq!(implausible(&m(3, 1.0), now, &epochs), None);
        let why = implausible(&m(600, 1.0), now, &epochs).unwrap();
        assert!(
            why.contains("for cycle 600, this robot is at cycle 500 (allowed: up to 550"),
            "{why}"
        );
        assert_eq!(implausible(&m(600, 1.0), None, &epochs), None);
    }

    #[test]
    fn an_offer_goes_through_its_message_unchanged() {
        let g = Genome::paper_start(robot_node::Mode::Flexible, robot_node::Universal::Triples);
        let o = offer(&offer_of(g.clone())).unwrap();
        assert_eq!((o.robot, o.cycle, o.fitness, o.genome), (4, 100, 2.5, g));
    }

    #[test]
    fn an_offer_past_a_bound_is_refused_naming_the_robot_and_the_gene() {
        // Issue 12: a gene from the network is input from outside; its size is bounded.
        let mut m = offer_of(Genome::paper_start(
            robot_node::Mode::Flexible,
            robot_node::Universal::Triples,
        ));
        m.behaviour_gene = vec![1; robot_node::genome::MAX_GENE_LEN + 1];
        assert_eq!(
            format!("{:#}", offer(&m).unwrap_err()),
            "offer of robot 4: the behaviour gene has 65537 bytes (allowed: 0..=65536)"
        );
        let mut m = offer_of(Genome::paper_start(
            robot_node::Mode::Flexible,
            robot_node::Universal::Triples,
        ));
        m.translator = " ".repeat(robot_node::text::MAX_TEXT_LEN + 1);
        assert!(
            format!("{:#}", offer(&m).unwrap_err())
                .starts_with("offer of robot 4: translator: the text has 4194305 bytes"),
        );
    }
}
