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
//! [`BagWriter`] writes as messages come ([`crate::protocol::wire::Sink`]), in whole chunks: a
//! chunk is built in memory and goes to the file in one piece when it holds [`CHUNK_BYTES`] or
//! [`CHUNK_NS`] of log time (one second of the run), and `metadata.yaml` is written at the
//! start, at each new topic, and after a chunk when it is a second old. A recording cut by a kill therefore holds every chunk but
//! the one being built, in order, and names its topics: [`read`] (and so the view and
//! `replay`) takes it up to its last whole chunk and says that it was cut, and [`recover`]
//! (`evoswarm bag recover`) rewrites it whole, with its summary, index and metadata.
//! [`read`] gives a recording's messages back as [`Wire`] values, bounded by
//! [`MAX_BAG_BYTES`].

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
/// A chunk goes to the file once it holds this many bytes (uncompressed)...
pub const CHUNK_BYTES: u64 = 1 << 20;
/// ... or this much log time: one second of the run (about 91 cycles of 11 ms), so that a kill
/// loses at most that much.
pub const CHUNK_NS: u64 = 1_000_000_000;
/// `metadata.yaml` is refreshed after a chunk when it is older than this (wall time): written
/// after every chunk, its YAML took about 6 % of a `run --record`'s time (perf samples).
pub const METADATA_EVERY: std::time::Duration = std::time::Duration::from_secs(1);

/// A rosbag2 MCAP recording being written.
pub struct BagWriter {
    dir: PathBuf,
    /// The MCAP file's name in `dir`, as `metadata.yaml` names it.
    file: String,
    /// Where the MCAP bytes go until [`BagWriter::finish`]: `dir/file`, or a temporary file
    /// that `finish` renames to it (a recording being recovered).
    path: PathBuf,
    mcap: mcap::Writer<BufWriter<File>>,
    schemas: BTreeMap<String, u16>,
    /// By topic: channel id, type, QoS, count.
    channels: BTreeMap<String, Channel>,
    first_ns: Option<u64>,
    last_ns: u64,
    /// The log time of the first message of the chunk being built.
    chunk_ns: Option<u64>,
    /// When `metadata.yaml` was last written (it is refreshed at most every [`METADATA_EVERY`]).
    metadata_at: std::time::Instant,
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
        BagWriter::open(dir, file, path)
    }

    /// A recording in folder `dir` whose MCAP file `file` is written at `path` until
    /// [`BagWriter::finish`] puts it in place; `metadata.yaml` is written from the start.
    fn open(dir: &Path, file: String, path: PathBuf) -> Result<BagWriter> {
        let f = File::create(&path).with_context(|| format!("creating {}", path.display()))?;
        // Without seeking, the writer builds each chunk in memory and writes it whole: no
        // chunk header waits on the disk for the length it will only know at the chunk's end.
        let mut mcap = mcap::WriteOptions::new()
            .profile("ros2")
            .library(concat!("evoswarm ", env!("CARGO_PKG_VERSION")))
            .compression(Some(mcap::Compression::Zstd))
            .use_chunks(true)
            .disable_seeking(true)
            .chunk_size(Some(CHUNK_BYTES))
            .create(BufWriter::new(f))
            .with_context(|| format!("starting {}", path.display()))?;
        // The header on the disk now: a cut file is an MCAP file from the start.
        mcap.flush()
            .with_context(|| format!("starting {}", path.display()))?;
        let mut bag = BagWriter {
            dir: dir.to_path_buf(),
            file,
            path,
            mcap,
            schemas: BTreeMap::new(),
            channels: BTreeMap::new(),
            first_ns: None,
            last_ns: 0,
            chunk_ns: None,
            metadata_at: std::time::Instant::now(),
            error: None,
        };
        bag.write_metadata()?;
        Ok(bag)
    }

    /// Adds `w`, received (or, in an embedded run, published) at `log_time_ns`.
    pub fn write(&mut self, w: &Wire, log_time_ns: u64) -> Result<()> {
        if !self.channels.contains_key(&w.topic) {
            let ty = w.type_name();
            let text = evoswarm_msgs::schema::ros2msg(&ty)
                .with_context(|| format!("no message definition of {ty}"))?;
            let qos = w.payload.topic().rosbag2_qos();
            self.add_channel(&w.topic, &ty, text.as_bytes(), &qos)?;
        }
        self.write_raw(&w.topic, log_time_ns, log_time_ns, &w.cdr())
    }

    /// The channel of `topic` (type `ty`, its `ros2msg` schema `schema`, the rosbag2 QoS of its
    /// writer), added to the file.
    fn add_channel(&mut self, topic: &str, ty: &str, schema: &[u8], qos: &str) -> Result<()> {
        let schema = match self.schemas.get(ty) {
            Some(&id) => id,
            None => {
                let id = self.mcap.add_schema(ty, "ros2msg", schema)?;
                self.schemas.insert(ty.to_string(), id);
                id
            }
        };
        let meta = BTreeMap::from([("offered_qos_profiles".to_string(), qos.to_string())]);
        let id = self.mcap.add_channel(schema, topic, "cdr", &meta)?;
        let channel = Channel {
            id,
            type_name: ty.to_string(),
            qos: qos.to_string(),
            count: 0,
        };
        self.channels.insert(topic.to_string(), channel);
        // A cut recording names every topic it began.
        self.write_metadata()
    }

    /// Adds a message of a channel added before, as its serialized payload; ends the chunk
    /// once it spans [`CHUNK_NS`] of log time.
    fn write_raw(&mut self, topic: &str, log_ns: u64, publish_ns: u64, data: &[u8]) -> Result<()> {
        if self
            .chunk_ns
            .is_some_and(|t| log_ns.saturating_sub(t) >= CHUNK_NS)
        {
            self.end_chunk()?;
        }
        let ch = self.channels.get_mut(topic).expect("added before");
        let header = mcap::records::MessageHeader {
            channel_id: ch.id,
            sequence: ch.count as u32,
            log_time: log_ns,
            publish_time: publish_ns,
        };
        self.mcap.write_to_known_channel(&header, data)?;
        ch.count += 1;
        self.first_ns.get_or_insert(log_ns);
        self.last_ns = self.last_ns.max(log_ns);
        self.chunk_ns.get_or_insert(log_ns);
        Ok(())
    }

    /// Writes the chunk being built to the file, whole, and `metadata.yaml` as of it when the
    /// last one is older than [`METADATA_EVERY`].
    fn end_chunk(&mut self) -> Result<()> {
        self.mcap
            .flush()
            .context("writing a chunk of the MCAP file")?;
        self.chunk_ns = None;
        if self.metadata_at.elapsed() >= METADATA_EVERY {
            self.write_metadata()?;
        }
        Ok(())
    }

    /// Closes the MCAP file (its summary and index) and writes `metadata.yaml`.
    pub fn finish(mut self) -> Result<BagInfo> {
        if let Some(e) = self.error.take() {
            return Err(e.context(format!("recording into {}", self.dir.display())));
        }
        self.mcap.finish().context("finishing the MCAP file")?;
        let path = self.dir.join(&self.file);
        if self.path != path {
            std::fs::rename(&self.path, &path)
                .with_context(|| format!("replacing {}", path.display()))?;
        }
        self.write_metadata()?;
        Ok(BagInfo {
            bytes: std::fs::metadata(&path).map(|m| m.len()).unwrap_or(0),
            path,
            messages: self.messages(),
            topics: self.channels.len(),
        })
    }

    fn messages(&self) -> u64 {
        self.channels.values().map(|c| c.count).sum()
    }

    /// `metadata.yaml` as rosbag2 (version 9) writes it, for the messages written so far.
    fn write_metadata(&mut self) -> Result<()> {
        self.metadata_at = std::time::Instant::now();
        let messages = self.messages();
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
        let span = |nanoseconds| meta::Duration { nanoseconds };
        let at = |nanoseconds_since_epoch| meta::Start {
            nanoseconds_since_epoch,
        };
        let info = meta::Info {
            version: 9,
            storage_identifier: "mcap",
            duration: span(duration),
            starting_time: at(start),
            message_count: messages,
            topics_with_message_count: topics,
            compression_format: "",
            compression_mode: "",
            relative_file_paths: vec![self.file.clone()],
            files: vec![meta::File {
                path: self.file.clone(),
                starting_time: at(start),
                duration: span(duration),
                message_count: messages,
            }],
            custom_data: None,
            ros_distro: "jazzy",
        };
        let yaml = serde_yaml_ng::to_string(&meta::Metadata {
            rosbag2_bagfile_information: info,
        })
        .context("writing metadata.yaml")?;
        write_atomic(&self.dir.join("metadata.yaml"), yaml.as_bytes())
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
    /// Why the file ends before its summary (a recording cut by a kill): what is read is what
    /// it holds up to its last whole chunk. `None`: a whole recording.
    pub cut: Option<String>,
}

/// The bytes of the recording at `path`, bounded by [`MAX_BAG_BYTES`].
fn bytes_of(path: &Path) -> Result<(PathBuf, Vec<u8>)> {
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
    Ok((file, bytes))
}

/// The messages of an MCAP file as it streams, up to the first record that is not whole:
/// the messages, and why it ended early (`None`: it ended with its footer).
fn stream<'a>(file: &Path, bytes: &'a [u8]) -> Result<(Vec<mcap::Message<'a>>, Option<String>)> {
    let mut out = Vec::new();
    let messages = mcap::MessageStream::new(bytes)
        .with_context(|| format!("{} is not an MCAP file", file.display()))?;
    for m in messages {
        match m {
            Ok(m) => out.push(m),
            Err(e) => return Ok((out, Some(e.to_string()))),
        }
    }
    Ok((out, None))
}

/// Every message of the recording at `path` (a `.mcap` file, a rosbag2 folder, or a results
/// folder with one); a recording cut by a kill up to its last whole chunk ([`Recording::cut`]).
pub fn read(path: &Path) -> Result<Recording> {
    let (file, bytes) = bytes_of(path)?;
    let (messages, cut) = stream(&file, &bytes)?;
    let mut rec = Recording {
        cut,
        ..Recording::default()
    };
    for m in messages {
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

/// What [`recover`] did.
#[derive(Clone, Debug, PartialEq)]
pub struct Recovered {
    pub path: PathBuf,
    /// The messages kept (every message of every whole chunk).
    pub messages: u64,
    pub topics: usize,
    /// The newest `/clock` cycle among them (with the run's period `period_ms`).
    pub last_cycle: Option<u64>,
    /// Why the file had ended early; `None`: it was whole, and nothing was rewritten.
    pub cut: Option<String>,
}

/// Rewrites the recording at `path` that a kill cut short (`evoswarm bag recover`): every
/// message of its whole chunks, as they were (topics, types, QoS, times, payloads), into a
/// whole MCAP file with its summary and index, which replaces the cut one, and a
/// `metadata.yaml` that counts them. A whole recording is left as it is. `period_ms` (the
/// run's cycle period) turns the newest `/clock` into a cycle for the report.
pub fn recover(path: &Path, period_ms: f64) -> Result<Recovered> {
    let (file, bytes) = bytes_of(path)?;
    let (messages, cut) = stream(&file, &bytes)?;
    let period_ns = ((period_ms * 1e6) as u64).max(1);
    let last_cycle = messages
        .iter()
        .rev()
        .find(|m| m.channel.topic == "/clock")
        .and_then(|m| {
            let ty = m.channel.schema.as_ref().map(|s| s.name.clone())?;
            match Wire::decode(&m.channel.topic, &ty, &m.data).ok()?.payload {
                crate::protocol::wire::Payload::Clock(c) => Some(c.clock.cycle(period_ns)),
                _ => None,
            }
        });
    let mut channels = std::collections::BTreeSet::new();
    for m in &messages {
        channels.insert(m.channel.topic.clone());
    }
    let done = Recovered {
        path: file.clone(),
        messages: messages.len() as u64,
        topics: channels.len(),
        last_cycle,
        cut: cut.clone(),
    };
    if cut.is_none() {
        return Ok(done);
    }
    let dir = file.parent().unwrap_or(Path::new(".")).to_path_buf();
    let name = file
        .file_name()
        .and_then(|n| n.to_str())
        .unwrap_or_default()
        .to_string();
    let part = dir.join(format!(".{name}.recovering"));
    let mut w = BagWriter::open(&dir, name, part)?;
    for m in &messages {
        let ch = &m.channel;
        if !w.channels.contains_key(&ch.topic) {
            let (ty, text) = match &ch.schema {
                Some(s) => (s.name.clone(), s.data.to_vec()),
                None => (String::new(), Vec::new()),
            };
            let qos = ch
                .metadata
                .get("offered_qos_profiles")
                .cloned()
                .unwrap_or_default();
            w.add_channel(&ch.topic, &ty, &text, &qos)?;
        }
        w.write_raw(&ch.topic, m.log_time, m.publish_time, &m.data)?;
    }
    w.finish()?;
    Ok(done)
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

    fn clock(c: u64) -> Wire {
        Wire::new(
            None,
            Payload::Clock(std_msg::Clock {
                clock: evoswarm_msgs::Time::of_cycle(c, 11_000_000),
            }),
        )
    }

    /// A kill (the writer forgotten, as a SIGKILL leaves it: no finish, its buffers lost)
    /// leaves every whole chunk readable in order, `metadata.yaml` naming the topics, and a
    /// lost tail of at most one chunk's second of log time; `recover` rewrites the file whole
    /// with those messages (issue 32).
    #[test]
    fn a_cut_recording_reads_up_to_its_last_whole_chunk_and_recovers_whole() {
        let dir = tempfile::tempdir().unwrap();
        let bag = dir.path().join(BAG_DIR);
        let mut w = BagWriter::create(&bag).unwrap();
        let sent: Vec<Wire> = (1..=3000).map(clock).collect();
        // 11 ms of log time per message: 33 s, about 34 chunks.
        for (c, m) in sent.iter().enumerate() {
            w.write(m, c as u64 * 11_000_000).unwrap();
        }
        std::mem::forget(w);
        let meta = std::fs::read_to_string(bag.join("metadata.yaml")).unwrap();
        let v: serde_yaml_ng::Value = serde_yaml_ng::from_str(&meta).unwrap();
        let b = &v["rosbag2_bagfile_information"];
        assert_eq!(
            b["topics_with_message_count"][0]["topic_metadata"]["name"],
            "/clock"
        );
        let r = read(&bag).unwrap();
        assert!(r.cut.is_some());
        let kept: Vec<Wire> = r.messages.iter().map(|(_, w)| w.clone()).collect();
        assert_eq!(kept[..], sent[..kept.len()]);
        // At most one second of the run (91 messages here) is lost.
        assert!(kept.len() >= sent.len() - 91, "{} kept", kept.len());
        // Refreshed at most once a second: it counts no more than the file holds.
        assert!(b["message_count"].as_u64().unwrap() <= kept.len() as u64);
        // Cut anywhere, the file still reads up to its last whole chunk.
        let file = mcap_file(&bag).unwrap();
        let whole = std::fs::read(&file).unwrap();
        for cut_at in [whole.len() - 1, whole.len() / 2, whole.len() / 7, 40] {
            let f = dir.path().join("cut.mcap");
            std::fs::write(&f, &whole[..cut_at]).unwrap();
            let r = read(&f).unwrap();
            assert!(r.cut.is_some(), "cut at {cut_at}");
            let n = r.messages.len();
            assert_eq!(
                r.messages.into_iter().map(|(_, w)| w).collect::<Vec<_>>()[..],
                kept[..n]
            );
        }
        let done = recover(&bag, 11.0).unwrap();
        assert_eq!(done.messages, kept.len() as u64);
        assert_eq!(done.last_cycle, Some(kept.len() as u64));
        assert!(done.cut.is_some());
        let r = read(&bag).unwrap();
        assert_eq!(r.cut, None);
        assert_eq!(r.messages.len(), kept.len());
        let meta = std::fs::read_to_string(bag.join("metadata.yaml")).unwrap();
        assert!(
            meta.contains("rosbag2_0.mcap") && !meta.contains("recovering"),
            "{meta}"
        );
        assert!(!bag.join(".rosbag2_0.mcap.recovering").exists());
        // A whole recording is left alone.
        assert_eq!(recover(&bag, 11.0).unwrap().cut, None);
    }
}
