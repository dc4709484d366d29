//! The ROS 2 side of the watching tools: `evoswarm record` (a live swarm into a rosbag2
//! recording), the live source of `evoswarm view`, and `evoswarm replay --publish` (a
//! recording's messages on their topics again, paced by their log times, with `/clock`).
//! Each is one more participant on the swarm's domain, built on [`Listener`] or on plain
//! publishers; the swarm does not know they are there.

use crate::protocol::topics::Topic;
use crate::protocol::topics::topic;
use crate::protocol::wire::Payload;
use crate::protocol::wire::Wire;
use crate::results::bag::BagInfo;
use crate::results::bag::BagWriter;
use crate::results::bag::Recording;

use crate::ros::listen::{Listener, now_ns};
use crate::swarm::config::RunConfig;
use crate::view::shared::Shared;
use anyhow::{Context, Result};
use evoswarm_msgs::standard as std_msg;
use futures::StreamExt;
use std::path::Path;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

/// The node name of the watching tools.
pub const RECORDER_NODE: &str = "evoswarm_recorder";
pub const VIEW_NODE: &str = "evoswarm_view";
pub const PLAYER_NODE: &str = "evoswarm_player";
/// The DDS Security enclave of the watching tools (`ROS_SECURITY_ENCLAVE_OVERRIDE` names
/// another): a keystore's tools enclave reads every topic (`crate::ros::keystore`).
pub const TOOLS_ENCLAVE: &str = "/tools";

/// How long after the run's last cycle a recorder still listens for late messages, and a
/// player keeps its writers after the last message (a reliable writer re-sends what a reader
/// missed only on its next heartbeats; the writers end with the process).
const LINGER: Duration = Duration::from_secs(2);

fn listener(cfg: &RunConfig, domain: u16, name: &str) -> Result<Listener> {
    let ctx = crate::ros::node::tool_context(domain, &cfg.distributed, Some(TOOLS_ENCLAVE))?;
    let node = crate::ros::node::node(&ctx, "/", name)?;
    // The node holds the context, so the participant lives as long as the listener.
    Listener::new(node, cfg)
}

/// Records every topic of the swarm of `cfg` on `domain` into a new rosbag2 folder `dir`
/// until `stop`, or until [`LINGER`] after `/clock` reached the run's last cycle. Prints
/// `ready` on standard output once it listens (the launcher waits for that line).
pub fn record(cfg: &RunConfig, domain: u16, dir: &Path, stop: &AtomicBool) -> Result<BagInfo> {
    let mut bag = BagWriter::create(dir)?;
    let l = listener(cfg, domain, RECORDER_NODE)?;
    let rt = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()?;
    println!(
        "ready: recording {} topics into {}",
        l.topics(),
        dir.display()
    );
    let period_ns = (cfg.distributed.period_ms * 1e6) as u64;
    let mut malformed = 0u64;
    rt.block_on(async {
        let mut s = l.stream();
        let mut tick = tokio::time::interval(Duration::from_millis(100));
        let mut last_cycle_at: Option<tokio::time::Instant> = None;
        loop {
            tokio::select! {
                m = s.next() => match m {
                    Some(Ok(w)) => {
                        if let Payload::Clock(c) = &w.payload
                            && c.clock.cycle(period_ns.max(1)) >= cfg.cycles
                        {
                            last_cycle_at.get_or_insert_with(tokio::time::Instant::now);
                        }
                        bag.write(&w, now_ns())?;
                    }
                    Some(Err(e)) => {
                        malformed += 1;
                        log::warn!("dropped a sample that did not decode: {e}");
                    }
                    None => break,
                },
                _ = tick.tick() => {
                    if stop.load(Ordering::Relaxed)
                        || last_cycle_at.is_some_and(|t| t.elapsed() > LINGER)
                    {
                        break;
                    }
                }
            }
        }
        anyhow::Ok(())
    })?;
    let info = bag.finish()?;
    println!(
        "recorded {} messages on {} topics ({} bytes) into {}; {} malformed samples dropped",
        info.messages,
        info.topics,
        info.bytes,
        info.path.display(),
        malformed
    );
    Ok(info)
}

/// Feeds a live swarm into the view until the process ends.
pub fn watch(cfg: &RunConfig, domain: u16, shared: Arc<Shared>) -> Result<()> {
    let l = listener(cfg, domain, VIEW_NODE)?;
    let rt = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()?;
    rt.block_on(async {
        let mut s = l.stream();
        let mut malformed = 0u64;
        while let Some(m) = s.next().await {
            match m {
                Ok(w) => shared.update(|scene| scene.apply(&w)),
                Err(e) => {
                    malformed += 1;
                    log::warn!("dropped a sample that did not decode ({malformed} so far): {e}");
                }
            }
        }
    });
    Ok(())
}

/// One publisher per recorded topic, typed by its message.
type Publish = Box<dyn Fn(&Payload) -> Result<()>>;

fn publisher<M: serde::Serialize + Clone + 'static>(
    node: &mut ros2_client::Node,
    t: &Topic,
    name: &str,
    pick: fn(&Payload) -> Option<&M>,
) -> Result<Publish> {
    let p = crate::ros::node::publisher::<M>(node, t, name)?;
    let name = name.to_string();
    Ok(Box::new(move |m: &Payload| {
        if let Some(m) = pick(m) {
            p.publish(m.clone())
                .map_err(|_| anyhow::anyhow!("publishing on {name} failed"))?;
        }
        Ok(())
    }))
}

fn publisher_of(node: &mut ros2_client::Node, w: &Wire) -> Result<Publish> {
    let t = w.payload.topic();
    let n = w.topic.as_str();
    use Payload as P;
    Ok(match &w.payload {
        P::Perception(_) => publisher(node, &t, n, |p| match p {
            P::Perception(m) => Some(m),
            _ => None,
        })?,
        P::Operation(_) => publisher(node, &t, n, |p| match p {
            P::Operation(m) => Some(m),
            _ => None,
        })?,
        P::Status(_) => publisher(node, &t, n, |p| match p {
            P::Status(m) => Some(&**m),
            _ => None,
        })?,
        P::Offer(_) => publisher(node, &t, n, |p| match p {
            P::Offer(m) => Some(&**m),
            _ => None,
        })?,
        P::Clock(_) => publisher(node, &t, n, |p| match p {
            P::Clock(m) => Some(m),
            _ => None,
        })?,
        P::Tf(_) => publisher(node, &t, n, |p| match p {
            P::Tf(m) => Some(m),
            _ => None,
        })?,
        P::TfStatic(_) => publisher(node, &t, n, |p| match p {
            P::TfStatic(m) => Some(m),
            _ => None,
        })?,
        P::Diagnostics(_) => publisher(node, &t, n, |p| match p {
            P::Diagnostics(m) => Some(m),
            _ => None,
        })?,
        P::Poses(_) => publisher(node, &t, n, |p| match p {
            P::Poses(m) => Some(m),
            _ => None,
        })?,
        P::Markers(_) => publisher(node, &t, n, |p| match p {
            P::Markers(m) => Some(m),
            _ => None,
        })?,
        P::Ir(_) => publisher(node, &t, n, |p| match p {
            P::Ir(m) => Some(m),
            _ => None,
        })?,
        P::CmdVel(_) => publisher(node, &t, n, |p| match p {
            P::CmdVel(m) => Some(m),
            _ => None,
        })?,
        P::Events(_) => publisher(node, &t, n, |p| match p {
            P::Events(m) => Some(m),
            _ => None,
        })?,
        P::Neighbours(_) => publisher(node, &t, n, |p| match p {
            P::Neighbours(m) => Some(m),
            _ => None,
        })?,
    })
}

/// Publishes `rec` on its topics in `domain`, each message after the one before by the
/// difference of their log times ÷ `speed` (0: as fast as it goes). Without `/clock` in the
/// recording, `/clock` is published from the log times. Returns the messages published.
pub fn publish(
    rec: &Recording,
    cfg: &RunConfig,
    domain: u16,
    speed: f64,
    stop: &AtomicBool,
) -> Result<u64> {
    let ctx = crate::ros::node::tool_context(domain, &cfg.distributed, Some(TOOLS_ENCLAVE))?;
    let mut node = crate::ros::node::node(&ctx, "/", PLAYER_NODE)?;
    let mut pubs: std::collections::BTreeMap<String, Publish> = Default::default();
    for (_, w) in &rec.messages {
        if !pubs.contains_key(&w.topic) {
            let p = publisher_of(&mut node, w)
                .with_context(|| format!("a publisher on {}", w.topic))?;
            pubs.insert(w.topic.clone(), p);
        }
    }
    let has_clock = pubs.contains_key(topic::CLOCK.name);
    let clock = if has_clock {
        None
    } else {
        Some(crate::ros::node::publisher::<std_msg::Clock>(
            &mut node,
            &topic::CLOCK,
            topic::CLOCK.name,
        )?)
    };
    // Subscribers need a moment to match the new writers.
    std::thread::sleep(Duration::from_millis(500));
    let t0 = rec.messages.first().map_or(0, |(t, _)| *t);
    let start = std::time::Instant::now();
    let mut sent = 0;
    for (t, w) in &rec.messages {
        if stop.load(Ordering::Relaxed) {
            break;
        }
        if speed > 0.0 {
            let due = start + Duration::from_nanos(t.saturating_sub(t0)).div_f64(speed);
            let now = std::time::Instant::now();
            if due > now {
                std::thread::sleep(due - now);
            }
        }
        if let Some(c) = &clock {
            let ns = t.saturating_sub(t0);
            let _ = c.publish(std_msg::Clock {
                clock: evoswarm_msgs::Time::of_cycle(ns, 1),
            });
        }
        pubs[&w.topic](&w.payload)?;
        sent += 1;
    }
    std::thread::sleep(LINGER);
    Ok(sent)
}
/// `evoswarm view` without a folder: a live distributed swarm of `layers` on `domain`.
pub fn live_view(
    layers: &crate::swarm::config::Layers,
    domain: u16,
    serve: &crate::view::serve::ServeArgs,
) -> Result<()> {
    let cfg = layers.build()?;
    let scene = crate::view::scene::Scene::new(&cfg.arena, cfg.robots, cfg.distributed.period_ms);
    let title = format!("{} robots, DDS domain {domain}", cfg.robots);
    let shared = Shared::new(
        crate::view::shared::Mode::Live,
        title,
        String::new(),
        scene,
        1.0,
    );
    let (l, url) = serve.listener()?;
    crate::view::server::spawn(l, Arc::clone(&shared))?;
    crate::view::shared::announce(&url, &format!("the swarm on DDS domain {domain}"));
    watch(&cfg, domain, shared)
}
