//! What the page, the server and the sources share: the [`Shared`] state (the scene, the mode,
//! the controls), the pace of a played source, and the [`ViewSink`] an embedded run feeds.

use super::scene::Scene;
use crate::protocol::wire::Sink;
use crate::protocol::wire::Wire;
use serde::{Deserialize, Serialize};
use std::sync::{Arc, Condvar, Mutex};
use std::time::{Duration, Instant};

/// Frames pushed to a page per second at most.
pub const FRAMES_PER_S: f64 = 10.0;

/// Where the view's picture comes from.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Mode {
    /// A distributed swarm, live: nothing to control.
    Live,
    /// An embedded run, live: pause, single step, speed.
    Embedded,
    /// A recording or a results folder: pause, single step, speed, and the time slider.
    Replay,
}

/// What the page's controls set.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Control {
    pub paused: bool,
    /// Cycles to run while paused ("step").
    pub steps: u64,
    /// Real time × `speed` (one cycle per cycle period at 1); 0: as fast as it goes.
    pub speed: f64,
    /// Replay: the cycle to jump to.
    pub seek: Option<u64>,
    /// Replay: the last cycle of the recording (the slider's end).
    pub end: u64,
    /// The source has finished.
    pub finished: bool,
}

/// A control request from the page (`POST /api/control`).
#[derive(Clone, Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ControlRequest {
    pub pause: Option<bool>,
    pub step: Option<u64>,
    pub speed: Option<f64>,
    pub seek: Option<u64>,
}

/// What the server, the page and the source share.
pub struct Shared {
    pub mode: Mode,
    pub title: String,
    /// What the page says about the source beside its title (empty: nothing).
    pub note: String,
    pub scene: Mutex<Scene>,
    pub control: Mutex<Control>,
    /// Wakes a paused source when the control changes.
    pub wake: Condvar,
    /// Bumped whenever the scene changed: the push channel sends a frame then.
    pub version: tokio::sync::watch::Sender<u64>,
}

impl Shared {
    pub fn new(mode: Mode, title: String, note: String, scene: Scene, speed: f64) -> Arc<Shared> {
        Arc::new(Shared {
            mode,
            title,
            note,
            scene: Mutex::new(scene),
            control: Mutex::new(Control {
                paused: false,
                steps: 0,
                speed,
                seek: None,
                end: 0,
                finished: false,
            }),
            wake: Condvar::new(),
            version: tokio::sync::watch::channel(0).0,
        })
    }

    /// Applies `f` to the scene and tells the push channel.
    pub fn update(&self, f: impl FnOnce(&mut Scene)) {
        f(&mut self.scene.lock().unwrap_or_else(|e| e.into_inner()));
        self.version.send_modify(|v| *v += 1);
    }

    pub fn control(&self) -> std::sync::MutexGuard<'_, Control> {
        self.control.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// Takes a request from the page; an error names the value out of range.
    pub fn request(&self, r: &ControlRequest) -> Result<(), String> {
        if let Some(s) = r.speed {
            check_speed(s)?;
        }
        if r.seek.is_some() && self.mode != Mode::Replay {
            return Err("seek: only a recording or a results folder has a time slider".into());
        }
        if (r.pause.is_some() || r.step.is_some()) && self.mode == Mode::Live {
            return Err("a live swarm cannot be paused from its view".into());
        }
        let mut c = self.control();
        if let Some(p) = r.pause {
            c.paused = p;
        }
        if let Some(n) = r.step {
            c.paused = true;
            c.steps += n.min(1_000_000);
        }
        if let Some(s) = r.speed {
            c.speed = s;
        }
        if let Some(s) = r.seek {
            c.seek = Some(s.min(c.end));
        }
        drop(c);
        self.wake.notify_all();
        self.version.send_modify(|v| *v += 1);
        Ok(())
    }
}

/// A speed (real time × speed; 0: as fast as it goes), or the error that names the range.
pub fn check_speed(s: f64) -> Result<(), String> {
    if s.is_finite() && (0.0..=10_000.0).contains(&s) {
        Ok(())
    } else {
        Err(format!(
            "speed {s} is out of range (allowed: 0..=10000; 0: as fast as it goes)"
        ))
    }
}

/// Says where the page of `what` is.
pub fn announce(url: &str, what: &str) {
    println!("evoswarm view of {what}: open {url}");
}

/// Paces a source by the page's controls: one cycle per `period / speed`, waiting while
/// paused unless steps are asked for.
pub struct Pace {
    period: Duration,
    /// The cycle and instant the current stretch of steady speed began.
    since: Option<(u64, Instant, f64)>,
}

impl Pace {
    pub fn new(period_ms: f64) -> Pace {
        Pace {
            period: Duration::from_secs_f64(period_ms.max(0.0) / 1000.0),
            since: None,
        }
    }

    /// Waits until cycle `cycle` may be shown (a seek in a replay, which the caller handles,
    /// ends the wait at once).
    pub fn wait(&mut self, shared: &Shared, cycle: u64) {
        let mut c = shared.control();
        loop {
            if c.seek.is_some() {
                self.since = None;
                return;
            }
            if !c.paused {
                break;
            }
            if c.steps > 0 {
                c.steps -= 1;
                self.since = None;
                return;
            }
            self.since = None;
            c = shared
                .wake
                .wait_timeout(c, Duration::from_millis(200))
                .unwrap_or_else(|e| e.into_inner())
                .0;
        }
        let speed = c.speed;
        drop(c);
        if speed <= 0.0 {
            self.since = None;
            return;
        }
        let (c0, t0, s0) = *self.since.get_or_insert((cycle, Instant::now(), speed));
        if s0 != speed {
            self.since = Some((cycle, Instant::now(), speed));
            return;
        }
        let due = t0 + self.period.mul_f64(cycle.saturating_sub(c0) as f64 / speed);
        let now = Instant::now();
        if due > now {
            std::thread::sleep(due - now);
        }
    }
}

/// The embedded run's messages into the view: a [`Sink`] for [`crate::protocol::wire::Tap`] that
/// updates the scene after each cycle and then waits as the page's controls say.
pub struct ViewSink {
    pub shared: Arc<Shared>,
    pace: Pace,
}

impl ViewSink {
    pub fn new(shared: Arc<Shared>, period_ms: f64) -> ViewSink {
        ViewSink {
            shared,
            pace: Pace::new(period_ms),
        }
    }
}

impl Sink for ViewSink {
    fn put(&mut self, cycle: u64, _time_ns: u64, wires: &[Wire]) {
        self.shared.update(|s| {
            for w in wires {
                s.apply(w);
            }
            s.set_cycle(cycle);
        });
        self.pace.wait(&self.shared, cycle);
    }
    fn close(&mut self) {
        self.shared.control().finished = true;
        self.shared.version.send_modify(|v| *v += 1);
    }
}
