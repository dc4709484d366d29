//! Recordings: a rosbag2 folder with one MCAP file, as `ros2 bag record -s mcap` writes it, so
//! that `ros2 bag info`, `ros2 bag play` and Foxglove open it.
//!
//! ```text
//! <results folder>/rosbag2/
//!   metadata.yaml        rosbag2_bagfile_information (version 9): topics, types, QoS, counts
//!   rosbag2_0.mcap       profile ros2; a schema per type (encoding ros2msg: the .msg text and
//!                        its dependencies), a channel per topic (message encoding cdr), the
//!                        messages as DDS carried them, in zstd chunks
//! ```
//!
//! [`BagWriter`] writes as messages come ([`crate::protocol::wire::Sink`]); `metadata.yaml` is
//! written when it finishes (a recording cut short by a kill has no metadata and no MCAP
//! summary: `mcap recover` mends the file). [`read`] gives a recording's messages back as
//! [`Wire`] values, bounded by [`MAX_BAG_BYTES`].

use crate::protocol::wire::Sink;
use crate::protocol::wire::Wire;
use crate::util::io::write_atomic;
use anyhow::{Context, Result, bail};
use std::collections::BTreeMap;
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

/// The folder of a run's recording inside its results folder.
pub const BAG_DIR: &str = "rosbag2";
/// The largest recording [`read`] loads (it holds the whole file in memory).
pub const MAX_BAG_BYTES: u64 = 4 << 30;

/// A rosbag2 MCAP recording being written.
pub struct BagWriter {
    dir: PathBuf,
    file: String,
    mcap: mcap::Writer<BufWriter<File>>,
    schemas: BTreeMap<String, u16>,
    /// By topic: channel id, type, QoS, count.
    channels: BTreeMap<String, Channel>,
    first_ns: Option<u64>,
    last_ns: u64,
    /// The first write error (a [`Sink`] cannot return one): [`BagWriter::finish`] reports it.
    error: Option<anyhow::Error>,
}

struct Channel {
    id: u16,
    type_name: String,
    qos: String,
    count: u64,
}

/// What a finished recording holds.
#[derive(Clone, Debug, PartialEq)]
pub struct BagInfo {
    pub path: PathBuf,
    pub messages: u64,
    pub topics: usize,
    pub bytes: u64,
}

impl BagWriter {
    /// A new recording in folder `dir` (created; refused when it holds a recording already).
    pub fn create(dir: &Path) -> Result<BagWriter> {
        if dir.join("metadata.yaml").exists() {
            bail!(
                "{} holds a recording already (metadata.yaml); choose another folder",
                dir.display()
            );
        }
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
        let name = dir
            .file_name()
            .and_then(|n| n.to_str())
            .unwrap_or(BAG_DIR)
            .to_string();
        let file = format!("{name}_0.mcap");
        let path = dir.join(&file);
        let f = File::create(&path).with_context(|| format!("creating {}", path.display()))?;
        let mcap = mcap::WriteOptions::new()
            .profile("ros2")
            .library(concat!("evoswarm ", env!("CARGO_PKG_VERSION")))
            .compression(Some(mcap::Compression::Zstd))
            .create(BufWriter::new(f))
            .with_context(|| format!("starting {}", path.display()))?;
        Ok(BagWriter {
            dir: dir.to_path_buf(),
            file,
            mcap,
            schemas: BTreeMap::new(),
            channels: BTreeMap::new(),
            first_ns: None,
            last_ns: 0,
            error: None,
        })
    }

    /// Adds `w`, received (or, in an embedded run, published) at `log_time_ns`.
    pub fn write(&mut self, w: &Wire, log_time_ns: u64) -> Result<()> {
        if !self.channels.contains_key(&w.topic) {
            let ty = w.type_name();
            let schema = match self.schemas.get(&ty) {
                Some(&id) => id,
                None => {
                    let text = evoswarm_msgs::schema::ros2msg(&ty)
                        .with_context(|| format!("no message definition of {ty}"))?;
                    let id = self.mcap.add_schema(&ty, "ros2msg", text.as_bytes())?;
                    self.schemas.insert(ty.clone(), id);
                    id
                }
            };
            let qos = w.payload.topic().rosbag2_qos();
            let meta = BTreeMap::from([("offered_qos_profiles".to_string(), qos.clone())]);
            let id = self.mcap.add_channel(schema, &w.topic, "cdr", &meta)?;
            self.channels.insert(
                w.topic.clone(),
                Channel {
                    id,
                    type_name: ty,
                    qos,
                    count: 0,
                },
            );
        }
        let ch = self.channels.get_mut(&w.topic).expect("added above");
        let header = mcap::records::MessageHeader {
            channel_id: ch.id,
            sequence: ch.count as u32,
            log_time: log_time_ns,
            publish_time: log_time_ns,
        };
        self.mcap.write_to_known_channel(&header, &w.cdr())?;
        ch.count += 1;
        self.first_ns.get_or_insert(log_time_ns);
        self.last_ns = self.last_ns.max(log_time_ns);
        Ok(())
    }

    /// Closes the MCAP file and writes `metadata.yaml`.
    pub fn finish(mut self) -> Result<BagInfo> {
        if let Some(e) = self.error.take() {
            return Err(e.context(format!("recording into {}", self.dir.display())));
        }
        self.mcap.finish().context("finishing the MCAP file")?;
        let path = self.dir.join(&self.file);
        let bytes = std::fs::metadata(&path).map(|m| m.len()).unwrap_or(0);
        let messages: u64 = self.channels.values().map(|c| c.count).sum();
        let start = self.first_ns.unwrap_or(0);
        let duration = self.last_ns.saturating_sub(start);
        let topics = self
            .channels
            .iter()
            .map(|(name, c)| meta::TopicCount {
                topic_metadata: meta::Topic {
                    name: name.clone(),
                    r#type: c.type_name.clone(),
                    serialization_format: "cdr",
                    offered_qos_profiles: c.qos.clone(),
                    type_description_hash: "",
                },
                message_count: c.count,
            })
            .collect();
        let info = meta::Info {
            version: 9,
            storage_identifier: "mcap",
            duration: meta::Duration {
                nanoseconds: duration,
            },
            starting_time: meta::Start {
                nanoseconds_since_epoch: start,
            },
            message_count: messages,
            topics_with_message_count: topics,
            compression_format: "",
            compression_mode: "",
            relative_file_paths: vec![self.file.clone()],
            files: vec![meta::File {
                path: self.file.clone(),
                starting_time: meta::Start {
                    nanoseconds_since_epoch: start,
                },
                duration: meta::Duration {
                    nanoseconds: duration,
                },
                message_count: messages,
            }],
            custom_data: None,
            ros_distro: "jazzy",
        };
        let yaml = serde_yaml_ng::to_string(&meta::Metadata {
            rosbag2_bagfile_information: info,
        })
        .context("writing metadata.yaml")?;
        write_atomic(&self.dir.join("metadata.yaml"), yaml.as_bytes())?;
        Ok(BagInfo {
            path,
            messages,
            topics: self.channels.len(),
            bytes,
        })
    }
}

/// `metadata.yaml` as rosbag2 (version 9) writes it.
mod meta {
    use serde::Serialize;

    #[derive(Serialize)]
    pub struct Metadata {
        pub rosbag2_bagfile_information: Info,
    }

    #[derive(Serialize)]
    pub struct Info {
        pub version: u32,
        pub storage_identifier: &'static str,
        pub duration: Duration,
        pub starting_time: Start,
        pub message_count: u64,
        pub topics_with_message_count: Vec<TopicCount>,
        pub compression_format: &'static str,
        pub compression_mode: &'static str,
        pub relative_file_paths: Vec<String>,
        pub files: Vec<File>,
        pub custom_data: Option<()>,
        pub ros_distro: &'static str,
    }

    #[derive(Serialize)]
    pub struct Duration {
        pub nanoseconds: u64,
    }

    #[derive(Serialize)]
    pub struct Start {
        pub nanoseconds_since_epoch: u64,
    }

    #[derive(Serialize)]
    pub struct TopicCount {
        pub topic_metadata: Topic,
        pub message_count: u64,
    }

    #[derive(Serialize)]
    pub struct Topic {
        pub name: String,
        pub r#type: String,
        pub serialization_format: &'static str,
        /// A YAML list of one QoS profile, as a string.
        pub offered_qos_profiles: String,
        pub type_description_hash: &'static str,
    }

    #[derive(Serialize)]
    pub struct File {
        pub path: String,
        pub starting_time: Start,
        pub duration: Duration,
        pub message_count: u64,
    }
}

/// A [`BagWriter`] as the sink of a [`crate::protocol::wire::Tap`]: the embedded run's messages at
/// their simulated times. It keeps the first error for [`BagWriter::finish`].
impl Sink for BagWriter {
    fn put(&mut self, _cycle: u64, time_ns: u64, wires: &[Wire]) {
        if self.error.is_some() {
            return;
        }
        for w in wires {
            if let Err(e) = self.write(w, time_ns) {
                self.error = Some(e);
                return;
            }
        }
    }
}

/// The MCAP file of a recording: `path` itself, or the one `.mcap` file in folder `path`.
pub fn mcap_file(path: &Path) -> Result<PathBuf> {
    if !path.is_dir() {
        return Ok(path.to_path_buf());
    }
    let dir = if path.join(BAG_DIR).is_dir() {
        path.join(BAG_DIR)
    } else {
        path.to_path_buf()
    };
    let mut found: Vec<PathBuf> = std::fs::read_dir(&dir)
        .with_context(|| format!("reading {}", dir.display()))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|e| e == "mcap"))
        .collect();
    found.sort();
    match found.len() {
        1 => Ok(found.remove(0)),
        0 => bail!("{} holds no .mcap file", dir.display()),
        n => bail!(
            "{} holds {n} .mcap files (a split recording); give one of them",
            dir.display()
        ),
    }
}

/// A recording read back: its messages in log-time order, and what was skipped.
#[derive(Debug, Default)]
pub struct Recording {
    /// (log time ns, message).
    pub messages: Vec<(u64, Wire)>,
    /// Messages on topics that are not the swarm's, or that did not decode: counted, left out.
    pub skipped: u64,
}

/// Every message of the recording at `path` (a `.mcap` file, a rosbag2 folder, or a results
/// folder with one).
pub fn read(path: &Path) -> Result<Recording> {
    let file = mcap_file(path)?;
    let len = std::fs::metadata(&file)
        .with_context(|| format!("reading {}", file.display()))?
        .len();
    if len > MAX_BAG_BYTES {
        bail!(
            "{} is {len} bytes, over the {MAX_BAG_BYTES} bytes a recording may have to be read \
             whole",
            file.display()
        );
    }
    let bytes = std::fs::read(&file).with_context(|| format!("reading {}", file.display()))?;
    let mut rec = Recording::default();
    for m in mcap::MessageStream::new(&bytes)
        .with_context(|| format!("{} is not an MCAP file", file.display()))?
    {
        let m = m.with_context(|| format!("reading {}", file.display()))?;
        let ty = m
            .channel
            .schema
            .as_ref()
            .map(|s| s.name.clone())
            .unwrap_or_default();
        match Wire::decode(&m.channel.topic, &ty, &m.data) {
            Ok(w) => rec.messages.push((m.log_time, w)),
            Err(_) => rec.skipped += 1,
        }
    }
    rec.messages.sort_by_key(|(t, _)| *t);
    Ok(rec)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::protocol::wire::Payload;
    use evoswarm_msgs::standard as std_msg;

    #[test]
    fn a_recording_reads_back_as_written() {
        let dir = tempfile::tempdir().unwrap();
        let bag = dir.path().join(BAG_DIR);
        let mut w = BagWriter::create(&bag).unwrap();
        let msgs: Vec<Wire> = (0..50u64)
            .map(|c| {
                if c % 2 == 0 {
                    Wire::new(
                        None,
                        Payload::Clock(std_msg::Clock {
                            clock: evoswarm_msgs::Time::of_cycle(c, 11_000_000),
                        }),
                    )
                } else {
                    Wire::new(
                        Some(c as u32 % 3),
                        Payload::Operation(evoswarm_msgs::Operation {
                            robot: c as u32 % 3,
                            cycle: c,
                            ..Default::default()
                        }),
                    )
                }
            })
            .collect();
        for (i, m) in msgs.iter().enumerate() {
            w.write(m, i as u64 * 1000).unwrap();
        }
        let info = w.finish().unwrap();
        assert_eq!(info.messages, 50);
        assert_eq!(info.topics, 4);
        let meta = std::fs::read_to_string(bag.join("metadata.yaml")).unwrap();
        let v: serde_yaml_ng::Value = serde_yaml_ng::from_str(&meta).unwrap();
        let b = &v["rosbag2_bagfile_information"];
        assert_eq!(b["message_count"].as_u64(), Some(50));
        assert_eq!(b["storage_identifier"], "mcap");
        assert_eq!(b["relative_file_paths"][0], "rosbag2_0.mcap");
        assert_eq!(b["duration"]["nanoseconds"].as_u64(), Some(49_000));
        let qos = b["topics_with_message_count"][0]["topic_metadata"]["offered_qos_profiles"]
            .as_str()
            .unwrap();
        let q: serde_yaml_ng::Value = serde_yaml_ng::from_str(qos).unwrap();
        assert!(q[0]["depth"].as_u64().is_some(), "{qos}");
        // Read back from the results folder, the bag folder or the file.
        for p in [dir.path().to_path_buf(), bag.clone(), info.path.clone()] {
            let r = read(&p).unwrap();
            assert_eq!(r.skipped, 0);
            let back: Vec<Wire> = r.messages.into_iter().map(|(_, w)| w).collect();
            assert_eq!(back, msgs);
        }
        let e = BagWriter::create(&bag).err().unwrap();
        assert!(e.to_string().contains("holds a recording already"), "{e}");
    }
}
