//! Selection among genomes (step 6 of the cycle in `crate::brain`): the [`GenomeOffer`]s robots
//! trade, how a robot ranks its own genome against them, which offer it takes ([`best`]), the
//! runner-up a recombination pairs it with ([`runner_up`]), and what encounter selection keeps
//! of the offers it hears ([`hear`]). The brain applies the outcome to itself
//! (`Brain::select`, `Brain::reproduce`, with the memory genome and recombination).
//!
//! The ranking: the higher fitness first; at equal fitness the own genome, then the lower robot
//! id; a NaN fitness never wins (docs/MODEL.md, D12).

use crate::genome::Genome;
use serde::{Deserialize, Serialize};

/// A robot's genome as it offers it to its neighbours at a reproduction epoch.
///
/// The whole [`Genome`] travels, automata included: in the flexible GPM the translator is state,
/// and the child clones the parent's.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GenomeOffer {
    pub robot: u32,
    /// The sender's own cycle in which it made the offer (its reproduction cycle). With
    /// epoch selection every robot offers at the same cycles, so the cycle names the epoch.
    pub cycle: u64,
    pub fitness: f64,
    pub genome: Genome,
}

/// An adoption: in reproduction cycle `cycle` this robot took robot `from`'s genome.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Adoption {
    pub cycle: u64,
    pub from: u32,
}

/// Selection's order between two candidates (fitness, robot id; `None` for the own genome):
/// whether `a` ranks above `b`. The higher fitness first; at equal fitness the own genome, then
/// the lower robot id. (NaN fitness is left out by the callers.)
pub fn ranks_above(a: (f64, Option<u32>), b: (f64, Option<u32>)) -> bool {
    a.0 > b.0 || (a.0 == b.0 && matches!((a.1, b.1), (Some(x), Some(y)) if x < y))
}

/// The offer robot `me` adopts, or `None` to keep its own genome (of fitness `own`): the first
/// offer that ranks above everything before it, the robot's own genome first; its own offers
/// and NaN fitness are left out.
pub fn best<'a>(
    me: u32,
    own: f64,
    offers: impl IntoIterator<Item = &'a GenomeOffer>,
) -> Option<&'a GenomeOffer> {
    let mut best: Option<&GenomeOffer> = None;
    let mut best_fit = if own.is_nan() { f64::NEG_INFINITY } else { own };
    for o in offers {
        if o.robot == me || o.fitness.is_nan() {
            continue;
        }
        if ranks_above(
            (o.fitness, Some(o.robot)),
            (best_fit, best.map(|b| b.robot)),
        ) {
            best_fit = o.fitness;
            best = Some(o);
        }
    }
    best
}

/// The best candidate other than the one selection chose (`parent`, `None`: the own genome
/// `own` with its fitness): the second parent of a recombination. Ties go to the own genome,
/// then to the lower robot id, as in selection.
pub fn runner_up<'a>(
    me: u32,
    parent: Option<u32>,
    own: (&'a Genome, f64),
    offers: &[&'a GenomeOffer],
) -> Option<&'a Genome> {
    let mut second: Option<(&Genome, f64, Option<u32>)> = parent
        .is_some()
        .then_some((own.0, own.1, None))
        .filter(|(_, f, _)| !f.is_nan());
    for o in offers {
        if Some(o.robot) == parent || o.robot == me || o.fitness.is_nan() {
            continue;
        }
        if second.is_none_or(|(_, f, id)| ranks_above((o.fitness, Some(o.robot)), (f, id))) {
            second = Some((&o.genome, o.fitness, Some(o.robot)));
        }
    }
    second.map(|(g, _, _)| g)
}

/// Encounter selection: keeps `offer` (heard by robot `me` from a robot in range) in `heard`
/// until the next reproduction; a newer offer of the same sender replaces an older one, in the
/// order first heard.
pub fn hear(heard: &mut Vec<GenomeOffer>, me: u32, offer: &GenomeOffer) {
    if offer.robot == me {
        return;
    }
    match heard.iter_mut().find(|o| o.robot == offer.robot) {
        Some(o) if offer.cycle >= o.cycle => *o = offer.clone(),
        Some(_) => {}
        None => heard.push(offer.clone()),
    }
}
