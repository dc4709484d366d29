//! The arena's roster: one slot per robot with what it last said (its newest operation and
//! status report, typed and parsed once on arrival) and whether the arena still waits for it.
//! Only the arena node writes it; the recorder reads the reports through the arena's view.

use crate::protocol::convert;
use crate::protocol::convert::Report;
use crate::swarm::contract::Absence;
use crate::swarm::contract::RosterState;
use evoswarm_msgs as msg;

/// What came in from the robots.
pub enum Incoming {
    Op(usize, msg::Operation),
    /// An operation that names no cycle (`link = "standard"`: a cmd_vel twist): it counts for
    /// the cycle in which it arrives.
    Drive(usize, msg::Operation),
    /// Boxed: a status is large beside an operation.
    Status(usize, Box<msg::RobotStatus>),
    Malformed(usize, String),
    /// A genome offer on `/genome_offers` (relayed offers), with its writer.
    Offer(Box<msg::GenomeOffer>, ros2_client::Gid),
    /// One there that did not decode, or that the relay refused: why.
    BadOffer(String),
}

/// One robot, as the arena knows it.
#[derive(Clone, Debug, Default)]
pub struct Slot {
    /// The newest operation.
    pub op: Option<msg::Operation>,
    /// The newest status report (an older one never replaces it).
    pub report: Option<Report>,
    /// Not waited for (silent too long); it keeps still until it answers again.
    pub missing: bool,
    /// The cycle its newest handshake status names (the cycle it continues after: 0 at the
    /// start), and how many peers its genome topic had matched then.
    pub handshake: Option<u64>,
    pub peers: u32,
    /// How many times its process came back from its state file (as it reports).
    pub restarts: u32,
    /// The cycle during which its newest operation arrived.
    pub heard: u64,
    /// Encounter selection: the cycle of its newest offer already passed on to its neighbours.
    pub offer_listed: u64,
}

impl Incoming {
    /// The robot whose topic it came on (`None`: an offer, which came on the shared topic).
    pub fn robot(&self) -> Option<usize> {
        match self {
            Incoming::Op(i, _)
            | Incoming::Drive(i, _)
            | Incoming::Status(i, _)
            | Incoming::Malformed(i, _) => Some(*i),
            Incoming::Offer(..) | Incoming::BadOffer(_) => None,
        }
    }
}

/// Every robot's slot, and the counters of the arena's side of the protocol.
#[derive(Clone, Debug)]
pub struct Roster {
    pub slots: Vec<Slot>,
    /// Malformed messages counted and dropped.
    pub dropped: u64,
    /// Perceptions sent again because no answer had come in time.
    pub resent: u64,
    /// Every interval in which a robot was missing.
    pub absences: Vec<Absence>,
}

impl Roster {
    pub fn new(n: usize) -> Roster {
        Roster {
            slots: vec![Slot::default(); n],
            dropped: 0,
            resent: 0,
            absences: Vec::new(),
        }
    }

    /// The roster of a checkpoint.
    pub fn restore(s: RosterState) -> Roster {
        let slots = s
            .reports
            .into_iter()
            .zip(s.missing)
            .zip(s.offer_listed)
            .map(|((report, missing), offer_listed)| Slot {
                report,
                missing,
                offer_listed,
                ..Slot::default()
            })
            .collect();
        Roster {
            slots,
            dropped: s.dropped,
            resent: s.resent,
            absences: s.absences,
        }
    }

    /// This roster as a checkpoint keeps it.
    pub fn snapshot(&self) -> RosterState {
        RosterState {
            reports: self.slots.iter().map(|s| s.report.clone()).collect(),
            missing: self.slots.iter().map(|s| s.missing).collect(),
            offer_listed: self.slots.iter().map(|s| s.offer_listed).collect(),
            dropped: self.dropped,
            resent: self.resent,
            absences: self.absences.clone(),
        }
    }

    /// Robot `i` stops being waited for from cycle `from` on; said on the log and (unless
    /// quiet) the terminal.
    pub fn mark_missing(&mut self, i: usize, from: u64, why: &str, quiet: bool) {
        self.slots[i].missing = true;
        self.absences.push(Absence {
            robot: i as u32,
            from,
            to: None,
        });
        log::warn!("robot {i} missing: {why}");
        if !quiet {
            eprintln!("arena: robot {i} missing: {why}; it keeps still");
        }
    }

    /// Takes one message that arrived during cycle `t`; a malformed one is counted and dropped.
    pub fn take(&mut self, m: Incoming, t: u64) {
        match m {
            Incoming::Drive(i, op) => {
                self.take(Incoming::Op(i, msg::Operation { cycle: t, ..op }), t)
            }
            Incoming::Op(i, op) => {
                if op.robot as usize != i || op.cycle > t || convert::action(&op).is_none() {
                    self.dropped += 1;
                    log::warn!("dropped a malformed operation on robot {i}'s topic: {op:?}");
                    return;
                }
                let slot = &mut self.slots[i];
                // Lockstep: an answer to this cycle; realtime: one at most a cycle late.
                if slot.missing && op.cycle + 1 >= t {
                    slot.missing = false;
                    if let Some(a) = self
                        .absences
                        .iter_mut()
                        .rev()
                        .find(|a| a.robot == i as u32 && a.to.is_none())
                    {
                        a.to = Some(t.saturating_sub(1).max(a.from));
                    }
                    log::warn!("robot {i} is back at cycle {t}");
                }
                slot.heard = t;
                slot.op = Some(op);
            }
            Incoming::Status(i, s) => {
                let report = if s.robot as usize != i {
                    Err(anyhow::anyhow!("it names robot {}", s.robot))
                } else {
                    convert::report(&s)
                };
                let report = match report {
                    Ok(r) => r,
                    Err(e) => {
                        self.dropped += 1;
                        log::warn!("dropped a malformed status on robot {i}'s topic: {e:#}");
                        return;
                    }
                };
                let slot = &mut self.slots[i];
                slot.restarts = slot.restarts.max(s.restarts);
                if s.handshake {
                    // Ready: it can be reached. Its report stays what the run recorded.
                    slot.handshake = Some(report.cycle);
                    slot.peers = s.peers;
                    return;
                }
                if slot.report.as_ref().is_none_or(|l| l.cycle <= report.cycle) {
                    slot.report = Some(report);
                }
            }
            Incoming::Malformed(i, e) => {
                self.dropped += 1;
                log::warn!("dropped an undecodable message from robot {i}: {e}");
            }
            Incoming::BadOffer(why) => {
                self.dropped += 1;
                log::warn!("dropped {why}");
            }
            Incoming::Offer(m, _) => {
                // Offers are the relay's (`crate::ros::relay`); one here went astray.
                log::warn!(
                    "robot {}'s offer of cycle {} reached the roster",
                    m.robot,
                    m.cycle
                );
            }
        }
    }

    /// Encounter selection: by robot, whether its newest operation says it broadcast an offer
    /// that has not been passed on yet (each offer once, also when a realtime operation is
    /// applied for more than one cycle).
    pub fn take_offered(&mut self) -> Vec<bool> {
        self.slots
            .iter_mut()
            .map(|slot| match &slot.op {
                Some(op) if op.offered && op.cycle > slot.offer_listed => {
                    slot.offer_listed = op.cycle;
                    true
                }
                _ => false,
            })
            .collect()
    }

    /// Robot `i` answered cycle `t`: its operation, and its status when one is due.
    pub fn answered(&self, i: usize, t: u64, status_due: bool) -> bool {
        let s = &self.slots[i];
        s.op.as_ref().is_some_and(|o| o.cycle == t)
            && (!status_due || s.report.as_ref().is_some_and(|r| r.cycle == t))
    }

    /// Every robot that is not missing answered cycle `t`.
    pub fn complete(&self, t: u64, status_due: bool) -> bool {
        (0..self.slots.len()).all(|i| self.slots[i].missing || self.answered(i, t, status_due))
    }

    /// Robot `i` has reported its handshake for continuing after cycle `after` (0: the start).
    pub fn ready(&self, i: usize, after: u64) -> bool {
        self.slots[i].handshake == Some(after)
    }

    /// Every robot is ready to continue after `after` and its genome topics have matched
    /// `needed` peers ([`crate::ros::node::peers_needed`]).
    pub fn all_ready(&self, after: u64, needed: u32) -> bool {
        (0..self.slots.len()).all(|i| self.ready(i, after) && self.slots[i].peers >= needed)
    }

    /// Restarts of robot processes from their state files, over all robots.
    pub fn rejoined(&self) -> u64 {
        self.slots.iter().map(|s| s.restarts as u64).sum()
    }

    /// The ids of the robots missing now.
    pub fn missing(&self) -> Vec<u32> {
        (0..self.slots.len() as u32)
            .filter(|&i| self.slots[i as usize].missing)
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn op(robot: u32, cycle: u64, command: u8) -> Incoming {
        Incoming::Op(
            robot as usize,
            msg::Operation {
                robot,
                cycle,
                command,
                parameter: 4,
                additional: 0,
                offered: false,
            },
        )
    }

    fn status(robot: u32, cycle: u64) -> Incoming {
        Incoming::Status(
            robot as usize,
            Box::new(msg::RobotStatus {
                robot,
                cycle,
                state: -1,
                ..Default::default()
            }),
        )
    }

    #[test]
    fn a_cycle_is_complete_when_every_robot_that_is_not_missing_answered() {
        let mut r = Roster::new(3);
        r.take(op(0, 5, msg::Operation::MOVE), 5);
        r.take(op(1, 5, msg::Operation::STOP), 5);
        assert!(!r.complete(5, false));
        r.mark_missing(2, 3, "silent", true);
        assert!(r.complete(5, false));
        // With a status due, the operation alone is not enough.
        assert!(!r.complete(5, true));
        r.take(status(0, 5), 5);
        r.take(status(1, 5), 5);
        assert!(r.complete(5, true));
        // An answer to this cycle brings a missing robot back.
        r.take(op(2, 5, msg::Operation::MOVE), 5);
        assert!(!r.slots[2].missing);
        assert!(r.missing().is_empty());
        // Its absence is recorded: from cycle 3 to 4, the last it did not answer.
        assert_eq!(
            r.absences,
            vec![Absence {
                robot: 2,
                from: 3,
                to: Some(4)
            }]
        );
    }

    #[test]
    fn malformed_operations_and_statuses_are_counted_and_dropped() {
        let mut r = Roster::new(2);
        r.take(op(0, 3, 77), 3); // unknown command
        r.take(op(0, 9, msg::Operation::MOVE), 3); // a cycle not yet sent
        r.take(
            Incoming::Op(
                1,
                msg::Operation {
                    robot: 0,
                    cycle: 3,
                    command: 0,
                    parameter: 0,
                    additional: 0,
                    offered: false,
                },
            ),
            3,
        ); // robot 0 on robot 1's topic
        let mut bad = msg::RobotStatus {
            robot: 1,
            cycle: 3,
            state: 300,
            ..Default::default()
        };
        r.take(Incoming::Status(1, Box::new(bad.clone())), 3); // state out of range
        bad.state = 2;
        bad.robot = 0;
        r.take(Incoming::Status(1, Box::new(bad.clone())), 3); // wrong topic
        bad.robot = 1;
        bad.behaviour = "state 1 Fly(3)".into();
        r.take(Incoming::Status(1, Box::new(bad.clone())), 3); // an automaton that does not parse
        r.take(Incoming::Malformed(0, "bytes".into()), 3);
        assert_eq!(r.dropped, 7);
        assert!(r.slots.iter().all(|s| s.op.is_none() && s.report.is_none()));
    }

    #[test]
    fn an_older_status_never_replaces_a_newer_one() {
        let mut r = Roster::new(1);
        r.take(status(0, 200), 200);
        r.take(status(0, 100), 200);
        assert_eq!(r.slots[0].report.as_ref().unwrap().cycle, 200);
        let mut hello = status(0, 0);
        if let Incoming::Status(_, s) = &mut hello {
            s.handshake = true;
        }
        r.take(hello, 200);
        assert!(r.ready(0, 0), "a handshake status means ready");
        assert!(r.all_ready(0, 0));
        assert!(
            !r.all_ready(0, 1),
            "its genome topics matched no peer, one is needed (the arena's relay)"
        );
        assert!(
            !r.all_ready(100, 0),
            "ready to continue after cycle 0, not 100"
        );
        assert_eq!(
            r.slots[0].report.as_ref().unwrap().cycle,
            200,
            "a handshake is no report"
        );
    }

    #[test]
    fn an_offer_is_passed_on_once_even_when_its_operation_stays() {
        let mut r = Roster::new(2);
        let offered = |robot: u32, cycle: u64| {
            Incoming::Op(
                robot as usize,
                msg::Operation {
                    robot,
                    cycle,
                    offered: true,
                    ..Default::default()
                },
            )
        };
        r.take(offered(1, 7), 7);
        assert_eq!(r.take_offered(), vec![false, true]);
        // The same operation still in its slot (realtime applies it again): not again.
        assert_eq!(r.take_offered(), vec![false, false]);
        r.take(offered(1, 9), 9);
        assert_eq!(r.take_offered(), vec![false, true]);
    }
}
