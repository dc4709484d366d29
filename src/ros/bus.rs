//! The middleware under the robot and arena nodes (`distributed.middleware`): DDS (ros2-client
//! on rustdds, [`crate::ros::node`]) or Zenoh as rmw_zenoh speaks it ([`crate::ros::rmw_zenoh`]).
//! A [`Node`], its [`Publisher`]s and [`Subscription`]s have ros2-client's calls whichever it is,
//! so the nodes' code is written once; the tools (view, recorder, forger) stay on DDS.

use crate::protocol::topics::{Topic, resolve};
use crate::ros::rmw_zenoh;
use anyhow::{Result, anyhow};
use futures::stream::{LocalBoxStream, StreamExt};
use ros2_client::MessageInfo;

/// A ROS 2 node on DDS (with its context, whose discovery the handshake reads) or on Zenoh.
// The variants' sizes differ, as do those of the endpoints below: each is made once per
// endpoint (the arena's 4 per robot at most), so the difference does not add up.
#[allow(clippy::large_enum_variant)]
pub enum Node {
    Dds {
        ctx: ros2_client::Context,
        node: ros2_client::Node,
    },
    Zenoh(rmw_zenoh::Node),
}

impl Node {
    /// The node's namespace (`/robot_3`).
    pub fn namespace(&self) -> &str {
        match self {
            Node::Dds { node, .. } => node.namespace(),
            Node::Zenoh(n) => n.namespace(),
        }
    }

    /// The fully qualified name of topic `name` resolved in this node's namespace.
    pub fn full_name(&self, name: &str) -> String {
        resolve(self.namespace(), name)
    }

    /// How many peers have a writer on topic `heard_from` or a reader on `hears_me` (fully
    /// qualified names), whichever is fewer: from the DDS discovery database
    /// ([`crate::ros::node::discovered_peers`]) or from Zenoh's liveliness tokens.
    pub async fn peers(&self, heard_from: &str, hears_me: &str) -> usize {
        match self {
            Node::Dds { ctx, node } => {
                let dds = |n: &str| crate::ros::node::dds_name(node.namespace(), n);
                crate::ros::node::discovered_peers(ctx, &dds(heard_from), &dds(hears_me))
            }
            Node::Zenoh(n) => n.session().peers(heard_from, hears_me).await,
        }
    }

    /// A publisher on `topic`, named `name` (relative names resolve in the node's namespace).
    pub async fn publisher<M: serde::Serialize>(
        &mut self,
        topic: &Topic,
        name: &str,
    ) -> Result<Publisher<M>> {
        let full = self.full_name(name);
        Ok(match self {
            Node::Dds { node, .. } => {
                Publisher::Dds(crate::ros::node::publisher(node, topic, &full)?)
            }
            Node::Zenoh(n) => Publisher::Zenoh(n.publisher(topic, &full).await?),
        })
    }

    /// A subscription to `topic`, named `name`.
    pub async fn subscription<M: serde::de::DeserializeOwned + 'static>(
        &mut self,
        topic: &Topic,
        name: &str,
    ) -> Result<Subscription<M>> {
        let full = self.full_name(name);
        Ok(match self {
            Node::Dds { node, .. } => {
                Subscription::Dds(crate::ros::node::subscription(node, topic, &full)?)
            }
            Node::Zenoh(n) => Subscription::Zenoh(n.subscription(topic, &full).await?),
        })
    }
}

/// Node `ns`/`name` of a robot or the arena (`who`) on the run's middleware
/// (`distributed.middleware`): on DDS its own participant ([`crate::ros::node::context`], secure when `secure`
/// is given), on Zenoh a session on the host's router (`distributed.zenoh_router`), which has
/// no DDS Security and so refuses an enclave. Returns the node and whether the swarm is secure.
pub async fn open(
    domain: u16,
    cfg: &crate::swarm::config::RunConfig,
    secure: Option<crate::ros::security::Secure>,
    who: crate::ros::node::Participant,
    ns: &str,
    name: &str,
) -> Result<(Node, bool)> {
    let d = &cfg.distributed;
    match d.middleware {
        crate::swarm::config::Middleware::Dds => {
            let ctx = crate::ros::node::context(domain, d, secure.as_ref(), who)?;
            let node = crate::ros::node::node(&ctx, ns, name)?;
            Ok((Node::Dds { ctx, node }, secure.is_some()))
        }
        crate::swarm::config::Middleware::Zenoh => {
            if let Some(s) = &secure {
                anyhow::bail!(
                    "distributed.middleware = \"zenoh\" has no DDS Security, but enclave {} was \
                     given (allowed: middleware = \"dds\" in a secure swarm, or zenoh without \
                     ROS_SECURITY_ENABLE)",
                    s.enclave
                );
            }
            let session = crate::ros::rmw_zenoh::Session::open(domain, &d.zenoh_router).await?;
            let node =
                crate::ros::rmw_zenoh::Node::new(std::sync::Arc::new(session), ns, name).await?;
            Ok((Node::Zenoh(node), false))
        }
    }
}

/// A publisher of `M`.
#[allow(clippy::large_enum_variant)]
pub enum Publisher<M: serde::Serialize> {
    Dds(ros2_client::Publisher<M>),
    Zenoh(rmw_zenoh::Publisher<M>),
}

impl<M: serde::Serialize> Publisher<M> {
    pub fn publish(&self, m: M) -> Result<()> {
        match self {
            Publisher::Dds(p) => p.publish(m).map_err(|e| anyhow!("{e}")),
            Publisher::Zenoh(p) => p.publish(m),
        }
    }
}

/// A subscription to `M`: each sample with its writer's info.
#[allow(clippy::large_enum_variant)]
pub enum Subscription<M> {
    Dds(ros2_client::Subscription<M>),
    Zenoh(rmw_zenoh::Subscription<M>),
}

impl<M: serde::de::DeserializeOwned + 'static> Subscription<M> {
    /// The oldest sample kept, if any, without waiting.
    pub fn take(&self) -> Result<Option<(M, MessageInfo)>> {
        match self {
            Subscription::Dds(s) => s.take().map_err(|e| anyhow!("{e:?}")),
            Subscription::Zenoh(s) => s.take(),
        }
    }

    /// The next sample.
    pub async fn async_take(&self) -> Result<(M, MessageInfo)> {
        match self {
            Subscription::Dds(s) => s.async_take().await.map_err(|e| anyhow!("{e:?}")),
            Subscription::Zenoh(s) => s.async_take().await,
        }
    }

    /// Every sample as it comes.
    pub fn async_stream(&self) -> LocalBoxStream<'_, Result<(M, MessageInfo)>> {
        match self {
            Subscription::Dds(s) => s
                .async_stream()
                .map(|r| r.map_err(|e| anyhow!("{e:?}")))
                .boxed_local(),
            Subscription::Zenoh(s) => s.async_stream(),
        }
    }
}
