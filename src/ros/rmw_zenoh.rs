//! The Zenoh side of a node (`distributed.middleware = "zenoh"`): a Zenoh session in client
//! mode on the host's router (`evoswarm router`, [`router`]), and publishers and subscriptions
//! named as rmw_zenoh names them, so that ROS 2 tools on rmw_zenoh see the swarm
//! (docs/PROTOCOL.md, "Zenoh"):
//!
//! ```text
//! data:        <domain>/<topic without its leading slash>/<pkg>::msg::dds_::<Name>_/RIHS01_<hash>
//!              payload: the CDR of crate::protocol::cdr (encapsulation header, then the body)
//!              attachment: sequence number (i64 LE), source timestamp (i64 LE, ns since
//!              1970), 16 (one byte, the length) and the writer's 16-byte gid
//! liveliness:  @ros2_lv/<domain>/<zid>/<node id>/<entity id>/<NN|MP|MS>/<enclave>/<namespace>
//!              /<node>[/<topic>/<type>/<hash>/<qos>]      (every '/' inside a part as '%')
//! qos:         <reliability>:<durability>:<history>,<depth>:<deadline s>,<ns>:<lifespan s>,
//!              <ns>:<liveliness>,<lease s>,<ns>   (each empty when it is rclcpp's default)
//! ```
//!
//! A [`Publisher`] and a [`Subscription`] have the calls of ros2-client's (`publish`, `take`,
//! `async_take`, `async_stream`, with a [`MessageInfo`] whose gid comes from the attachment), so
//! the nodes use either through `crate::ros::bus`. The handshake counts peers from the
//! liveliness tokens ([`Session::peers`]), as the DDS side counts them from its discovery.
//!
//! Transient-local topics keep their writer's newest samples for subscriptions that come later
//! ([`History`]: a queryable on the topic's key). Not carried over from DDS: DDS Security (a
//! Zenoh swarm is refused with an enclave).

use crate::protocol::topics::Topic;
use anyhow::{Context as _, Result, anyhow};
use futures::stream::{LocalBoxStream, StreamExt};
use ros2_client::{Gid, MessageInfo};
use std::marker::PhantomData;
use std::sync::atomic::{AtomicI64, AtomicU64, Ordering};
use zenoh::Wait;

/// Where every liveliness token lives.
const ADMIN_SPACE: &str = "@ros2_lv";

/// A part of a key expression with every `/` as `%`, as rmw_zenoh mangles names.
pub fn mangle(name: &str) -> String {
    name.replace('/', "%")
}

/// The ROS 2 DDS-style type name of `t`: `evoswarm_msgs::msg::dds_::Perception_`.
pub fn dds_type(t: &Topic) -> String {
    format!("{}::msg::dds_::{}_", t.package, t.message)
}

/// The key expression of topic `name` (fully qualified) with `t`'s type in `domain`.
pub fn topic_key(domain: u16, name: &str, t: &Topic, hash: &str) -> String {
    format!("{domain}/{}/{}/{hash}", name.trim_matches('/'), dds_type(t))
}

/// The QoS part of a liveliness token: each field empty where it is rclcpp's default
/// (reliable, volatile, keep last 10, no deadline, lifespan or lease, automatic liveliness).
pub fn qos_part(t: &Topic, writer: bool) -> String {
    let reliability = if t.reliable { "" } else { "2" };
    let (durability, depth) = match t.late_joiners {
        0 => ("", t.depth),
        n if writer => ("1", n),
        _ => ("1", t.depth),
    };
    let depth = if depth == 10 {
        String::new()
    } else {
        depth.to_string()
    };
    format!("{reliability}:{durability}:,{depth}:,:,:,,")
}

/// What a liveliness token announces.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Entity {
    Node,
    Publisher,
    Subscription,
}

impl Entity {
    fn code(self) -> &'static str {
        match self {
            Entity::Node => "NN",
            Entity::Publisher => "MP",
            Entity::Subscription => "MS",
        }
    }
}

/// The node a token belongs to: its session, id, namespace and name.
#[derive(Clone, Debug)]
pub struct NodeInfo {
    pub domain: u16,
    pub zid: String,
    pub id: u64,
    pub namespace: String,
    pub name: String,
}

/// The liveliness token of entity `id` of `node` (a topic's `(name, type, hash, qos)` for a
/// publisher or a subscription).
pub fn token_key(
    node: &NodeInfo,
    id: u64,
    kind: Entity,
    topic: Option<(&str, &str, &str, &str)>,
) -> String {
    let mut k = format!(
        "{ADMIN_SPACE}/{}/{}/{}/{id}/{}/%/{}/{}",
        node.domain,
        node.zid,
        node.id,
        kind.code(),
        mangle(&node.namespace),
        mangle(&node.name)
    );
    if let Some((name, ty, hash, qos)) = topic {
        k.push_str(&format!("/{}/{}/{hash}/{qos}", mangle(name), mangle(ty)));
    }
    k
}

/// rmw_zenoh's attachment of a sample (zenoh-ext serialization: two little-endian i64, then the
/// gid as a sequence, its length as a one-byte varint).
pub fn attachment(sequence: i64, timestamp_ns: i64, gid: &[u8; 16]) -> Vec<u8> {
    let mut a = Vec::with_capacity(33);
    a.extend_from_slice(&sequence.to_le_bytes());
    a.extend_from_slice(&timestamp_ns.to_le_bytes());
    a.push(16);
    a.extend_from_slice(gid);
    a
}

/// The (sequence number, source timestamp, gid) of an attachment; `None` when it is not one.
pub fn read_attachment(a: &[u8]) -> Option<(i64, i64, [u8; 16])> {
    if a.len() != 33 || a[16] != 16 {
        return None;
    }
    let sequence = i64::from_le_bytes(a[0..8].try_into().ok()?);
    let timestamp = i64::from_le_bytes(a[8..16].try_into().ok()?);
    Some((sequence, timestamp, a[17..33].try_into().ok()?))
}

/// A writer's gid: the first 16 bytes of the SHA-256 of its liveliness token (rmw_zenoh hashes
/// the same token with XXH3-128; tools only compare gids).
fn gid_of(token: &str) -> [u8; 16] {
    use sha2::Digest;
    let d = sha2::Sha256::digest(token.as_bytes());
    d[..16].try_into().expect("SHA-256 has 32 bytes")
}

/// A Zenoh configuration of `settings` (key, JSON5 value), scouting by multicast off (the
/// router is named); an error names the setting that was refused.
fn config(settings: &[(&str, String)]) -> Result<zenoh::Config> {
    let mut c = zenoh::Config::default();
    let off = ("scouting/multicast/enabled", "false".to_string());
    for (k, v) in settings.iter().chain([&off]) {
        c.insert_json5(k, v)
            .map_err(|e| anyhow!("zenoh configuration {k} = {v}: {e}"))?;
    }
    Ok(c)
}

/// Endpoints as a JSON5 list.
fn endpoints(e: &[String]) -> String {
    serde_json::to_string(e).expect("strings always serialize")
}

/// A node's Zenoh configuration: a client of `router`, with no gossip (it talks to the router
/// only).
fn client_config(router: &str) -> Result<zenoh::Config> {
    config(&[
        ("mode", "\"client\"".into()),
        ("connect/endpoints", endpoints(&[router.to_string()])),
        ("scouting/gossip/enabled", "false".into()),
    ])
}

/// A process's Zenoh session in ROS 2 domain `domain`, and the ids of the entities it declares.
pub struct Session {
    session: zenoh::Session,
    domain: u16,
    zid: String,
    next_id: AtomicU64,
}

impl Session {
    /// Opens a session on the router at `router` (`distributed.zenoh_router`).
    pub async fn open(domain: u16, router: &str) -> Result<Session> {
        let session = zenoh::open(client_config(router)?)
            .await
            .map_err(|e| anyhow!("opening a Zenoh session on the router at {router} (distributed.zenoh_router; is `evoswarm router` running?): {e}"))?;
        let zid = session.zid().to_string();
        Ok(Session {
            session,
            domain,
            zid,
            next_id: AtomicU64::new(0),
        })
    }

    fn id(&self) -> u64 {
        self.next_id.fetch_add(1, Ordering::Relaxed)
    }

    async fn token(&self, key: &str) -> Result<zenoh::liveliness::LivelinessToken> {
        self.session
            .liveliness()
            .declare_token(key)
            .await
            .map_err(|e| anyhow!("declaring the liveliness token {key}: {e}"))
    }

    /// The sessions, other than this one, that hold a token of kind `kind` on topic `name`
    /// (fully qualified).
    async fn holders(
        &self,
        kind: Entity,
        name: &str,
    ) -> Result<std::collections::BTreeSet<String>> {
        let key = format!(
            "{ADMIN_SPACE}/{}/*/*/*/{}/*/*/*/{}/**",
            self.domain,
            kind.code(),
            mangle(name)
        );
        let replies = self
            .session
            .liveliness()
            .get(&key)
            .await
            .map_err(|e| anyhow!("asking for the liveliness tokens {key}: {e}"))?;
        let mut zids = std::collections::BTreeSet::new();
        while let Ok(r) = replies.recv_async().await {
            if let Ok(s) = r.result() {
                let zid = s.key_expr().as_str().split('/').nth(2).unwrap_or("");
                if zid != self.zid {
                    zids.insert(zid.to_string());
                }
            }
        }
        Ok(zids)
    }

    /// How many other sessions have a publisher on `heard_from` or a subscription to `hears_me`
    /// (fully qualified topic names), whichever is fewer: the handshake's peer count, as
    /// `crate::ros::node::discovered_peers` counts it on DDS.
    pub async fn peers(&self, heard_from: &str, hears_me: &str) -> usize {
        let writers = self.holders(Entity::Publisher, heard_from).await;
        let readers = self.holders(Entity::Subscription, hears_me).await;
        match (writers, readers) {
            (Ok(w), Ok(r)) => w.len().min(r.len()),
            (Err(e), _) | (_, Err(e)) => {
                log::warn!("counting peers: {e:#}");
                0
            }
        }
    }
}

/// A ROS 2 node on a Zenoh session: its liveliness token, and the entities it declares.
pub struct Node {
    session: std::sync::Arc<Session>,
    info: NodeInfo,
    _token: zenoh::liveliness::LivelinessToken,
}

impl Node {
    /// Node `name` in namespace `namespace` on `session`.
    pub async fn new(
        session: std::sync::Arc<Session>,
        namespace: &str,
        name: &str,
    ) -> Result<Node> {
        let info = NodeInfo {
            domain: session.domain,
            zid: session.zid.clone(),
            id: session.id(),
            namespace: namespace.to_string(),
            name: name.to_string(),
        };
        let _token = session
            .token(&token_key(&info, info.id, Entity::Node, None))
            .await?;
        Ok(Node {
            session,
            info,
            _token,
        })
    }

    pub fn namespace(&self) -> &str {
        &self.info.namespace
    }

    pub fn session(&self) -> &Session {
        &self.session
    }

    /// The data key and the liveliness token of an entity of this node on topic `name`.
    fn keys(&self, t: &Topic, name: &str, kind: Entity) -> Result<(String, String)> {
        let hash = crate::protocol::type_hash::type_hash(&t.type_name()).map_err(|e| anyhow!(e))?;
        let key = topic_key(self.info.domain, name, t, &hash);
        let qos = qos_part(t, kind == Entity::Publisher);
        let id = self.session.id();
        let token = token_key(
            &self.info,
            id,
            kind,
            Some((name, &dds_type(t), &hash, &qos)),
        );
        Ok((key, token))
    }

    /// A publisher on `t` under the fully qualified name `name`: best-effort topics drop a
    /// sample when the link is congested, reliable ones wait.
    pub async fn publisher<M>(&self, t: &Topic, name: &str) -> Result<Publisher<M>> {
        let (key, token) = self.keys(t, name, Entity::Publisher)?;
        let congestion = if t.reliable {
            zenoh::qos::CongestionControl::Block
        } else {
            zenoh::qos::CongestionControl::Drop
        };
        let publisher = self
            .session
            .session
            .declare_publisher(key.clone())
            .congestion_control(congestion)
            .await
            .map_err(|e| anyhow!("publisher on {key}: {e}"))?;
        let history = History::new(t.late_joiners);
        let queryable = match t.late_joiners {
            0 => None,
            _ => Some(history.serve(&self.session.session, &key).await?),
        };
        Ok(Publisher {
            publisher,
            gid: gid_of(&token),
            sequence: AtomicI64::new(0),
            history,
            _queryable: queryable,
            _token: self.session.token(&token).await?,
            _m: PhantomData,
        })
    }

    /// A subscription to `t` under the fully qualified name `name`, keeping the newest
    /// `t.depth` samples (keep last, as the DDS reader); on a transient-local topic it first
    /// asks the publishers for the samples they keep ([`History`]).
    pub async fn subscription<M>(&self, t: &Topic, name: &str) -> Result<Subscription<M>> {
        let (key, token) = self.keys(t, name, Entity::Subscription)?;
        let queue = std::sync::Arc::new(Queue::new(t.depth.max(1)));
        let q = queue.clone();
        let subscriber = self
            .session
            .session
            .declare_subscriber(key.clone())
            .callback(move |s| q.push(s))
            .await
            .map_err(|e| anyhow!("subscription to {key}: {e}"))?;
        if t.late_joiners > 0 {
            let replies = self
                .session
                .session
                .get(&key)
                .target(zenoh::query::QueryTarget::All)
                .consolidation(zenoh::query::ConsolidationMode::None)
                .await
                .map_err(|e| anyhow!("asking the publishers on {key} for their history: {e}"))?;
            while let Ok(r) = replies.recv_async().await {
                if let Ok(s) = r.into_result() {
                    queue.push(s);
                }
            }
        }
        Ok(Subscription {
            queue,
            _subscriber: subscriber,
            _token: self.session.token(&token).await?,
            _m: PhantomData,
        })
    }
}

/// A transient-local publisher's newest samples (payload, attachment), kept for subscriptions
/// that come later (a robot process that restarted), which ask for them with a query on the
/// topic's key: a queryable of the publisher answers with each. (rmw_zenoh does the same with
/// zenoh-ext's advanced publishers, whose own query keys a tool on rmw_zenoh uses instead.)
#[derive(Clone)]
struct History {
    kept: std::sync::Arc<std::sync::Mutex<std::collections::VecDeque<Kept>>>,
    depth: usize,
}

/// Keeps `item` among the newest `depth` of `q` (keep last: the oldest goes when it is full),
/// for a [`History`] and a subscription's [`Queue`] alike.
fn push_newest<T>(q: &mut std::collections::VecDeque<T>, depth: usize, item: T) {
    if q.len() == depth {
        q.pop_front();
    }
    q.push_back(item);
}

/// One sample a [`History`] keeps: its payload and attachment, as published.
type Kept = (Vec<u8>, Vec<u8>);

impl History {
    fn new(depth: usize) -> History {
        History {
            kept: Default::default(),
            depth,
        }
    }

    fn keep(&self, payload: &[u8], attachment: &[u8]) {
        if self.depth == 0 {
            return;
        }
        let mut kept = self.kept.lock().unwrap_or_else(|p| p.into_inner());
        push_newest(
            &mut kept,
            self.depth,
            (payload.to_vec(), attachment.to_vec()),
        );
    }

    /// The queryable on `key` that answers a query with every sample kept, oldest first.
    async fn serve(
        &self,
        session: &zenoh::Session,
        key: &str,
    ) -> Result<zenoh::query::Queryable<()>> {
        let history = self.clone();
        let on = key.to_string();
        session
            .declare_queryable(key.to_string())
            .callback(move |q| {
                let kept = history
                    .kept
                    .lock()
                    .unwrap_or_else(|p| p.into_inner())
                    .clone();
                for (payload, attachment) in kept {
                    if let Err(e) = q.reply(on.clone(), payload).attachment(attachment).wait() {
                        log::warn!("answering a late joiner on {on}: {e}");
                    }
                }
            })
            .await
            .map_err(|e| anyhow!("the history queryable on {key}: {e}"))
    }
}

/// A publisher of `M` as rmw_zenoh writes one: the CDR payload with the attachment.
pub struct Publisher<M> {
    publisher: zenoh::pubsub::Publisher<'static>,
    gid: [u8; 16],
    sequence: AtomicI64,
    /// Transient local: the newest samples, and the queryable that hands them out.
    history: History,
    _queryable: Option<zenoh::query::Queryable<()>>,
    _token: zenoh::liveliness::LivelinessToken,
    _m: PhantomData<fn(M)>,
}

impl<M: serde::Serialize> Publisher<M> {
    pub fn publish(&self, m: M) -> Result<()> {
        let sequence = self.sequence.fetch_add(1, Ordering::Relaxed) + 1;
        let now = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map_or(0, |d| d.as_nanos() as i64);
        let (payload, attachment) = (
            crate::protocol::cdr::encode(&m),
            attachment(sequence, now, &self.gid),
        );
        self.history.keep(&payload, &attachment);
        self.publisher
            .put(payload)
            .attachment(attachment)
            .wait()
            .map_err(|e| anyhow!("{e}"))
    }
}

/// The samples a subscription keeps: the newest `depth` (keep last: a full queue drops its
/// oldest), filled by Zenoh's thread (and by the history's replies), emptied by the node's.
struct Queue {
    samples: std::sync::Mutex<std::collections::VecDeque<zenoh::sample::Sample>>,
    depth: usize,
    arrived: tokio::sync::Notify,
}

impl Queue {
    fn new(depth: usize) -> Queue {
        Queue {
            samples: std::sync::Mutex::new(std::collections::VecDeque::with_capacity(depth)),
            depth,
            arrived: tokio::sync::Notify::new(),
        }
    }

    fn push(&self, s: zenoh::sample::Sample) {
        {
            let mut q = self.samples.lock().unwrap_or_else(|p| p.into_inner());
            push_newest(&mut q, self.depth, s);
        }
        // A permit is kept when nobody waits, so a sample that comes between a `pop` that
        // found none and the wait still wakes it.
        self.arrived.notify_one();
    }

    fn pop(&self) -> Option<zenoh::sample::Sample> {
        self.samples
            .lock()
            .unwrap_or_else(|p| p.into_inner())
            .pop_front()
    }
}

/// A subscription to `M`: each sample decoded from its CDR, with its writer's gid and sequence
/// number from the attachment (none: zeros).
pub struct Subscription<M> {
    queue: std::sync::Arc<Queue>,
    _subscriber: zenoh::pubsub::Subscriber<()>,
    _token: zenoh::liveliness::LivelinessToken,
    _m: PhantomData<fn() -> M>,
}

/// A sample as a message and its info; an error says why it did not decode.
fn decode<M: serde::de::DeserializeOwned>(s: zenoh::sample::Sample) -> Result<(M, MessageInfo)> {
    let payload = s.payload().to_bytes();
    let m = crate::protocol::cdr::decode::<M>(&payload)
        .with_context(|| format!("a sample on {}", s.key_expr()))?;
    let (sequence, stamp, gid) = s
        .attachment()
        .and_then(|a| read_attachment(&a.to_bytes()))
        .unwrap_or((0, 0, [0; 16]));
    let source = Some(ros2_client::ROSTime::from_nanos(stamp));
    Ok((
        m,
        MessageInfo::new(None, source, sequence, Gid::from(gid), None),
    ))
}

impl<M: serde::de::DeserializeOwned + 'static> Subscription<M> {
    /// The oldest sample kept, if any.
    pub fn take(&self) -> Result<Option<(M, MessageInfo)>> {
        self.queue.pop().map(decode).transpose()
    }

    /// The next sample.
    pub async fn async_take(&self) -> Result<(M, MessageInfo)> {
        loop {
            if let Some(s) = self.queue.pop() {
                return decode(s);
            }
            self.queue.arrived.notified().await;
        }
    }

    /// Every sample as it comes.
    pub fn async_stream(&self) -> LocalBoxStream<'_, Result<(M, MessageInfo)>> {
        futures::stream::unfold(self, |s| async move { Some((s.async_take().await, s)) })
            .boxed_local()
    }
}

/// `evoswarm router`: a Zenoh router listening on `listen`, connected to the routers at
/// `connect` (other hosts'), until SIGINT or SIGTERM.
pub async fn router(listen: &[String], connect: &[String]) -> Result<()> {
    let c = config(&[
        ("mode", "\"router\"".into()),
        ("listen/endpoints", endpoints(listen)),
        ("connect/endpoints", endpoints(connect)),
    ])?;
    let session = zenoh::open(c)
        .await
        .map_err(|e| anyhow!("starting the Zenoh router on {listen:?}: {e}"))?;
    log::info!("router {} listening on {listen:?}", session.zid());
    let mut term = tokio::signal::unix::signal(tokio::signal::unix::SignalKind::terminate())
        .context("installing the SIGTERM handler")?;
    tokio::select! {
        _ = term.recv() => {}
        _ = tokio::signal::ctrl_c() => {}
    }
    session
        .close()
        .await
        .map_err(|e| anyhow!("closing the router: {e}"))
}

/// [`router`] on a runtime of its own (the Zenoh crate wants a multi-threaded one).
pub fn block_on_router(listen: &[String], connect: &[String]) -> Result<()> {
    let rt = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(1)
        .enable_all()
        .build()
        .context("starting the tokio runtime")?;
    rt.block_on(router(listen, connect))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::protocol::topics::topic;

    #[test]
    fn keys_follow_rmw_zenoh() {
        let k = topic_key(7, "/robot_3/perception", &topic::PERCEPTION, "RIHS01_ab");
        assert_eq!(
            k,
            "7/robot_3/perception/evoswarm_msgs::msg::dds_::Perception_/RIHS01_ab"
        );
        let node = NodeInfo {
            domain: 7,
            zid: "a1b2".into(),
            id: 0,
            namespace: "/robot_3".into(),
            name: "robot_node".into(),
        };
        assert_eq!(
            token_key(&node, 0, Entity::Node, None),
            "@ros2_lv/7/a1b2/0/0/NN/%/%robot_3/robot_node"
        );
        let qos = qos_part(&topic::PERCEPTION, true);
        assert_eq!(qos, "2::,64:,:,:,,");
        let t = token_key(
            &node,
            4,
            Entity::Subscription,
            Some((
                "/robot_3/perception",
                &dds_type(&topic::PERCEPTION),
                "RIHS01_ab",
                &qos,
            )),
        );
        assert_eq!(
            t,
            "@ros2_lv/7/a1b2/0/4/MS/%/%robot_3/robot_node/%robot_3%perception/\
             evoswarm_msgs::msg::dds_::Perception_/RIHS01_ab/2::,64:,:,:,,"
        );
        // rclcpp's defaults are left empty; transient local writers say their history.
        assert_eq!(qos_part(&topic::DIAGNOSTICS, true), "::,:,:,:,,");
        assert_eq!(qos_part(&topic::OFFERS, true), ":1:,16:,:,:,,");
        assert_eq!(qos_part(&topic::OFFERS, false), ":1:,256:,:,:,,");
    }

    #[test]
    fn an_attachment_reads_back_and_a_wrong_one_is_refused() {
        let gid = [9u8; 16];
        let a = attachment(42, -5, &gid);
        assert_eq!(a.len(), 33);
        assert_eq!(read_attachment(&a), Some((42, -5, gid)));
        assert_eq!(read_attachment(&a[..32]), None);
        let mut b = a.clone();
        b[16] = 15;
        assert_eq!(read_attachment(&b), None);
    }
}
