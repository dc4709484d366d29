//! The message decoders: any CDR payload as each message a node receives (perception and genome
//! offer at a robot, operation and status at the arena; the standard-interface body's Range,
//! BodyEvents and Neighbours at a robot, Twist at the arena), then the node's conversion into the
//! model's types, which refuses what is malformed. Never a panic; a decoded message encodes and
//! decodes to the same bytes again.
#![no_main]

use byteorder::LittleEndian;
use evoswarm::protocol::convert;
use evoswarm_msgs as msg;
use libfuzzer_sys::fuzz_target;
use serde::{Serialize, de::DeserializeOwned};

/// Decodes `data` as `T`; if it decodes, checks the re-encoding and returns it.
fn decode<T: Serialize + DeserializeOwned>(data: &[u8]) -> Option<T> {
    let (m, _) = cdr_encoding::from_bytes::<T, LittleEndian>(data).ok()?;
    let bytes = cdr_encoding::to_vec::<T, LittleEndian>(&m).expect("a decoded message encodes");
    let (again, _) = cdr_encoding::from_bytes::<T, LittleEndian>(&bytes).expect("and decodes");
    let twice = cdr_encoding::to_vec::<T, LittleEndian>(&again).expect("and encodes");
    assert_eq!(bytes, twice);
    Some(m)
}

fuzz_target!(|data: &[u8]| {
    let Some((&kind, data)) = data.split_first() else {
        return;
    };
    match kind % 8 {
        0 => {
            if let Some(p) = decode::<msg::Perception>(data) {
                let _ = convert::perception(&p);
            }
        }
        1 => {
            if let Some(o) = decode::<msg::Operation>(data) {
                let _ = convert::action(&o);
            }
        }
        2 => {
            if let Some(m) = decode::<msg::GenomeOffer>(data)
                && let Ok(o) = convert::offer(&m)
            {
                assert!(o.genome.check_bounds().is_ok());
            }
        }
        3 => {
            if let Some(s) = decode::<msg::RobotStatus>(data) {
                let _ = convert::report(&s);
            }
        }
        4 => {
            use evoswarm::ros::standard;
            if let Some(r) = decode::<msg::standard::Range>(data)
                && let Some(k) = standard::sensor_of_frame(&r.header.frame_id)
            {
                let _ = standard::reading(k, r.range, 13.0);
            }
        }
        5 => {
            if let Some(t) = decode::<msg::standard::Twist>(data) {
                let _ = evoswarm::ros::standard::operation_of_twist(0, &t, 0.011);
            }
        }
        6 => {
            let _ = decode::<msg::BodyEvents>(data);
        }
        _ => {
            let _ = decode::<msg::Neighbours>(data);
        }
    }
});
