//! A message's serialized payload as a DDS topic carries it and rosbag2 stores it: the 4-byte
//! encapsulation header, then the CDR body (little endian). The same bytes go over the local
//! link (`crate::ros::local`), into recordings and out of the embedded tap.

use anyhow::{Result, anyhow};
use byteorder::LittleEndian;
use serde::{Serialize, de::DeserializeOwned};

/// The encapsulation header of a CDR little-endian payload (RTPS 9.4.2.12 `CDR_LE`, no options).
const CDR_LE: [u8; 4] = [0x00, 0x01, 0x00, 0x00];

/// The datagram of `m`: its serialized payload as a DDS topic carries it (CDR aligns relative
/// to the body, so the body is written straight after the header).
pub fn encode<M: Serialize>(m: &M) -> Vec<u8> {
    let mut bytes = Vec::with_capacity(64);
    bytes.extend_from_slice(&CDR_LE);
    cdr_encoding::to_writer::<M, LittleEndian, _>(&mut bytes, m)
        .expect("a message always serializes as CDR");
    bytes
}

/// The message in `datagram`; an error says what was wrong.
pub fn decode<M: DeserializeOwned>(datagram: &[u8]) -> Result<M> {
    let body = datagram
        .strip_prefix(&CDR_LE)
        .ok_or_else(|| anyhow!("not a CDR little-endian payload ({} bytes)", datagram.len()))?;
    let (m, _) = cdr_encoding::from_bytes::<M, LittleEndian>(body)
        .map_err(|e| anyhow!("undecodable ({} bytes): {e}", datagram.len()))?;
    Ok(m)
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use evoswarm_msgs as msg;

    pub(crate) fn perception() -> msg::Perception {
        msg::Perception {
            // A frame name whose length makes the body's next field need padding.
            header: evoswarm_msgs::standard::Header {
                frame_id: "robot_0/base_link".into(),
                ..Default::default()
            },
            cycle: 7,
            ir: [1, 2, 3, 4, 5, 6, 255],
            collisions: 1,
            neighbours: vec![3, 1, 4],
            heard: vec![9],
            ..msg::Perception::default()
        }
    }

    #[test]
    fn a_datagram_is_the_topics_serialized_payload() {
        let p = perception();
        let d = encode(&p);
        assert_eq!(&d[..4], &CDR_LE);
        // The body is what rustdds's serializer writes for the topic.
        let body = cdr_encoding::to_vec::<msg::Perception, LittleEndian>(&p).unwrap();
        assert_eq!(&d[4..], &body[..]);
        assert_eq!(decode::<msg::Perception>(&d).unwrap(), p);
        // Cut, or without the header: refused, not misread.
        assert!(decode::<msg::Perception>(&d[..d.len() - 3]).is_err());
        assert!(decode::<msg::Perception>(&d[4..]).is_err());
        let e = decode::<msg::Operation>(&[0, 1, 0, 0, 9]).unwrap_err();
        assert!(format!("{e:#}").contains("undecodable (5 bytes)"), "{e:#}");
    }
}
