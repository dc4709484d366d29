//! `evoswarm view`: a web page that shows a swarm as it evolves, served on 127.0.0.1.
//!
//! ```text
//! source ──Wire──▶ Scene (scene.rs) ◀── HTTP/WebSocket server (axum) ──▶ page (web/, no build step)
//!   live swarm:  ros::listen::Listener, one more DDS participant        (no control)
//!   embedded:    protocol::wire::Tap<ViewSink>, paced at real time × k       (pause, step, speed)
//!   recording:   Player over a rosbag2 MCAP file or a results folder    (pause, step, speed, slider)
//! ```
//!
//! The page asks for `/api/frame` and then takes frames pushed on `/ws` (at most
//! [`shared::FRAMES_PER_S`] per second, only when something changed); a click on a robot asks
//! `/api/robot/<id>`; the buttons post to `/api/control`. Watching never changes a run: the
//! embedded source only reads the swarm after each cycle and waits between cycles.
//!
//! - [`shared`]: the state the page, the server and the sources share; [`scene`]: what the
//!   page draws, built from the messages; [`player`]: a finished run or a recording played
//!   with a time slider; [`server`]: HTTP and WebSocket; [`serve`]: `evoswarm view` and
//!   `replay` of a finished run (a live swarm's source is `crate::ros::tools::live_view`).
//!
//! May import: `results`, `protocol`, `swarm`, `util`.

pub mod player;
pub mod scene;
pub mod serve;
pub mod server;
pub mod shared;
