//! `evoswarm launch`: a distributed swarm on this machine: one `arena_node` and N `robot_node`
//! processes, each logging to its own file under `<out>/logs/`, all stopped together on
//! Ctrl-C or SIGTERM (and, through `PR_SET_PDEATHSIG`, when the launcher itself dies).
//!
//! Network: by default the swarm runs in a private network namespace of its own
//! (`unshare -rn`, no root needed where user namespaces are enabled), whose loopback gets
//! multicast for DDS discovery. Nothing changes on the host's network and no datagram
//! leaves the namespace. `--netns host` runs on the host's own network instead (discovery on
//! 127.0.0.1; with more than 12 processes the host's `lo` needs multicast, see docs/PROTOCOL.md).
//!
//! A swarm over several hosts: each host launches its part, `--robot-ids FIRST..LAST`, with the
//! same configuration and domain on the hosts' network (`--netns host`,
//! `distributed.discovery = "subnet"`, `distributed.networks`); one of them also runs the arena,
//! the others give `--no-arena` and end when their robots do (the arena ends the run).
//!
//! ```text
//! evoswarm launch …                       (host)
//!   └ exec unshare -rn sh -c 'ip link set lo up multicast on; ip route add 224.0.0.0/4 dev lo;
//!        exec evoswarm launch …'          (same process, now in its namespace)
//!       ├ arena_node --config <out>/logs/launch.toml --out <out>
//!       └ robot_node --robot i --config <out>/logs/launch.toml --ros-args -r __ns:=/robot_i
//! ```

use crate::swarm::config::Layers;
use crate::swarm::config::RunConfig;
use anyhow::{Context, Result, anyhow, bail};
use std::os::unix::process::CommandExt as _;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Duration;
use tokio::process::Child;

/// Where the swarm's processes talk.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum NetNs {
    /// A private network namespace with a multicast loopback (the default).
    Private,
    /// The host's network (discovery still on 127.0.0.1 unless distributed.discovery=subnet).
    Host,
}

/// The shell commands that give a fresh network namespace a loopback with multicast (DDS
/// discovery needs it for more than 12 processes on one host).
pub const NETNS_SETUP: &str = "ip link set lo up multicast on && ip route add 224.0.0.0/4 dev lo";

/// Set in the environment of the launcher once it runs inside its private namespace.
const INSIDE: &str = "EVOSWARM_NETNS_INSIDE";

#[derive(Clone, Debug)]
pub struct LaunchOptions {
    pub layers: Layers,
    pub out: Option<PathBuf>,
    pub quiet: bool,
    pub netns: NetNs,
    pub domain: Option<u16>,
    /// Folder of the `arena_node` and `robot_node` binaries (default: next to this one).
    pub bin_dir: Option<PathBuf>,
    /// Continue the interrupted run in this folder from its newest checkpoint.
    pub resume: Option<PathBuf>,
    /// Only these robots (first, last; inclusive) are started here; `None`: all.
    pub robot_ids: Option<(u32, u32)>,
    /// Whether the arena runs here (a part of a swarm on another host: `false`).
    pub arena: bool,
    /// `--view`: where the web view's page is served (on the host, whatever `netns`).
    pub view: Option<crate::view::serve::ServeArgs>,
    /// `--record`: every topic into `<out>/rosbag2`.
    pub record: bool,
    /// `--secure`: DDS Security with this keystore's enclaves; `Some(None)`: a new keystore
    /// in `<out>/keystore`.
    pub secure: Option<Option<PathBuf>>,
}

/// Set in the environment of the launcher inside its namespace: the descriptor of the view's
/// listening socket, bound on the host before the launcher entered the namespace.
const VIEW_FD: &str = "EVOSWARM_VIEW_FD";

/// The view's listening socket as a descriptor that child processes inherit: bound here (and
/// its URL printed), or the one the launcher bound before it entered its namespace.
fn view_socket(serve: &crate::view::serve::ServeArgs) -> Result<i32> {
    use std::os::fd::IntoRawFd;
    if let Some(fd) = std::env::var(VIEW_FD).ok().and_then(|v| v.parse().ok()) {
        return Ok(fd);
    }
    let (l, url) = serve.listener()?;
    crate::view::shared::announce(&url, "the swarm");
    let fd = l.into_raw_fd();
    // Inherited by the re-executed launcher and by the view process.
    // SAFETY: `fd` is the socket just taken out of `l`, open and owned by this process.
    if unsafe { libc::fcntl(fd, libc::F_SETFD, 0) } != 0 {
        bail!(
            "keeping the view's socket open for the view process: {}",
            std::io::Error::last_os_error()
        );
    }
    Ok(fd)
}

/// `FIRST..LAST` (inclusive), as `--robot-ids` takes it.
pub fn parse_ids(s: &str) -> std::result::Result<(u32, u32), String> {
    let bad = || format!("{s:?} is not a range of robot ids (allowed: FIRST..LAST, e.g. 0..9)");
    let (a, b) = s.split_once("..").ok_or_else(bad)?;
    let b = b.strip_prefix('=').unwrap_or(b);
    let (a, b) = (
        a.trim().parse().map_err(|_| bad())?,
        b.trim().parse().map_err(|_| bad())?,
    );
    if a > b {
        return Err(format!("--robot-ids {s}: FIRST is after LAST"));
    }
    Ok((a, b))
}

/// The folder with the node binaries.
pub fn bin_dir(given: Option<&Path>) -> Result<PathBuf> {
    let dir = match given {
        Some(d) => d.to_path_buf(),
        None => std::env::current_exe()
            .context("locating the evoswarm binary")?
            .parent()
            .ok_or_else(|| anyhow!("the evoswarm binary has no folder"))?
            .to_path_buf(),
    };
    for b in ["arena_node", "robot_node"] {
        if !dir.join(b).is_file() {
            bail!(
                "{} not found in {} (build it with `cargo build --release`, or give --bin-dir)",
                b,
                dir.display()
            );
        }
    }
    Ok(dir)
}

/// Re-executes this very command inside a private network namespace unless it already runs
/// in one (does not return when it re-executes).
pub fn enter_private_netns_if_needed(env: &[(&str, String)]) -> Result<()> {
    if std::env::var_os(INSIDE).is_some() {
        return Ok(());
    }
    let me = std::env::current_exe().context("locating the evoswarm binary")?;
    let script = format!(
        "command -v ip >/dev/null || {{ echo 'evoswarm: `ip` (iproute2) is needed to set up the \
         private network namespace; install it or use --netns host' >&2; exit 2; }}; \
         {NETNS_SETUP} && exec \"$@\""
    );
    let err = std::process::Command::new("unshare")
        .args(["-rn", "--", "sh", "-c", &script, "sh"])
        .arg(&me)
        .args(std::env::args_os().skip(1))
        .env(INSIDE, "1")
        .envs(env.iter().map(|(k, v)| (*k, v)))
        .exec();
    Err(anyhow!(
        "could not enter a private network namespace (`unshare -rn`: {err}); user namespaces \
         may be disabled on this host: run with --netns host (needs multicast on `lo` for more \
         than 12 processes)"
    ))
}

/// Runs the whole launch; the exit code is the arena's.
pub fn launch_cmd(opts: &LaunchOptions) -> Result<ExitCode> {
    if opts.resume.is_some() && (!opts.arena || opts.robot_ids.is_some()) {
        bail!(
            "--resume continues a swarm launched whole on this host; a part of one (--robot-ids, \
             --no-arena) cannot be resumed yet: its robots would need the arena's checkpoint \
             cycle from the other host"
        );
    }
    let (cfg, out, resume_cycle) = run_of(opts)?;
    if cfg.record.loss_probe {
        bail!(
            "record.loss_probe = true: the loss probe reads every robot every cycle, which only an \
             embedded run (evoswarm run, evoswarm sweep) can; set it false to launch a swarm"
        );
    }
    let ids = robot_ids(opts, &cfg)?;
    check_here(opts, &cfg, ids.len())?;
    let bins = bin_dir(opts.bin_dir.as_deref())?;
    if opts.record && opts.resume.is_some() {
        bail!("--record cannot record a resumed run (its recording would begin at the checkpoint)");
    }
    let view_fd = match &opts.view {
        Some(serve) => Some(view_socket(serve)?),
        None => None,
    };
    if opts.netns == NetNs::Private {
        let env: Vec<(&str, String)> = view_fd
            .map(|fd| (VIEW_FD, fd.to_string()))
            .into_iter()
            .collect();
        enter_private_netns_if_needed(&env)?;
    }
    let logs = out.join("logs");
    std::fs::create_dir_all(&logs).with_context(|| format!("creating {}", logs.display()))?;
    let cfg_file = logs.join("launch.toml");
    if resume_cycle.is_none() {
        crate::util::io::write_atomic(&cfg_file, cfg.to_toml().as_bytes())?;
    }
    let domain = crate::ros::node::domain_id(opts.domain)?;
    let keystore = match &opts.secure {
        None => None,
        Some(k) => Some(secure_keystore(
            k.as_deref(),
            &out,
            &cfg,
            &ids,
            opts.arena,
            opts.quiet,
        )?),
    };
    if let (Some(c), false) = (resume_cycle, opts.quiet) {
        eprintln!("resuming {} after cycle {c}", out.display());
    }
    say_launching(opts, &cfg, ids.len(), domain, &out);
    let rt = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .context("starting the tokio runtime")?;
    let part = Part {
        robots: ids,
        arena: opts.arena,
        resume_cycle,
        view_fd,
        record: opts.record,
        keystore,
    };
    let run = Supervised {
        cfg: &cfg,
        bins: &bins,
        cfg_file: &cfg_file,
        out: &out,
        domain,
        quiet: opts.quiet,
    };
    rt.block_on(supervise(&run, &part))
}

/// Refuses what this host cannot run: on DDS more participants than one host holds (its
/// `robots` here, the arena, the view and the recorder); on Zenoh the tools and DDS Security,
/// which are DDS only.
fn check_here(opts: &LaunchOptions, cfg: &RunConfig, robots: usize) -> Result<()> {
    let others = [opts.arena, opts.view.is_some(), opts.record];
    let here = match opts.robot_ids {
        Some((a, b)) => format!("--robot-ids {a}..{b}"),
        None => format!("robots = {}", cfg.robots),
    };
    match cfg.distributed.middleware {
        crate::swarm::config::Middleware::Dds => {
            let others = others.iter().filter(|&&p| p).count();
            crate::ros::arena::check_host(robots, others, &here)
        }
        crate::swarm::config::Middleware::Zenoh
            if opts.view.is_some() || opts.record || opts.secure.is_some() =>
        {
            bail!(
                "--view, --record and --secure work on DDS only; with distributed.middleware = \
                 \"zenoh\" watch the swarm with Zenoh tools (docs/PROTOCOL.md, \"Zenoh\")"
            )
        }
        crate::swarm::config::Middleware::Zenoh => Ok(()),
    }
}

/// The run a launch starts: a new one of its configuration in its results folder (which must
/// not hold another run), or the interrupted run of `--resume DIR` with the cycle of its newest
/// checkpoint.
fn run_of(opts: &LaunchOptions) -> Result<(RunConfig, PathBuf, Option<u64>)> {
    Ok(match &opts.resume {
        None => {
            let cfg = opts.layers.build()?;
            let out = opts
                .out
                .clone()
                .unwrap_or_else(|| crate::results::record::default_out(&cfg));
            crate::results::record::refuse_used(&out, "evoswarm launch")?;
            (cfg, out, None)
        }
        Some(dir) => {
            crate::results::record::refuse_finished(dir)?;
            let cfg = RunConfig::read(&dir.join("logs/launch.toml"))?;
            let c = crate::swarm::checkpoint::Checkpoint::newest(dir, &cfg)?.cycle;
            (cfg, dir.clone(), Some(c))
        }
    })
}

/// The robots this host starts: all, or `--robot-ids FIRST..LAST` within the swarm.
fn robot_ids(opts: &LaunchOptions, cfg: &RunConfig) -> Result<Vec<u32>> {
    Ok(match opts.robot_ids {
        None => (0..cfg.robots as u32).collect(),
        Some((a, b)) if (b as usize) < cfg.robots => (a..=b).collect(),
        Some((a, b)) => bail!(
            "--robot-ids {a}..{b} is out of range (allowed: within 0..{} for robots = {})",
            cfg.robots - 1,
            cfg.robots
        ),
    })
}

/// Says what is launched where (unless `--quiet`).
fn say_launching(opts: &LaunchOptions, cfg: &RunConfig, robots: usize, domain: u16, out: &Path) {
    if opts.quiet {
        return;
    }
    let d = &cfg.distributed;
    let middleware = match d.middleware {
        crate::swarm::config::Middleware::Dds => format!("DDS domain {domain}"),
        crate::swarm::config::Middleware::Zenoh => {
            format!("Zenoh domain {domain}, router {}", d.zenoh_router)
        }
    };
    eprintln!(
        "launching {}{robots} robot processes ({} cycles, {} GPM, seed {}, {middleware}, {}) → {}",
        if opts.arena { "an arena and " } else { "" },
        cfg.cycles,
        cfg.brain.mode,
        cfg.seed,
        match opts.netns {
            NetNs::Private => "private network namespace",
            NetNs::Host => "host network",
        },
        out.display()
    );
}

/// The keystore of a `--secure` launch: `given`, which must hold an enclave for every robot
/// started here and for the arena (when it runs here), or a new one in `<out>/keystore` for
/// the swarm (signed protection, `crate::ros::keystore`), made once and kept with the results.
fn secure_keystore(
    given: Option<&Path>,
    out: &Path,
    cfg: &RunConfig,
    ids: &[u32],
    arena: bool,
    quiet: bool,
) -> Result<PathBuf> {
    let k = match given {
        Some(k) => k.to_path_buf(),
        None => {
            let k = out.join("keystore");
            if !k.exists() {
                if !quiet {
                    eprintln!(
                        "making a keystore for {} robots in {}",
                        cfg.robots,
                        k.display()
                    );
                }
                let v = crate::ros::keystore::Validity::default();
                crate::ros::keystore::create(
                    &k,
                    cfg.robots,
                    crate::ros::keystore::Protection::Sign,
                    v,
                )?;
            }
            k
        }
    };
    let mut need: Vec<String> = ids
        .iter()
        .map(|&i| crate::protocol::topics::robot_namespace(i))
        .collect();
    if arena {
        need.push(crate::protocol::topics::ARENA_ENCLAVE.into());
    }
    for e in need {
        let dir = crate::ros::keystore::enclave_dir(&k, &e);
        if !dir.join("cert.pem").is_file() {
            bail!(
                "--keystore {}: no enclave {e} ({} has no cert.pem; make it with `evoswarm \
                 keystore enclave {} {e}`)",
                k.display(),
                dir.display(),
                k.display()
            );
        }
    }
    // The nodes run elsewhere than this process's folder: an absolute path.
    std::path::absolute(&k).with_context(|| format!("locating {}", k.display()))
}

/// What of the swarm this launch runs on this host, and from where.
struct Part {
    /// The robot ids started here.
    robots: Vec<u32>,
    /// Whether the arena runs here.
    arena: bool,
    /// A resumed run: the checkpoint cycle it continues from.
    resume_cycle: Option<u64>,
    /// The view's listening socket (`--view`).
    view_fd: Option<i32>,
    /// `--record`.
    record: bool,
    /// `--secure`: the keystore whose enclaves the processes use.
    keystore: Option<PathBuf>,
}

/// The watching tools of a launch (`--view`, `--record`): `evoswarm view` and `evoswarm
/// record` processes on the swarm's domain, started before the swarm so that they hear it
/// from its first cycle, stopped after it (the recorder finishes its files on SIGTERM).
async fn start_tools(part: &Part, cfg_arg: &str, out: &Path, domain: u16) -> Result<Vec<Child>> {
    let me = std::env::current_exe().context("locating the evoswarm binary")?;
    let logs = out.join("logs");
    let mut tools = Vec::new();
    if part.record {
        let bag = out.join(crate::results::bag::BAG_DIR);
        let args: Vec<String> = vec![
            "record".into(),
            "--out".into(),
            bag.display().to_string(),
            "--config".into(),
            cfg_arg.into(),
        ];
        let log = logs.join("record.log");
        let (child, _) = spawn(&me, &args, &log, domain, part.keystore.as_deref(), false)?;
        // Its subscriptions exist once it says so.
        let t0 = std::time::Instant::now();
        while !std::fs::read_to_string(&log)
            .unwrap_or_default()
            .contains("ready")
        {
            if t0.elapsed() > Duration::from_secs(20) {
                bail!("the recorder did not start (see {})", log.display());
            }
            tokio::time::sleep(Duration::from_millis(20)).await;
        }
        tools.push(child);
    }
    if let Some(fd) = part.view_fd {
        let args: Vec<String> = vec![
            "view".into(),
            "--listen-fd".into(),
            fd.to_string(),
            "--config".into(),
            cfg_arg.into(),
        ];
        let log = logs.join("view.log");
        let (child, _) = spawn(&me, &args, &log, domain, part.keystore.as_deref(), false)?;
        tools.push(child);
    }
    Ok(tools)
}

/// The address of a Zenoh TCP endpoint `tcp/<host>:<port>` (`distributed.zenoh_router`).
pub fn router_address(endpoint: &str) -> Result<std::net::SocketAddr> {
    use std::net::ToSocketAddrs;
    let bad = || {
        anyhow!(
            "distributed.zenoh_router = {endpoint:?} is not a TCP endpoint (allowed: \
             \"tcp/<host>:<port>\", e.g. \"tcp/127.0.0.1:7447\")"
        )
    };
    let hostport = endpoint.strip_prefix("tcp/").ok_or_else(bad)?;
    let hostport = hostport.split('#').next().unwrap_or(hostport);
    hostport
        .to_socket_addrs()
        .map_err(|_| bad())?
        .next()
        .ok_or_else(bad)
}

/// The arguments of `evoswarm router` for this host (`d`): listening on `zenoh_router`, joined
/// to `zenoh_routers`.
pub fn router_args(d: &crate::swarm::config::DistributedConfig) -> Vec<String> {
    let mut args = vec![
        "router".to_string(),
        "--listen".into(),
        d.zenoh_router.clone(),
    ];
    for r in &d.zenoh_routers {
        args.extend(["--connect".to_string(), r.clone()]);
    }
    args
}

/// This host's Zenoh router (`distributed.middleware = "zenoh"`): `evoswarm router` listening on
/// `distributed.zenoh_router` and joined to `distributed.zenoh_routers`, its output in `log`,
/// once it accepts connections; `None` on DDS, or when a router already answers there (one of
/// the user's, or another launch part's on this host).
pub async fn start_router(cfg: &RunConfig, log: &Path) -> Result<Option<Child>> {
    let d = &cfg.distributed;
    if d.middleware != crate::swarm::config::Middleware::Zenoh {
        return Ok(None);
    }
    let at = router_address(&d.zenoh_router)?;
    if tokio::net::TcpStream::connect(at).await.is_ok() {
        log::info!("a Zenoh router already answers at {}", d.zenoh_router);
        return Ok(None);
    }
    let me = std::env::current_exe().context("locating the evoswarm binary")?;
    let (mut child, _) = spawn(&me, &router_args(d), log, 0, None, false)?;
    let t0 = std::time::Instant::now();
    while tokio::net::TcpStream::connect(at).await.is_err() {
        if t0.elapsed() > Duration::from_secs(20) || child.try_wait()?.is_some() {
            let _ = child.kill().await;
            bail!(
                "the Zenoh router did not start on {} (see {})",
                d.zenoh_router,
                log.display()
            );
        }
        tokio::time::sleep(Duration::from_millis(20)).await;
    }
    Ok(Some(child))
}

/// Stops the watching tools: the recorder first, given time to finish its files.
async fn stop_tools(tools: &mut [Child]) {
    for c in tools.iter() {
        let _ = send(c, nix::sys::signal::Signal::SIGTERM);
    }
    let grace = tokio::time::Instant::now() + Duration::from_secs(15);
    for c in tools.iter_mut() {
        if tokio::time::timeout_at(grace, c.wait()).await.is_err() {
            let _ = c.kill().await;
        }
    }
}

/// The command that starts a node process `bin` with `args` in DDS domain `domain`, with no
/// standard input, that the kernel stops (SIGTERM) when the process that started it dies, so
/// that no node outlives its launcher: shared by `evoswarm launch` and `bench distributed`.
/// With a `keystore`, DDS Security is enforced with its enclaves, as rcl reads the
/// environment (`crate::ros::security`); the caller names the enclave (`--enclave`).
pub fn node_command(
    bin: &Path,
    args: &[String],
    domain: u16,
    keystore: Option<&Path>,
) -> std::process::Command {
    use std::os::unix::process::CommandExt;
    let mut cmd = std::process::Command::new(bin);
    if let Some(k) = keystore {
        cmd.env("ROS_SECURITY_ENABLE", "true")
            .env("ROS_SECURITY_STRATEGY", "Enforce")
            .env("ROS_SECURITY_KEYSTORE", k)
            .env_remove("ROS_SECURITY_ENCLAVE_OVERRIDE");
    }
    cmd.args(args)
        .env("ROS_DOMAIN_ID", domain.to_string())
        .stdin(std::process::Stdio::null())
        // Its own process group: a Ctrl-C at the terminal reaches the launcher only, which
        // stops the arena first (so that it ends the cycle under way) and the robots after.
        .process_group(0);
    // SAFETY: pre_exec runs between fork and exec; prctl is async-signal-safe, and it only asks
    // the kernel to send SIGTERM to this child when its parent dies.
    unsafe {
        cmd.pre_exec(|| {
            nix::sys::prctl::set_pdeathsig(nix::sys::signal::Signal::SIGTERM)?;
            Ok(())
        });
    }
    cmd
}

/// A child process of the launch, its output going to `log` (and, with `tee`, also to this
/// process's standard output and error, by the returned copying tasks, which end with the
/// child's output).
fn spawn(
    bin: &Path,
    args: &[String],
    log: &Path,
    domain: u16,
    keystore: Option<&Path>,
    tee: bool,
) -> Result<(Child, Vec<tokio::task::JoinHandle<()>>)> {
    let file = std::fs::File::options()
        .create(true)
        .append(true)
        .open(log)
        .with_context(|| format!("opening {}", log.display()))?;
    let mut cmd = tokio::process::Command::from(node_command(bin, args, domain, keystore));
    cmd.kill_on_drop(true);
    if tee {
        cmd.stdout(std::process::Stdio::piped())
            .stderr(std::process::Stdio::piped());
    } else {
        cmd.stdout(file.try_clone()?).stderr(file.try_clone()?);
    }
    let mut child = cmd
        .spawn()
        .with_context(|| format!("starting {}", bin.display()))?;
    let mut copies = Vec::new();
    if tee {
        let file = std::sync::Arc::new(std::sync::Mutex::new(file));
        if let Some(o) = child.stdout.take() {
            copies.push(tokio::spawn(tee_lines(
                o,
                std::sync::Arc::clone(&file),
                false,
            )));
        }
        if let Some(e) = child.stderr.take() {
            copies.push(tokio::spawn(tee_lines(e, file, true)));
        }
    }
    Ok((child, copies))
}

/// Copies lines from a child to its log file and to this process's stdout or stderr.
async fn tee_lines(
    from: impl tokio::io::AsyncRead + Unpin,
    file: std::sync::Arc<std::sync::Mutex<std::fs::File>>,
    to_stderr: bool,
) {
    use std::io::Write;
    use tokio::io::AsyncBufReadExt;
    let mut lines = tokio::io::BufReader::new(from).lines();
    while let Ok(Some(line)) = lines.next_line().await {
        if let Ok(mut f) = file.lock() {
            let _ = writeln!(f, "{line}");
        }
        if to_stderr {
            eprintln!("{line}");
        } else {
            println!("{line}");
        }
    }
}

/// Sends `sig` to a child that is still running.
fn send(c: &Child, sig: nix::sys::signal::Signal) -> nix::Result<()> {
    match c.id() {
        Some(pid) => nix::sys::signal::kill(nix::unistd::Pid::from_raw(pid as i32), sig),
        None => Ok(()),
    }
}

/// Sends SIGTERM to every child still running, then SIGKILL after a grace period.
async fn stop_all(children: &mut [Child]) {
    for c in children.iter() {
        let _ = send(c, nix::sys::signal::Signal::SIGTERM);
    }
    let grace = tokio::time::Instant::now() + Duration::from_secs(2);
    for c in children.iter_mut() {
        if tokio::time::timeout_at(grace, c.wait()).await.is_err() {
            let _ = c.kill().await;
        }
    }
}

/// The robot processes of a launch and their supervision: each is started again (with its
/// state folder, so it continues where it was) when it dies (exits with a failure or a
/// signal) before the run is over, up to `distributed.respawn` times, like ROS 2 launch's
/// `respawn`. A robot that exits successfully was told the run is over, or stopped on purpose.
struct Robots {
    /// The ids of the robots started here, and their processes (in the same order).
    ids: Vec<u32>,
    children: Vec<Child>,
    /// Restarts so far, by robot.
    restarts: Vec<u32>,
    /// Robots that died once too often: not started again.
    given_up: Vec<bool>,
    bin: PathBuf,
    cfg_arg: String,
    logs: PathBuf,
    state: PathBuf,
    domain: u16,
    limit: u32,
    /// `--secure`: the keystore (each robot its own enclave, `/robot_<i>`).
    keystore: Option<PathBuf>,
}

impl Robots {
    /// Starts the robots of `part`; resumed, each from its state of the checkpoint cycle when
    /// it has one (a robot that was missing then has none: it continues from its newest
    /// state).
    fn start(
        cfg: &RunConfig,
        part: &Part,
        bins: &Path,
        cfg_arg: &str,
        out: &Path,
        domain: u16,
    ) -> Result<Robots> {
        let (ids, resume_cycle) = (&part.robots, part.resume_cycle);
        let mut r = Robots {
            ids: ids.to_vec(),
            children: Vec::with_capacity(ids.len()),
            restarts: vec![0; ids.len()],
            given_up: vec![false; ids.len()],
            bin: bins.join("robot_node"),
            cfg_arg: cfg_arg.to_string(),
            logs: out.join("logs"),
            state: out.join("state"),
            domain,
            limit: cfg.distributed.respawn,
            keystore: part.keystore.clone(),
        };
        for &i in ids {
            let at = resume_cycle.filter(|&c| {
                crate::swarm::persist::StateDir::checkpoint_file(&r.state, i, c).exists()
            });
            let child = r.spawn(i, at)?;
            r.children.push(child);
        }
        Ok(r)
    }

    /// Robot `i`'s process, logging to `logs/robot_<i>.log` (appended: a restart continues it).
    fn spawn(&self, i: u32, resume_cycle: Option<u64>) -> Result<Child> {
        let mut args = robot_args(i, &self.cfg_arg, &self.state);
        if let Some(c) = resume_cycle {
            args.extend(["--resume-cycle".into(), c.to_string()]);
        }
        let ns = crate::protocol::topics::robot_namespace(i);
        args.extend(["--ros-args".into(), "-r".into(), format!("__ns:={ns}")]);
        if self.keystore.is_some() {
            // In the same `--ros-args` section as the namespace.
            args.extend(["--enclave".into(), ns]);
        }
        let log = self.logs.join(format!("robot_{i}.log"));
        let keystore = self.keystore.as_deref();
        Ok(spawn(&self.bin, &args, &log, self.domain, keystore, false)?.0)
    }

    /// Starts again every robot that has died, within its limit; says so on the terminal.
    fn respawn_dead(&mut self, quiet: bool) -> Result<()> {
        for k in 0..self.children.len() {
            let i = self.ids[k];
            if self.given_up[k] {
                continue;
            }
            let Some(status) = self.children[k].try_wait()? else {
                continue;
            };
            if status.success() {
                // Told that the run is over (or stopped on purpose): not a fault.
                self.given_up[k] = true;
                continue;
            }
            if self.restarts[k] >= self.limit {
                self.given_up[k] = true;
                if !quiet {
                    eprintln!(
                        "launch: robot {i} exited ({status}); not started again \
                         (distributed.respawn = {})",
                        self.limit
                    );
                }
                continue;
            }
            self.restarts[k] += 1;
            if !quiet {
                eprintln!(
                    "launch: robot {i} exited ({status}); starting it again from its state \
                     ({} of {})",
                    self.restarts[k], self.limit
                );
            }
            self.children[k] = self.spawn(i, None)?;
        }
        Ok(())
    }

    /// Every robot here has exited and is not started again.
    fn all_ended(&self) -> bool {
        self.given_up.iter().all(|&g| g)
    }
}

/// Waits up to `grace` for the robots to exit on their own (they do on the arena's
/// end-of-run perception); returns those that failed, with their exit status.
async fn reap(ids: &[u32], robots: &mut [Child], grace: Duration) -> Vec<String> {
    let grace = tokio::time::Instant::now() + grace;
    let mut failed = Vec::new();
    for (&i, r) in ids.iter().zip(robots.iter_mut()) {
        match tokio::time::timeout_at(grace, r.wait()).await {
            Ok(Ok(s)) if s.success() => {}
            Ok(Ok(s)) => failed.push(format!("robot {i}: {s}")),
            Ok(Err(e)) => failed.push(format!("robot {i}: {e}")),
            Err(_) => {}
        }
    }
    failed
}

/// How a launch ended, for its exit code.
const EXIT_DEVIATED: u8 = 3;

/// What ended a launch.
enum End {
    /// The arena exited with this status; `None`: there is no arena here and this host's
    /// robots have all ended.
    Finished(Option<std::process::ExitStatus>),
    /// A signal came first: its name and this launch's exit code (128 + the signal).
    Signal(&'static str, u8),
}

/// This host's arena process and the tasks copying its output.
struct Arena {
    child: Child,
    copies: Vec<tokio::task::JoinHandle<()>>,
}

/// Runs this host's part of the swarm (`part`) until the arena exits (or, without an arena
/// here, until its robots have ended) or a signal comes, starting robots that die again; then
/// stops everything on one path: the arena first on a signal (it ends the cycle under way and
/// writes the summary so far), its output, the robots, the tools.
async fn supervise(run: &Supervised<'_>, part: &Part) -> Result<ExitCode> {
    use tokio::signal::unix::{SignalKind, signal};
    let mut sigint = signal(SignalKind::interrupt()).context("installing the SIGINT handler")?;
    let mut sigterm = signal(SignalKind::terminate()).context("installing the SIGTERM handler")?;
    let cfg_arg = run.cfg_file.display().to_string();
    let router = start_router(run.cfg, &run.out.join("logs").join("router.log")).await?;
    let mut tools = start_tools(part, &cfg_arg, run.out, run.domain).await?;
    tools.extend(router);
    let mut robots = Robots::start(run.cfg, part, run.bins, &cfg_arg, run.out, run.domain)?;
    let mut arena = match part.arena {
        true => Some(start_arena(run, part, cfg_arg)?),
        false => None,
    };
    let mut watch = tokio::time::interval(Duration::from_millis(100));
    let end = loop {
        tokio::select! {
            s = wait_arena(&mut arena) => break End::Finished(Some(s.context("waiting for the arena")?)),
            _ = sigint.recv() => break End::Signal("interrupted", 130),
            _ = sigterm.recv() => break End::Signal("terminated", 143),
            _ = watch.tick() => {
                robots.respawn_dead(run.quiet)?;
                if arena.is_none() && robots.all_ended() {
                    break End::Finished(None);
                }
            }
        }
    };
    if let (End::Signal(what, _), Some(a)) = (&end, arena.as_mut()) {
        eprintln!("launch: {what}; stopping the arena, then the robots");
        stop_arena(a, run.cfg, &mut robots, run.quiet).await?;
    }
    // The arena's output is complete once the copies reach its end.
    for c in arena.iter_mut().flat_map(|a| a.copies.drain(..)) {
        let _ = c.await;
    }
    let grace = match end {
        End::Finished(Some(_)) => Duration::from_secs(5),
        _ => Duration::ZERO,
    };
    let failed = reap(&part.robots, &mut robots.children, grace).await;
    stop_all(&mut robots.children).await;
    stop_tools(&mut tools).await;
    if !run.quiet && !failed.is_empty() {
        eprintln!(
            "launch: robot processes that failed: {} (their logs are in {})",
            failed.join(", "),
            run.out.join("logs").display()
        );
    }
    verdict(run, part, &end, failed.is_empty())
}

/// What `supervise` needs besides this host's part.
struct Supervised<'a> {
    cfg: &'a RunConfig,
    bins: &'a Path,
    cfg_file: &'a Path,
    out: &'a Path,
    domain: u16,
    quiet: bool,
}

/// The arena's log in results folder `out`.
fn arena_log(out: &Path) -> PathBuf {
    out.join("logs").join("arena.log")
}

/// Starts the arena process, logging to `logs/arena.log`.
fn start_arena(run: &Supervised<'_>, part: &Part, cfg_arg: String) -> Result<Arena> {
    let mut args = vec![
        "--config".into(),
        cfg_arg,
        "--out".into(),
        run.out.display().to_string(),
    ];
    if run.quiet {
        args.push("--quiet".into());
    }
    if part.resume_cycle.is_some() {
        args.push("--resume".into());
    }
    if part.keystore.is_some() {
        args.extend(crate::ros::security::enclave_args(
            crate::protocol::topics::ARENA_ENCLAVE,
        ));
    }
    let log = arena_log(run.out);
    let (child, copies) = spawn(
        &run.bins.join("arena_node"),
        &args,
        &log,
        run.domain,
        part.keystore.as_deref(),
        !run.quiet,
    )?;
    Ok(Arena { child, copies })
}

/// The arena's exit, or never when there is no arena here.
async fn wait_arena(arena: &mut Option<Arena>) -> std::io::Result<std::process::ExitStatus> {
    match arena {
        Some(a) => a.child.wait().await,
        None => std::future::pending().await,
    }
}

/// Asks the arena to stop (SIGTERM) and waits for it up to a cycle's timeout + 10 s, starting
/// robots that die meanwhile (the arena still needs their answers to end its cycle); then kills it.
async fn stop_arena(
    a: &mut Arena,
    cfg: &RunConfig,
    robots: &mut Robots,
    quiet: bool,
) -> Result<()> {
    let _ = send(&a.child, nix::sys::signal::Signal::SIGTERM);
    let grace = tokio::time::sleep(Duration::from_secs_f64(cfg.distributed.timeout_s + 10.0));
    tokio::pin!(grace);
    let mut watch = tokio::time::interval(Duration::from_millis(100));
    let ended = loop {
        tokio::select! {
            s = a.child.wait() => break s.ok(),
            _ = &mut grace => break None,
            _ = watch.tick() => robots.respawn_dead(quiet)?,
        }
    };
    if ended.is_none() {
        let _ = a.child.kill().await;
    }
    Ok(())
}

/// The launch's exit code, and what it tells the user about how the run ended.
fn verdict(run: &Supervised<'_>, part: &Part, end: &End, robots_ok: bool) -> Result<ExitCode> {
    let out = run.out;
    let status = match end {
        End::Signal(_, code) if !part.arena => return Ok(ExitCode::from(*code)),
        End::Signal(_, code) => {
            let summary = crate::results::record::Summary::read(&out.join("summary.json"));
            match summary.ok().and_then(|s| s.execution.interrupted_after) {
                Some(c) => eprintln!(
                    "launch: the run stopped after cycle {c} of {}; its summary so far is in {}; \
                     continue it with `evoswarm launch --resume {}`",
                    run.cfg.cycles,
                    out.display(),
                    out.display()
                ),
                None => eprintln!("launch: the arena wrote no interrupted summary"),
            }
            return Ok(ExitCode::from(*code));
        }
        End::Finished(None) => {
            return Ok(match robots_ok {
                true => ExitCode::SUCCESS,
                false => ExitCode::FAILURE,
            });
        }
        End::Finished(Some(status)) => status,
    };
    if !status.success() {
        let log = arena_log(out);
        let tail = std::fs::read_to_string(&log).unwrap_or_default();
        let last: Vec<&str> = tail.lines().rev().take(5).collect();
        eprintln!(
            "launch: the arena failed ({status}); last lines of {}:\n{}",
            log.display(),
            last.into_iter().rev().collect::<Vec<_>>().join("\n")
        );
        if part.resume_cycle.is_none()
            && crate::swarm::checkpoint::cycles(out).is_ok_and(|c| !c.is_empty())
        {
            eprintln!(
                "launch: the run can go on from its newest checkpoint: evoswarm launch --resume {}",
                out.display()
            );
        }
        return Ok(ExitCode::FAILURE);
    }
    // A lockstep run is meant to be the embedded run: say so when it is not.
    if run.cfg.distributed.clock == crate::swarm::config::ClockMode::Lockstep {
        let summary = crate::results::record::Summary::read(&out.join("summary.json"))?;
        if let Some(why) = summary.execution.deviation {
            eprintln!("launch: the lockstep run is not the embedded run: {why}");
            return Ok(ExitCode::from(EXIT_DEVIATED));
        }
    }
    Ok(ExitCode::SUCCESS)
}

/// Robot `i`'s own arguments: its id, the run's configuration file `config` and its state folder
/// `state` (state file and journal), before any `--resume-cycle` or `--ros-args`.
pub fn robot_args(i: u32, config: &str, state: &Path) -> Vec<String> {
    let i = i.to_string();
    let state = state.display().to_string();
    ["--robot", &i, "--config", config, "--state-dir", &state]
        .map(String::from)
        .to_vec()
}
