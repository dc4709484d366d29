//! The wire protocol, without DDS: the topics and their QoS as data ([`topics`]), the CDR
//! payload ([`cdr`]), the conversions between the model's types and the messages of
//! `evoswarm_msgs` ([`convert`], [`markers`]), and every message a swarm puts on the wire as a
//! value ([`wire`]: what the view, the recorder and the embedded tap read and write), and the
//! ROS 2 type hashes that rmw_zenoh names topics with ([`type_hash`]).
//! `docs/PROTOCOL.md` is the protocol written out.
//!
//! May import: `swarm`, `util`. The DDS shell (`ros`), the recordings (`results::bag`), the
//! view and the embedded runner's tap all use it.

pub mod cdr;
pub mod convert;
pub mod markers;
pub mod topics;
pub mod type_hash;
pub mod wire;
