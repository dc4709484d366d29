//! Conversions between the model's types (`robot_node`, `arena_sim`) and the messages of
//! `evoswarm_msgs`; an error names what did not convert.

use crate::ros::msg;
use anyhow::{Result, anyhow};
use robot_node::automaton::CommandSet;
use robot_node::{BehaviourCmd, BehaviourOp, Status};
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

pub fn operation(robot: u32, cycle: u64, op: &BehaviourOp) -> msg::Operation {
    msg::Operation {
        robot,
        cycle,
        command: code(op.cmd),
        parameter: op.x,
        additional: op.y,
    }
}

/// The behavioural operation of a message; `None` for an unknown command.
pub fn behaviour_op(m: &msg::Operation) -> Option<BehaviourOp> {
    let cmd = BehaviourCmd::ALL.iter().find(|c| code(**c) == m.command)?;
    Some(BehaviourOp::new(*cmd, m.parameter, m.additional))
}

/// The arena's action for an operation message; `None` for an unknown command.
pub fn action(m: &msg::Operation) -> Option<arena_sim::Action> {
    behaviour_op(m).map(|op| crate::swarm::action_of(&op))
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
        epoch: o.epoch,
        fitness: o.fitness,
        behaviour_gene: o.behaviour_gene.clone(),
        translator_gene: o.translator_gene.clone(),
        translator: robot_node::text::print(&*o.translator),
        behaviour: robot_node::text::print(&*o.behaviour),
    }
}

/// The model's offer from a message; an error names what did not parse.
pub fn offer(m: &msg::GenomeOffer) -> Result<robot_node::GenomeOffer> {
    let translator: robot_node::Mapt = robot_node::text::parse(&m.translator)
        .map_err(|e| anyhow!("offer of robot {}: translator: {e}", m.robot))?;
    let behaviour: robot_node::Marb = robot_node::text::parse(&m.behaviour)
        .map_err(|e| anyhow!("offer of robot {}: behaviour: {e}", m.robot))?;
    Ok(robot_node::GenomeOffer {
        robot: m.robot,
        epoch: m.epoch,
        fitness: m.fitness,
        behaviour_gene: m.behaviour_gene.clone(),
        translator_gene: m.translator_gene.clone(),
        translator: Arc::new(translator),
        behaviour: Arc::new(behaviour),
    })
}

pub fn status_msg(
    robot: u32,
    cycle: u64,
    fitness_sum: f64,
    s: &Status,
    g: &crate::swarm::GenomeText,
) -> msg::RobotStatus {
    msg::RobotStatus {
        robot,
        cycle,
        fitness: s.fitness,
        fitness_sum,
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
        dropped_messages: 0,
        behaviour_gene: g.behaviour_gene.clone(),
        translator_gene: g.translator_gene.clone(),
        behaviour: g.behaviour.clone(),
        translator: g.translator.clone(),
    }
}

/// The model's status from a message; `None` when a field is out of range.
pub fn status(m: &msg::RobotStatus) -> Option<Status> {
    Some(Status {
        fitness: m.fitness,
        states: m.states as usize,
        transitions: m.transitions as usize,
        translator_states: m.translator_states as usize,
        behaviour_gene_len: m.behaviour_gene.len(),
        translator_gene_len: m.translator_gene.len(),
        state: match m.state {
            -1 => None,
            s => Some(u8::try_from(s).ok()?),
        },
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
        },
    })
}

pub fn genome(m: &msg::RobotStatus) -> crate::swarm::GenomeText {
    crate::swarm::GenomeText {
        behaviour_gene: m.behaviour_gene.clone(),
        translator_gene: m.translator_gene.clone(),
        behaviour: m.behaviour.clone(),
        translator: m.translator.clone(),
    }
}
