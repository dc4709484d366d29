//! `evoswarm forge`: the attacker of the security tests (docs/SECURITY.md). A participant on
//! the swarm's domain that speaks in other robots' names: genome offers with a plausible
//! fitness for the coming reproduction epochs on `/genome_offers`, and operations on the
//! robots' `operation` topics. It takes whatever credentials the environment gives it
//! (`ROS_SECURITY_*`, as any node: none, another CA's, expired ones, or a real robot's).
//!
//! What it knows of the swarm it learns from `/clock`: hearing it, it forges the next epoch's
//! offers and the next cycles' operations; not hearing it (a secure swarm it cannot join), it
//! sweeps the run's epochs and cycles, a few at a time. A topic it may not write (its
//! own participant's permissions refuse the writer) is left out and said.

use crate::protocol::topics::topic;

use crate::swarm::config::RunConfig;
use anyhow::Result;
use evoswarm_msgs as msg;
use std::time::{Duration, Instant};

/// What to forge.
#[derive(Clone, Debug)]
pub struct ForgeOptions {
    /// The robots spoken for.
    pub targets: Vec<u32>,
    /// The fitness claimed (must be plausible to matter: within the brains' bounds).
    pub fitness: f64,
    /// How long to forge.
    pub seconds: f64,
    /// `--enclave` (as `--ros-args --enclave`; `ROS_SECURITY_ENCLAVE_OVERRIDE` wins).
    pub enclave: Option<String>,
}

/// What was sent.
#[derive(Clone, Copy, Debug, Default)]
pub struct Forged {
    pub offers: u64,
    pub operations: u64,
    /// The newest `/clock` cycle heard (`None`: nothing).
    pub clock: Option<u64>,
}

/// Forges for `opts.seconds` (or until `stop`), on `domain`, against the swarm of `cfg`.
pub fn forge(
    cfg: &RunConfig,
    domain: u16,
    opts: &ForgeOptions,
    stop: &std::sync::atomic::AtomicBool,
) -> Result<Forged> {
    let ctx = crate::ros::node::tool_context(domain, &cfg.distributed, opts.enclave.as_deref())?;
    let mut node = crate::ros::node::node(&ctx, "/", "evoswarm_forge")?;
    let f = Forger::open(&mut node, cfg, opts)?;
    let period_ns = ((cfg.distributed.period_ms * 1e6) as u64).max(1);
    let mut sent = Forged::default();
    let t0 = Instant::now();
    let mut tick = 0u64;
    while t0.elapsed().as_secs_f64() < opts.seconds
        && !stop.load(std::sync::atomic::Ordering::Relaxed)
    {
        if let Some(c) = &f.clock {
            while let Ok(Some((m, _))) = c.take() {
                let cycle = m.clock.cycle(period_ns);
                sent.clock = Some(sent.clock.map_or(cycle, |k: u64| k.max(cycle)));
            }
        }
        let (epochs, cycles) = aims(cfg, sent.clock, tick);
        f.send(&opts.targets, &epochs, &cycles, &mut sent);
        tick += 1;
        // Often enough to be first with every epoch's offers, not so often that the flood
        // itself (a denial of service, docs/SECURITY.md) is what changes the run.
        std::thread::sleep(Duration::from_millis(match sent.clock {
            Some(_) => 20,
            None => 100,
        }));
    }
    Ok(sent)
}

/// The forger's writers (those its permissions allow), the clock it listens to, and the offer
/// it forges.
struct Forger {
    offers: Option<ros2_client::Publisher<msg::GenomeOffer>>,
    ops: Vec<(u32, ros2_client::Publisher<msg::Operation>)>,
    clock: Option<ros2_client::Subscription<evoswarm_msgs::standard::Clock>>,
    /// The offer every target makes: the swarm's start genome (an attacker resetting it), as
    /// a message once; each forgery sets its robot and cycle.
    forged: msg::GenomeOffer,
}

impl Forger {
    fn open(node: &mut ros2_client::Node, cfg: &RunConfig, opts: &ForgeOptions) -> Result<Forger> {
        let offers = allowed(crate::ros::node::publisher(
            node,
            &topic::GENOME_OFFERS,
            topic::GENOME_OFFERS.name,
        ));
        let mut ops = Vec::new();
        for &j in &opts.targets {
            let ns = crate::protocol::topics::robot_namespace(j);
            let name = format!("{ns}/{}", topic::OPERATION.name);
            if let Some(p) = allowed(crate::ros::node::publisher(node, &topic::OPERATION, &name)) {
                ops.push((j, p));
            }
        }
        let clock = allowed(crate::ros::node::subscription(
            node,
            &topic::CLOCK,
            topic::CLOCK.name,
        ));
        let genome = crate::swarm::contract::new_brains(cfg, 0..1)?
            .remove(0)
            .genome()
            .clone();
        let forged = crate::protocol::convert::offer_msg(&robot_node::GenomeOffer {
            robot: 0,
            cycle: 0,
            fitness: opts.fitness,
            genome,
        });
        Ok(Forger {
            offers,
            ops,
            clock,
            forged,
        })
    }

    /// An offer in each target's name for each of `epochs`, and an operation for each of
    /// `cycles`; counted in `sent` when published.
    fn send(&self, targets: &[u32], epochs: &[u64], cycles: &[u64], sent: &mut Forged) {
        if let Some(p) = &self.offers {
            for &j in targets {
                for &c in epochs {
                    let o = msg::GenomeOffer {
                        robot: j,
                        cycle: c,
                        ..self.forged.clone()
                    };
                    if p.publish(o).is_ok() {
                        sent.offers += 1;
                    }
                }
            }
        }
        for (j, p) in &self.ops {
            for &c in cycles {
                let m = msg::Operation {
                    robot: *j,
                    cycle: c,
                    command: msg::Operation::TURN_LEFT,
                    parameter: 10,
                    additional: 0,
                    offered: false,
                };
                if p.publish(m).is_ok() {
                    sent.operations += 1;
                }
            }
        }
    }
}

/// The epochs and cycles to forge at `tick`: the next ones when the clock is heard (`now`),
/// else every epoch in turn and a window of cycles that sweeps the run.
fn aims(cfg: &RunConfig, now: Option<u64>, tick: u64) -> (Vec<u64>, Vec<u64>) {
    let t_repr = cfg.brain.t_repr.max(1);
    match now {
        Some(now) => (
            vec![now.div_ceil(t_repr).max(1) * t_repr],
            (now + 1..=now + 3).collect(),
        ),
        None => {
            let w = 10 * (tick % cfg.cycles.div_ceil(10).max(1));
            let epochs = (cfg.cycles / t_repr).max(1);
            let e = 5 * (tick % epochs.div_ceil(5));
            (
                (e + 1..=(e + 5).min(epochs)).map(|k| k * t_repr).collect(),
                (w + 1..=w + 10).collect(),
            )
        }
    }
}

/// A writer or reader, or `None` where this participant's permissions refuse it (said once).
fn allowed<T>(r: Result<T>) -> Option<T> {
    match r {
        Ok(x) => Some(x),
        Err(e) => {
            eprintln!("forge: left out: {e:#}");
            None
        }
    }
}

/// `evoswarm forge`'s report line.
pub fn report(f: &Forged) -> String {
    format!(
        "forged {} offers and {} operations (clock heard: {})",
        f.offers,
        f.operations,
        f.clock.map_or("no".into(), |c| format!("up to cycle {c}"))
    )
}

impl ForgeOptions {
    /// Every robot of `cfg` but `except`.
    pub fn all_but(cfg: &RunConfig, except: &[u32]) -> Vec<u32> {
        (0..cfg.robots as u32)
            .filter(|j| !except.contains(j))
            .collect()
    }
}
