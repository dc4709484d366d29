//! `evoswarm view` and `evoswarm replay`: which source feeds the page, and the page's address.

use super::player::{Timeline, play};
use super::scene::Scene;
use super::server;
use super::shared::{Mode, Shared, announce, check_speed};
use crate::swarm::config::Layers;
use crate::swarm::config::RunConfig;
use anyhow::{Context, Result, bail};
use std::net::TcpListener;
use std::os::fd::FromRawFd;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// Where the page is served.
#[derive(clap::Args, Clone, Debug)]
pub struct ServeArgs {
    /// Port of the page (0: a free one; the URL is printed).
    #[arg(long, default_value_t = 8080)]
    pub port: u16,
    /// Address of the page (127.0.0.1: only this machine).
    #[arg(long, default_value = "127.0.0.1")]
    pub address: String,
    /// Serve on this inherited listening socket instead (`evoswarm launch --view` binds it
    /// on the host before entering the swarm's network namespace).
    #[arg(long, hide = true)]
    pub listen_fd: Option<i32>,
}

impl ServeArgs {
    /// The listening socket, and the page's URL.
    pub fn listener(&self) -> Result<(TcpListener, String)> {
        let l = match self.listen_fd {
            // SAFETY: the launcher passes a listening TCP socket it opened and left open
            // for this process; nothing else here owns that descriptor.
            Some(fd) => {
                let l = unsafe { TcpListener::from_raw_fd(fd) };
                l.set_nonblocking(true)?;
                l
            }
            None => server::bind(&self.address, self.port)?,
        };
        let url = server::url(&l);
        Ok((l, url))
    }
}

/// The results folder a recording path belongs to (for its `config.toml`), if any.
fn results_folder(path: &Path) -> Option<PathBuf> {
    let mut p = Some(path);
    while let Some(d) = p {
        if d.join("config.toml").is_file() {
            return Some(d.to_path_buf());
        }
        p = d.parent().filter(|q| !q.as_os_str().is_empty());
    }
    None
}

/// The configuration of a finished run at `path`: its results folder's `config.toml`, else
/// `layers`.
pub fn config_of(path: &Path, layers: &Layers) -> Result<RunConfig> {
    match results_folder(path) {
        Some(d) => RunConfig::read(&d.join("config.toml")),
        None => layers.build(),
    }
}

/// A finished run at `path` as the player's timeline: a recording (one cut by a kill up to its
/// last whole chunk, with a note that says so) or a results folder without one; `period_ms` is
/// the run's cycle period.
pub fn timeline(path: &Path, period: f64) -> Result<Timeline> {
    Ok(match crate::results::bag::mcap_file(path) {
        Ok(f) if f.is_file() => {
            let rec = crate::results::bag::read(&f)?;
            if rec.skipped > 0 {
                eprintln!(
                    "{}: {} messages not of the swarm, left out",
                    f.display(),
                    rec.skipped
                );
            }
            let cut = rec.cut.is_some();
            let mut t = Timeline::of_recording(rec, period);
            if cut {
                t.note = Some(format!(
                    "this recording was cut short (a kill?): shown up to its last whole chunk, \
                     cycle {}; `evoswarm bag recover {}` rewrites it whole",
                    t.end(),
                    path.display()
                ));
            }
            t
        }
        _ if path.is_dir() => Timeline::of_folder(path).with_context(|| {
            format!(
                "{} is neither a recording nor a results folder",
                path.display()
            )
        })?,
        Err(e) => return Err(e),
        Ok(f) => bail!("{}: not a file", f.display()),
    })
}

/// `evoswarm view DIR` / `evoswarm replay FILE`: a recording or a results folder, with the
/// time slider, until Ctrl-C.
pub fn replay_view(path: &Path, layers: &Layers, serve: &ServeArgs, speed: f64) -> Result<()> {
    if !path.exists() {
        bail!("{}: no such file or folder", path.display());
    }
    check_speed(speed).map_err(|e| anyhow::anyhow!("--{e}"))?;
    let cfg = config_of(path, layers)?;
    let period = cfg.distributed.period_ms;
    let timeline = timeline(path, period)?;
    let robots = timeline.robots.max(1);
    let arena = cfg.arena.clone();
    let fresh = move || Scene::new(&arena, robots, period);
    let note = timeline.note.clone().unwrap_or_default();
    if !note.is_empty() {
        eprintln!("{}: {note}", path.display());
    }
    let title = format!("{}", path.display());
    let shared = Shared::new(Mode::Replay, title, note, fresh(), speed);
    let (l, url) = serve.listener()?;
    server::spawn(l, Arc::clone(&shared))?;
    announce(&url, &path.display().to_string());
    play(shared, timeline, fresh, period);
    Ok(())
}
