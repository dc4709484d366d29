//! The arena's relay of genome offers (`distributed.offers = "relayed"`; docs/PROTOCOL.md,
//! "Genome offers"): the arena simulates the field, so it knows each robot's communication
//! range, and it passes every offer heard on `/genome_offers` on to the robots in its sender's
//! range, each on its own `offers` topic. A robot then receives the k offers it selects among
//! per epoch instead of all N − 1, and its DDS participant matches the arena's endpoints only,
//! not every other robot's. The relay chooses nobody's parent: it forwards what a robot would
//! hear, and the robot selects onboard as with shared offers.
//!
//! The relay has no endpoints of its own; it decides who gets which offer, and the arena sends.
//! Its deliveries, in the cycle order of `crate::ros::arena`:
//!
//! ```text
//! epoch t:       perceptions t sent      → deliver(sender j → the robots that list j among
//!                                          their k nearest, offers of cycle t)
//! encounters t:  operations t in, listen → deliver(sender j → the robots that hear j in t+1,
//!                                          j's offer of the cycle it said it offered)
//! any time:      offer (j, c) arrives    → passed on to j's listeners if c is the cycle they
//!                                          take, once per delivery
//! ```
//!
//! An offer can arrive before the delivery that wants it (an encounter's hearers are known only
//! once every operation is in): the newest offer of each sender is kept and passed on when the
//! delivery is made.

use crate::ros::security::Binding;
use evoswarm_msgs as msg;

/// Who hears whom now, and the newest offer of each robot.
pub struct Relay {
    /// Per sender `j`: the robots that hear `j` now.
    listeners: Vec<Vec<u32>>,
    /// Per sender `j`: the cycle of `j`'s offer its listeners take (`None`: any; the standard
    /// link's encounters, where the arena does not know who offered when).
    wanted: Vec<Option<u64>>,
    /// Per sender `j`: the cycle of the offer already passed on to the current listeners.
    passed: Vec<Option<u64>>,
    /// Per sender `j`: the newest offer heard from it.
    newest: Vec<Option<msg::GenomeOffer>>,
    /// What makes an offer plausible (`crate::protocol::convert::implausible`).
    brain: robot_node::BrainConfig,
    /// In a secure swarm, robot `j`'s offers come from robot `j`'s certificate only.
    binding: Binding,
}

impl Relay {
    pub fn new(robots: usize, brain: &robot_node::BrainConfig, binding: Binding) -> Relay {
        Relay {
            listeners: vec![Vec::new(); robots],
            wanted: vec![None; robots],
            passed: vec![None; robots],
            newest: vec![None; robots],
            brain: brain.clone(),
            binding,
        }
    }

    /// A new delivery: robot `i` hears the robots of the `i`-th item of `hears`, sender `j`'s
    /// offer of cycle `wanted(j)`. Offers already here that are wanted go out now, through
    /// `send(listener, offer)`.
    pub fn deliver<'h>(
        &mut self,
        hears: impl IntoIterator<Item = &'h [u32]>,
        wanted: impl Fn(usize) -> Option<u64>,
        mut send: impl FnMut(u32, &msg::GenomeOffer),
    ) {
        for l in &mut self.listeners {
            l.clear();
        }
        for (i, heard) in hears.into_iter().enumerate() {
            for &j in heard {
                if let Some(l) = self.listeners.get_mut(j as usize) {
                    l.push(i as u32);
                }
            }
        }
        for j in 0..self.listeners.len() {
            self.wanted[j] = wanted(j);
            self.passed[j] = None;
            if let (Some(c), Some(m)) = (self.wanted[j], &self.newest[j])
                && m.cycle == c
            {
                pass_on(&self.listeners[j], m, &mut send);
                self.passed[j] = Some(c);
            }
        }
    }

    /// An offer that came on `/genome_offers` from writer `gid`, while the arena is in cycle
    /// `now` (lockstep; `None`: realtime): passed on through `send` to its sender's listeners
    /// if it is the one they take and has not gone to them yet; kept as its sender's newest.
    /// A forged, foreign or implausible offer is refused: `Err` says why, for the caller to
    /// count and log.
    pub fn take(
        &mut self,
        m: msg::GenomeOffer,
        gid: &ros2_client::Gid,
        now: Option<u64>,
        mut send: impl FnMut(u32, &msg::GenomeOffer),
    ) -> Result<(), String> {
        let j = m.robot as usize;
        if j >= self.listeners.len() {
            return Err(format!(
                "an offer of robot {j} (allowed: 0..={} in this swarm)",
                self.listeners.len() - 1
            ));
        }
        if !self.binding.speaks_for(gid, m.robot) {
            return Err(format!(
                "an offer in robot {j}'s name from a writer without its certificate"
            ));
        }
        if let Some(why) = crate::protocol::convert::implausible(&m, now, &self.brain) {
            return Err(format!("an implausible offer: {why}"));
        }
        let wanted = self.wanted[j].is_none_or(|c| c == m.cycle);
        if wanted && self.passed[j] != Some(m.cycle) {
            pass_on(&self.listeners[j], &m, &mut send);
            self.passed[j] = Some(m.cycle);
        }
        if self.newest[j].as_ref().is_none_or(|o| o.cycle <= m.cycle) {
            self.newest[j] = Some(m);
        }
        Ok(())
    }
}

/// Sends offer `m` to each of `listeners`.
fn pass_on(listeners: &[u32], m: &msg::GenomeOffer, send: &mut impl FnMut(u32, &msg::GenomeOffer)) {
    for &i in listeners {
        send(i, m);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn offer(robot: u32, cycle: u64) -> msg::GenomeOffer {
        msg::GenomeOffer {
            robot,
            cycle,
            ..msg::GenomeOffer::default()
        }
    }

    fn gid() -> ros2_client::Gid {
        ros2_client::Gid::from([0u8; 16])
    }

    /// Who got what, as (listener, sender, cycle).
    type Sent = Vec<(u32, u32, u64)>;

    fn relay(n: usize) -> Relay {
        Relay::new(n, &robot_node::BrainConfig::default(), Binding::default())
    }

    #[test]
    fn an_epoch_offer_goes_to_the_robots_that_list_its_sender_once() {
        let mut r = relay(4);
        let mut sent: Sent = Vec::new();
        // Robot 0 hears 1 and 2, robot 3 hears 1; robot 1 and 2 hear nobody.
        let hears = [vec![1, 2], vec![], vec![], vec![1]];
        r.deliver(
            hears.iter().map(Vec::as_slice),
            |_| Some(400),
            |i, m| sent.push((i, m.robot, m.cycle)),
        );
        assert!(sent.is_empty(), "nothing has come yet");
        let mut send = |i: u32, m: &msg::GenomeOffer| sent.push((i, m.robot, m.cycle));
        let offers = [(1, 400), (1, 400), (2, 399), (3, 400), (2, 400)]; // a repeat, not the
        // epoch's, nobody hears 3
        for (robot, cycle) in offers {
            assert_eq!(
                r.take(offer(robot, cycle), &gid(), Some(400), &mut send),
                Ok(())
            );
        }
        assert_eq!(sent, vec![(0, 1, 400), (3, 1, 400), (0, 2, 400)]);
        assert_eq!(sent.len(), 3, "each offer once to each listener");
    }

    #[test]
    fn an_offer_that_came_before_its_delivery_goes_out_with_it() {
        let mut r = relay(3);
        let mut sent: Sent = Vec::new();
        for (robot, cycle) in [(2, 7), (1, 6)] {
            let send = |i, m: &msg::GenomeOffer| sent.push((i, m.robot, m.cycle));
            assert_eq!(r.take(offer(robot, cycle), &gid(), Some(7), send), Ok(()));
        }
        assert!(sent.is_empty(), "no listeners yet");
        // Encounters: robot 0 hears 1 and 2 in cycle 8, the offers they made in cycle 7.
        let hears = [vec![1, 2], vec![], vec![]];
        let send = |i, m: &msg::GenomeOffer| sent.push((i, m.robot, m.cycle));
        r.deliver(hears.iter().map(Vec::as_slice), |_| Some(7), send);
        assert_eq!(
            sent,
            vec![(0, 2, 7)],
            "robot 1's newest offer is of cycle 6"
        );
        // A later delivery forgets the earlier listeners.
        let nobody: [&[u32]; 3] = [&[], &[], &[]];
        r.deliver(nobody, |_| Some(8), |_, _| panic!("nobody hears"));
        let late = r.take(offer(1, 8), &gid(), Some(8), |_, _| {
            panic!("nobody hears 1")
        });
        assert_eq!(late, Ok(()));
    }

    #[test]
    fn offers_of_robots_outside_the_swarm_and_implausible_ones_are_dropped() {
        let mut r = relay(2);
        let hears: [&[u32]; 2] = [&[1], &[0]];
        r.deliver(hears, |_| None, |_, _| {});
        let mut n = 0;
        let mut refused = 0;
        let outside = r.take(offer(5, 1), &gid(), Some(1), |_, _| n += 1);
        refused += outside.is_err() as u32;
        let mut future = offer(1, 10_000);
        refused += r
            .take(future.clone(), &gid(), Some(1), |_, _| n += 1)
            .is_err() as u32;
        future.cycle = 1;
        future.fitness = f64::NAN;
        refused += r.take(future, &gid(), Some(1), |_, _| n += 1).is_err() as u32;
        assert_eq!((n, refused), (0, 3));
        assert!(outside.unwrap_err().contains("allowed: 0..=1"));
        // With `None` (any cycle) each new offer goes out, a repeat does not.
        for cycle in [2, 2, 3] {
            assert_eq!(r.take(offer(1, cycle), &gid(), None, |_, _| n += 1), Ok(()));
        }
        assert_eq!(n, 2);
    }
}
