//! The same-host link (`distributed.link = "local"`): a robot's perception and operation as
//! Unix datagrams between the arena and the robot processes of one host, instead of through
//! DDS. What goes over it is what the topics carry: the message's CDR serialized payload (the
//! 4-byte encapsulation header, then CDR little-endian), decoded by the same decoder and
//! refused, counted and dropped the same way when malformed.
//!
//! Why: through rustdds every datagram crosses two threads in each process (its event loop owns
//! the sockets), about 3.3 wake-ups per robot and cycle; here the node's own thread sends and
//! receives, one wake-up per message (docs/PROTOCOL.md, "The same-host link").
//!
//! Addresses live in the abstract namespace (Linux), which belongs to the network namespace:
//! the swarm of `evoswarm launch` in its private namespace has its own, no files are left
//! behind, and a dead process's address is free at once for its restart.
//!
//! ```text
//! arena ── perception ──▶ evoswarm/<domain>/robot_<i>/perception   (bound by robot i)
//! arena ◀── operation ─── evoswarm/<domain>/robot_<i>/operation    (bound by the arena)
//! ```
//!
//! One receiving address per robot and direction: a datagram socket queues only
//! `net.unix.max_dgram_qlen` (default 10) datagrams, fewer than a cycle's operations of a swarm.
//! Sending never blocks: a datagram to an address nobody holds (a robot process that died, an
//! arena gone) or to a full queue is lost, and the lockstep's re-send covers it as it covers a
//! lost DDS sample.

use crate::protocol::cdr::{decode, encode};
use anyhow::{Context, Result, anyhow};
use serde::{Serialize, de::DeserializeOwned};
use std::os::linux::net::SocketAddrExt;
use std::os::unix::net::{SocketAddr, UnixDatagram};

/// The largest datagram read (a longer one arrives cut and does not decode).
pub const MAX_DATAGRAM: usize = 65_536;

/// The two directions of a robot's body.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum End {
    /// Arena → robot; bound by the robot.
    Perception,
    /// Robot → arena; bound by the arena.
    Operation,
}

/// The abstract address of robot `robot`'s `end` in DDS domain `domain`.
pub fn address(domain: u16, robot: u32, end: End) -> SocketAddr {
    let end = match end {
        End::Perception => "perception",
        End::Operation => "operation",
    };
    let name = format!("evoswarm/{domain}/robot_{robot}/{end}");
    SocketAddr::from_abstract_name(name).expect("an abstract name of under 108 bytes")
}

/// A bound receiving address.
pub struct Receiver {
    sock: tokio::net::UnixDatagram,
    buf: Vec<u8>,
}

impl Receiver {
    /// Binds `addr` (of robot `robot`, in `domain`, for the error message).
    pub fn bind(addr: &SocketAddr, domain: u16, robot: u32) -> Result<Receiver> {
        let std = UnixDatagram::bind_addr(addr).with_context(|| {
            format!(
                "binding the local link's address {addr:?} for robot {robot}: does another \
                 swarm in DDS domain {domain} run in this network namespace?"
            )
        })?;
        std.set_nonblocking(true)?;
        Ok(Receiver {
            sock: tokio::net::UnixDatagram::from_std(std)?,
            buf: vec![0; MAX_DATAGRAM],
        })
    }

    /// The next message, as it arrives; `Err` for one that does not decode (or a failed read).
    pub async fn recv<M: DeserializeOwned>(&mut self) -> Result<M> {
        let n = self.sock.recv(&mut self.buf).await?;
        decode(&self.buf[..n])
    }

    /// Every message as it arrives, as a stream (`Err` as in [`Receiver::recv`]).
    pub fn into_stream<M: DeserializeOwned>(self) -> impl futures::Stream<Item = Result<M>> {
        futures::stream::unfold(self, |mut r| async move {
            let m = r.recv().await;
            Some((m, r))
        })
    }

    /// A message that has arrived, without waiting; `None` when there is none.
    pub fn try_recv<M: DeserializeOwned>(&mut self) -> Option<Result<M>> {
        match self.sock.try_recv(&mut self.buf) {
            Ok(n) => Some(decode(&self.buf[..n])),
            Err(e) if e.kind() == std::io::ErrorKind::WouldBlock => None,
            Err(e) => Some(Err(e.into())),
        }
    }
}

/// The sending side: one unbound socket for every address.
pub struct Sender {
    sock: UnixDatagram,
}

impl Sender {
    pub fn new() -> Result<Sender> {
        let sock = UnixDatagram::unbound().context("creating the local link's socket")?;
        sock.set_nonblocking(true)?;
        Ok(Sender { sock })
    }

    /// Sends `m` to `to`. Whether it went out: `false` when nobody holds `to` or its queue is
    /// full (lost, as a datagram is); other failures are errors.
    pub fn send<M: Serialize>(&self, to: &SocketAddr, m: &M) -> Result<bool> {
        use std::io::ErrorKind::*;
        match self.sock.send_to_addr(&encode(m), to) {
            Ok(_) => Ok(true),
            Err(e) if matches!(e.kind(), WouldBlock | ConnectionRefused | NotFound) => {
                log::debug!("local link: a datagram to {to:?} was lost: {e}");
                Ok(false)
            }
            Err(e) => Err(anyhow!("sending to {to:?} on the local link: {e}")),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::protocol::cdr::tests::perception;
    use evoswarm_msgs as msg;

    #[tokio::test(flavor = "current_thread")]
    async fn messages_arrive_and_losses_are_not_errors() {
        // A domain no other test uses, and a robot id past any swarm's.
        let (domain, robot) = (233, 1_000_000 + std::process::id());
        let to = address(domain, robot, End::Perception);
        let tx = Sender::new().unwrap();
        // Nobody holds the address yet: lost, not an error.
        assert!(!tx.send(&to, &perception()).unwrap());
        let mut rx = Receiver::bind(&to, domain, robot).unwrap();
        // A second holder is refused, naming the domain.
        let e = Receiver::bind(&to, domain, robot).err().unwrap();
        assert!(format!("{e:#}").contains("DDS domain 233"), "{e:#}");
        assert!(rx.try_recv::<msg::Perception>().is_none());
        assert!(tx.send(&to, &perception()).unwrap());
        let mut later = perception();
        later.cycle = 8;
        assert!(tx.send(&to, &later).unwrap());
        assert_eq!(rx.recv::<msg::Perception>().await.unwrap(), perception());
        assert_eq!(rx.try_recv::<msg::Perception>().unwrap().unwrap(), later);
        // Garbage is an error for the receiver to count, and the next message still comes.
        tx.sock.send_to_addr(b"garbage", &to).unwrap();
        assert!(rx.recv::<msg::Perception>().await.is_err());
        assert!(tx.send(&to, &later).unwrap());
        assert_eq!(rx.recv::<msg::Perception>().await.unwrap().cycle, 8);
        // A full queue loses what does not fit.
        let sent = (0..64).filter(|_| tx.send(&to, &later).unwrap()).count();
        assert!(sent < 64, "the queue took all {sent}");
        drop(rx);
        assert!(!tx.send(&to, &later).unwrap(), "its holder is gone");
    }
}
