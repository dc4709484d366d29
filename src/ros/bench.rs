//! `evoswarm bench distributed`: lockstep cycles/s and start-up (discovery) time of a
//! distributed swarm of N robot processes, with the CPU time of every process (from
//! `wait4`'s resource usage) to show where the time goes. Runs in a private network namespace
//! like `evoswarm launch`.

use crate::results::record::Summary;
use crate::ros::keystore::Protection;
use crate::swarm::config::Link;
use crate::swarm::config::Middleware;
use crate::swarm::config::Offers;
use crate::swarm::config::RunConfig;
use anyhow::{Context, Result, anyhow, bail};
use std::path::Path;

use std::time::Instant;

/// CPU time and context switches of one finished child.
#[derive(Clone, Copy, Debug, Default)]
struct Usage {
    user_s: f64,
    sys_s: f64,
    voluntary: u64,
}

impl std::ops::AddAssign for Usage {
    fn add_assign(&mut self, o: Usage) {
        self.user_s += o.user_s;
        self.sys_s += o.sys_s;
        self.voluntary += o.voluntary;
    }
}

/// How long a robot may take to end after the arena ended before the bench kills it: a robot
/// hears the arena's end, or misses its perceptions for `distributed.start_timeout_s`, well
/// within this; one that hangs would otherwise hang the bench.
const ROBOT_END_GRACE: std::time::Duration = std::time::Duration::from_secs(90);

/// Waits for child `pid` and returns its exit success and resource usage. Raw `wait4(2)`:
/// `nix` has no call that returns one child's `rusage` (its `getrusage` sums all children).
/// A child still running at `deadline` is killed (SIGKILL) and then reaped.
fn wait_usage(pid: u32, deadline: Option<Instant>) -> Result<(bool, Usage)> {
    let mut status = 0;
    // SAFETY: an all-zero rusage is valid; wait4 fills it for our own child.
    let mut ru: libc::rusage = unsafe { std::mem::zeroed() };
    loop {
        let options = if deadline.is_some() { libc::WNOHANG } else { 0 };
        let r = unsafe { libc::wait4(pid as i32, &mut status, options, &mut ru) };
        if r < 0 {
            bail!("wait4({pid}): {}", std::io::Error::last_os_error());
        }
        if r > 0 {
            break;
        }
        if deadline.is_some_and(|d| Instant::now() >= d) {
            eprintln!("bench: process {pid} still running after the arena ended; killing it");
            // SAFETY: `pid` is our own child, not yet reaped, so the number is still its.
            unsafe { libc::kill(pid as i32, libc::SIGKILL) };
            return wait_usage(pid, None);
        }
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    let secs = |t: libc::timeval| t.tv_sec as f64 + t.tv_usec as f64 * 1e-6;
    Ok((
        libc::WIFEXITED(status) && libc::WEXITSTATUS(status) == 0,
        Usage {
            user_s: secs(ru.ru_utime),
            sys_s: secs(ru.ru_stime),
            voluntary: ru.ru_nvcsw as u64,
        },
    ))
}

/// Packets received in this network namespace so far: UDP datagrams (DDS) and TCP segments
/// (Zenoh), from `/proc/net/snmp` (`Udp: InDatagrams`, `Tcp: InSegs`): in the swarm's private
/// namespace, the swarm's own traffic and nothing else.
fn packets_received() -> Option<u64> {
    let text = std::fs::read_to_string("/proc/net/snmp").ok()?;
    let count = |proto: &str, field: &str| -> Option<u64> {
        let mut rows = text.lines().filter(|l| l.starts_with(proto));
        let (names, values) = (rows.next()?, rows.next()?);
        let k = names.split_whitespace().position(|w| w == field)?;
        values.split_whitespace().nth(k)?.parse().ok()
    };
    Some(count("Udp:", "InDatagrams")? + count("Tcp:", "InSegs")?)
}

/// A Zenoh router for one measured swarm (`middleware = "zenoh"`): `evoswarm router` on
/// `distributed.zenoh_router`, once it accepts connections; killed if dropped unstopped.
struct Router {
    pid: Option<u32>,
}

impl Router {
    fn start(cfg: &RunConfig, dir: &Path) -> Result<Option<Router>> {
        if cfg.distributed.middleware != Middleware::Zenoh {
            return Ok(None);
        }
        let endpoint = &cfg.distributed.zenoh_router;
        let at = crate::ros::launch::router_address(endpoint)?;
        let me = std::env::current_exe().context("locating the evoswarm binary")?;
        let log = std::fs::File::create(dir.join("router.log"))?;
        let args = crate::ros::launch::router_args(&cfg.distributed);
        let child = crate::ros::launch::node_command(&me, &args, 0, None)
            .stdout(log.try_clone()?)
            .stderr(log)
            .spawn()
            .context("starting the Zenoh router")?;
        let router = Router {
            pid: Some(child.id()),
        };
        let t0 = Instant::now();
        while std::net::TcpStream::connect(at).is_err() {
            if t0.elapsed() > std::time::Duration::from_secs(20) {
                bail!("the Zenoh router did not start on {endpoint}");
            }
            std::thread::sleep(std::time::Duration::from_millis(20));
        }
        Ok(Some(router))
    }

    /// Stops the router (SIGTERM) and returns the CPU it used.
    fn stop(mut self) -> Result<Usage> {
        let pid = self.pid.take().expect("a router is stopped once");
        // SAFETY: our own child, not yet reaped, so the number is still its.
        unsafe { libc::kill(pid as i32, libc::SIGTERM) };
        let deadline = Instant::now() + std::time::Duration::from_secs(10);
        Ok(wait_usage(pid, Some(deadline))?.1)
    }
}

impl Drop for Router {
    fn drop(&mut self) {
        if let Some(pid) = self.pid.take() {
            // SAFETY: as in `stop`.
            unsafe { libc::kill(pid as i32, libc::SIGKILL) };
            let _ = wait_usage(pid, None);
        }
    }
}

/// One measured swarm.
struct Measure {
    summary: Summary,
    /// UDP datagrams received during the run, discovery included.
    datagrams: Option<u64>,
    arena: Usage,
    robots: Usage,
    /// The Zenoh router's (`None` on DDS).
    router: Option<Usage>,
    /// Wall time from the first process started to the arena's end, seconds.
    wall_s: f64,
    /// With `--timeline`: the swarm's progress every [`SAMPLE_EVERY`] from the first process
    /// started (empty without).
    timeline: Vec<Sample>,
}

/// How often the bench samples a swarm's progress and traffic.
const SAMPLE_EVERY: std::time::Duration = std::time::Duration::from_millis(250);

/// The width of a window of the timeline, in samples (2 s).
const WINDOW: usize = 8;

/// One sample of a swarm's progress: seconds since its first process started, the UDP
/// datagrams received in its namespace so far, and the newest cycle in the arena's
/// `timeseries.csv` (flushed row by row, every `record.interval` cycles; 0 before the first).
#[derive(Clone, Copy, Debug)]
struct Sample {
    at_s: f64,
    datagrams: u64,
    cycle: u64,
}

/// The newest cycle that `series` (a `timeseries.csv` being written) has a row of, read from
/// its last 4 KiB (a row is far shorter), so that sampling costs the same all run long.
fn newest_row(series: &Path) -> u64 {
    use std::io::{Read, Seek, SeekFrom};
    let mut tail = String::new();
    if let Ok(mut f) = std::fs::File::open(series) {
        let len = f.metadata().map_or(0, |m| m.len());
        let _ = f.seek(SeekFrom::Start(len.saturating_sub(4096)));
        let _ = f.read_to_string(&mut tail);
    }
    let last = tail.lines().rev().find(|l| !l.is_empty()).unwrap_or("");
    last.split(',')
        .next()
        .and_then(|c| c.parse().ok())
        .unwrap_or(0)
}

/// A thread that samples a swarm's progress ([`Sample`]) every [`SAMPLE_EVERY`] until stopped.
struct Sampler {
    done: std::sync::Arc<std::sync::atomic::AtomicBool>,
    thread: std::thread::JoinHandle<Vec<Sample>>,
}

impl Sampler {
    /// Samples the swarm writing `series`, timed from `started`.
    fn start(series: std::path::PathBuf, started: Instant) -> Sampler {
        let done = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
        let stop = done.clone();
        let thread = std::thread::spawn(move || {
            let mut samples = Vec::new();
            while !stop.load(std::sync::atomic::Ordering::Relaxed) {
                samples.push(Sample {
                    at_s: started.elapsed().as_secs_f64(),
                    datagrams: packets_received().unwrap_or(0),
                    cycle: newest_row(&series),
                });
                std::thread::sleep(SAMPLE_EVERY);
            }
            samples
        });
        Sampler { done, thread }
    }

    /// The samples so far; the thread ends.
    fn stop(self) -> Result<Vec<Sample>> {
        self.done.store(true, std::sync::atomic::Ordering::Relaxed);
        self.thread
            .join()
            .map_err(|_| anyhow!("the bench's sampler thread panicked"))
    }
}

/// A swarm's traffic over time: per window of [`WINDOW`] samples, datagrams per second and,
/// where the run advanced, per cycle (the cycles counted to `record.interval`).
fn print_timeline(n: usize, (mw, direct, link, offers, secure): Setting, s: &[Sample]) {
    let mw = middleware_label(mw, direct);
    println!(
        "\n{n} robots, {mw}, {link} link, {offers} offers, security {}: datagrams over time \
         after the start",
        security_label(secure)
    );
    println!(
        "{:>8} {:>8} {:>8} {:>12} {:>12}",
        "from s", "to s", "cycle", "datagrams/s", "per cycle"
    );
    for w in s.windows(WINDOW + 1).step_by(WINDOW) {
        let (a, b) = (w[0], w[WINDOW]);
        let d = b.datagrams.saturating_sub(a.datagrams) as f64;
        let c = b.cycle.saturating_sub(a.cycle);
        let per_cycle = match c {
            0 => "-".to_string(),
            c => format!("{:.0}", d / c as f64),
        };
        println!(
            "{:>8.1} {:>8.1} {:>8} {:>12.0} {:>12}",
            a.at_s,
            b.at_s,
            b.cycle,
            d / (b.at_s - a.at_s),
            per_cycle
        );
    }
}

/// What one row measures: the middleware, whether DDS sends directly
/// (`distributed.direct_send`), the link, how offers travel, the DDS Security protection
/// (`None`: none).
type Setting = (Middleware, bool, Link, Offers, Option<Protection>);

/// A row's middleware column: `dds` (direct send), `dds-q` (through rustdds's event loop), `zenoh`.
fn middleware_label(mw: Middleware, direct: bool) -> String {
    match (mw, direct) {
        (Middleware::Dds, false) => "dds-q".into(),
        (mw, _) => mw.to_string(),
    }
}

/// One swarm of `cfg` in `dir`; `secure`: with DDS Security, a new keystore of that protection;
/// `timeline`: with its progress sampled ([`Sample`]).
fn measure(
    cfg: &RunConfig,
    bins: &Path,
    dir: &Path,
    domain: u16,
    (secure, timeline): (Option<Protection>, bool),
) -> Result<Measure> {
    std::fs::create_dir_all(dir)?;
    let keystore = secure
        .map(|p| {
            let k = dir.join("keystore");
            crate::ros::keystore::create(&k, cfg.robots, p, Default::default()).map(|()| k)
        })
        .transpose()?;
    let enclave = |e: &str| match keystore {
        Some(_) => crate::ros::security::enclave_args(e).to_vec(),
        None => Vec::new(),
    };
    let cfg_file = dir.join("bench.toml");
    std::fs::write(&cfg_file, cfg.to_toml())?;
    let router = Router::start(cfg, dir)?;
    let datagrams_before = packets_received();
    let spawn = |bin: &str, args: &[String], log: &str| -> Result<u32> {
        let f = std::fs::File::create(dir.join(log))?;
        let c =
            crate::ros::launch::node_command(&bins.join(bin), args, domain, keystore.as_deref())
                .stdout(f.try_clone()?)
                .stderr(f)
                .spawn()
                .with_context(|| format!("starting {bin}"))?;
        Ok(c.id())
    };
    let c = cfg_file.display().to_string();
    let state = dir.join("state");
    let out = dir.join("run");
    let started = Instant::now();
    let sampler = timeline.then(|| Sampler::start(out.join("timeseries.csv"), started));
    let mut robots = Vec::new();
    for i in 0..cfg.robots {
        // As `evoswarm launch` runs them: state file and journal included.
        let mut args = crate::ros::launch::robot_args(i as u32, &c, &state);
        args.extend(enclave(&crate::protocol::topics::robot_namespace(i as u32)));
        robots.push(spawn("robot_node", &args, &format!("robot_{i}.log"))?);
    }
    let mut args: Vec<String> = vec![
        "--config".into(),
        c,
        "--quiet".into(),
        "--out".into(),
        out.display().to_string(),
    ];
    args.extend(enclave(crate::protocol::topics::ARENA_ENCLAVE));
    let arena = spawn("arena_node", &args, "arena.log")?;
    let (ok, arena_usage) = wait_usage(arena, None)?;
    let wall_s = started.elapsed().as_secs_f64();
    let timeline = sampler.map(Sampler::stop).transpose()?.unwrap_or_default();
    let deadline = Instant::now() + ROBOT_END_GRACE;
    let mut robots_usage = Usage::default();
    for pid in robots {
        robots_usage += wait_usage(pid, Some(deadline))?.1;
    }
    let router = router.map(Router::stop).transpose()?;
    if !ok {
        let log = std::fs::read_to_string(dir.join("arena.log")).unwrap_or_default();
        bail!("the arena failed:\n{log}");
    }
    Ok(Measure {
        router,
        summary: Summary::read(&out.join("summary.json"))?,
        datagrams: packets_received()
            .zip(datagrams_before)
            .map(|(after, before)| after - before),
        arena: arena_usage,
        robots: robots_usage,
        wall_s,
        timeline,
    })
}

/// What the table measures, and its two header lines.
fn print_header(cycles: u64, loss: u32) {
    println!(
        "distributed lockstep swarm, {cycles} cycles per size, {loss} % datagram loss, paper \
         defaults otherwise; {} cores",
        std::thread::available_parallelism().map_or(1, |n| n.get())
    );
    println!(
        "{:>6} {:>5} {:>5} {:>7} {:>8} {:>10} {:>9} {:>10} {:>9} {:>11} {:>11} {:>11} {:>12} {:>12} {:>10} {:>10} {:>9}",
        "robots",
        "mw",
        "link",
        "offers",
        "security",
        "start-up",
        "run",
        "cycles/s",
        "× real",
        "embedded",
        "arena CPU",
        "router CPU",
        "robot CPU",
        "of which sys",
        "wakes",
        "packets",
        "offers"
    );
    println!(
        "{:>6} {:>5} {:>5} {:>7} {:>8} {:>10} {:>9} {:>10} {:>9} {:>11} {:>11} {:>11} {:>12} {:>12} {:>10} {:>10} {:>9}",
        "",
        "",
        "",
        "",
        "",
        "s",
        "wall s",
        "lockstep",
        "time",
        "cycles/s",
        "µs/cycle",
        "µs/cycle",
        "µs/robot·cyc",
        "%",
        "/robot·cyc",
        "/cycle",
        "/robot·ep"
    );
}

/// One swarm size's line of the table.
fn print_row(
    n: usize,
    (mw, direct, link, offers, secure): Setting,
    (cycles, t_repr): (u64, u64),
    m: &Measure,
    embedded: f64,
    count: bool,
) {
    let security = security_label(secure);
    let mw = middleware_label(mw, direct);
    let e = &m.summary.execution;
    let per_cycle = |u: &Usage| (u.user_s + u.sys_s) * 1e6 / cycles as f64;
    let robot_cycles = (n as u64 * cycles) as f64;
    let epochs = cycles / t_repr;
    println!(
        "{n:>6} {mw:>5} {link:>5} {offers:>7} {security:>8} {:>10.2} {:>9.1} {:>10.0} {:>9.1} {:>11.0} {:>11.0} {:>11} {:>12.1} {:>12.0} {:>10.1} {:>10} {:>9.1}",
        e.startup_s.unwrap_or(f64::NAN),
        m.wall_s,
        e.cycles_per_s,
        e.cycles_per_s * 0.011,
        embedded,
        per_cycle(&m.arena),
        m.router
            .as_ref()
            .map_or("-".to_string(), |r| format!("{:.0}", per_cycle(r))),
        (m.robots.user_s + m.robots.sys_s) * 1e6 / robot_cycles,
        100.0 * m.robots.sys_s / (m.robots.user_s + m.robots.sys_s).max(1e-9),
        m.robots.voluntary as f64 / robot_cycles,
        match m.datagrams.filter(|_| count) {
            Some(d) => format!("{:.0}", d as f64 / cycles as f64),
            None => "-".into(),
        },
        e.offers_heard as f64 / (n as u64 * epochs.max(1)) as f64,
    );
}

/// Makes the loopback of this (private) network namespace drop `percent` % of the UDP
/// datagrams it sends: an nftables `numgen random` rule.
fn drop_datagrams(percent: u32) -> Result<()> {
    let rule = format!("udp numgen random mod 100 < {percent} drop");
    for args in [
        "add table inet evoswarm_loss".to_string(),
        "add chain inet evoswarm_loss out { type filter hook output priority 0; }".into(),
        format!("add rule inet evoswarm_loss out meta l4proto {rule}"),
    ] {
        let st = std::process::Command::new("nft")
            .args(args.split(' '))
            .status()
            .context("running nft (nftables) for --loss")?;
        if !st.success() {
            bail!("nft {args}: {st}");
        }
    }
    Ok(())
}

/// What `bench distributed` measures besides the sizes.
#[derive(Clone, Debug)]
pub struct DistributedBench {
    /// Each link measured (`distributed.link`).
    pub links: Vec<Link>,
    /// Each way of passing offers measured (`distributed.offers`).
    pub offers: Vec<Offers>,
    /// Each middleware measured (`distributed.middleware`).
    pub middleware: Vec<Middleware>,
    /// DDS: each setting of `distributed.direct_send` measured.
    pub direct_send: Vec<bool>,
    /// Lockstep cycles per swarm.
    pub cycles: u64,
    pub bin_dir: Option<std::path::PathBuf>,
    pub netns: crate::ros::launch::NetNs,
    /// Percentage of the UDP datagrams dropped in the swarm's private namespace.
    pub loss: u32,
    /// The DDS Security settings measured, each beside the others (`None`: no security).
    pub security: Vec<Option<Protection>>,
    /// Also print each swarm's datagrams per cycle over time after its start.
    pub timeline: bool,
}

/// Every combination of the settings `b` measures, in the order of the table's rows.
fn settings(b: &DistributedBench) -> Vec<Setting> {
    let mut all = Vec::new();
    for &m in &b.middleware {
        // Direct send is DDS's; Zenoh gets one row.
        let directs = match m {
            Middleware::Dds => b.direct_send.clone(),
            Middleware::Zenoh => vec![true],
        };
        for d in directs {
            for &l in &b.links {
                for &o in &b.offers {
                    all.extend(b.security.iter().map(|&s| (m, d, l, o, s)));
                }
            }
        }
    }
    all
}

/// Runs the benchmark for each swarm size in `sizes` and each link and security setting of
/// `b`.
pub fn distributed(sizes: &[usize], b: &DistributedBench) -> Result<()> {
    let (cycles, loss) = (b.cycles, b.loss);
    let bins = crate::ros::launch::bin_dir(b.bin_dir.as_deref())?;
    let count_datagrams = prepare_network(b)?;
    let scratch = tempfile::Builder::new()
        .prefix("evoswarm-bench-")
        .tempdir()
        .context("creating the bench's scratch folder")?;
    let base = scratch.path();
    print_header(cycles, loss);
    let mut domain = 40;
    let mut failed = 0;
    let mut timelines = Vec::new();
    for (k, &n) in sizes.iter().enumerate() {
        let mut cfg = RunConfig {
            robots: n,
            cycles,
            ..RunConfig::default()
        };
        cfg.validate()?;
        crate::ros::arena::check(&cfg)?;
        // The same run embedded, for scale and as the reference.
        let mut swarm = crate::swarm::runner::Swarm::new(&cfg)?;
        let t = Instant::now();
        swarm.run(&mut ());
        let embedded = cycles as f64 / t.elapsed().as_secs_f64();
        for (mw, direct, link, offers, secure) in settings(b) {
            cfg.distributed.middleware = mw;
            cfg.distributed.direct_send = direct;
            cfg.distributed.link = link;
            cfg.distributed.offers = offers;
            // One folder per measurement: a size given twice starts afresh, not from the
            // state files of the first.
            let label = security_label(secure);
            let dir = base.join(format!("{k}-n{n}-{mw}-{direct}-{link}-{offers}-{label}"));
            let sampled = b.timeline && count_datagrams;
            let m = measure(&cfg, &bins, &dir, domain, (secure, sampled));
            domain += 1;
            let mut m = match m {
                Ok(m) => m,
                Err(e) => {
                    // A failed start is a result too (how reliable starts are is part of what
                    // this measures): its row says why, and the other rows are still measured.
                    failed += 1;
                    print_failure(n, (mw, direct, link, offers, secure), &e);
                    continue;
                }
            };
            let run = (cycles, cfg.brain.t_repr);
            let setting = (mw, direct, link, offers, secure);
            print_row(n, setting, run, &m, embedded, count_datagrams);
            if sampled {
                timelines.push((n, setting, std::mem::take(&mut m.timeline)));
            }
            if m.summary.checksum != swarm.checksum() {
                return Err(anyhow!(
                    "N = {n}, link {link}: the distributed run differs from the embedded one \
                     ({} vs {})",
                    m.summary.checksum,
                    swarm.checksum()
                ));
            }
        }
    }
    for (n, setting, samples) in &timelines {
        print_timeline(*n, *setting, samples);
    }
    print_footer();
    if failed > 0 {
        let kept = scratch.keep();
        bail!(
            "{failed} of the swarms above failed; their logs are kept in {}",
            kept.display()
        );
    }
    Ok(())
}

/// What the table's columns count.
fn print_footer() {
    println!(
        "(each distributed run checked equal to the embedded run of the same seed; run: from the\n \
         first process started to the arena's end, results folder written; packets: every UDP\n \
         datagram and TCP segment received in the swarm's namespace during the run, discovery\n \
         included; offers:\n \
         genome offers a robot received per reproduction epoch, its own excluded)"
    );
}

/// Enters the swarm's private network namespace (`--netns private`) and sets up `--loss`;
/// whether the datagrams counted are the swarm's own (only inside its private namespace).
fn prepare_network(b: &DistributedBench) -> Result<bool> {
    let private = b.netns == crate::ros::launch::NetNs::Private;
    if b.loss > 0 && !private {
        bail!(
            "--loss {} drops datagrams in the swarm's private namespace: it needs --netns \
             private",
            b.loss
        );
    }
    if private {
        crate::ros::launch::enter_private_netns_if_needed(&[])?;
    }
    if b.loss > 0 {
        drop_datagrams(b.loss)?;
    }
    Ok(private)
}

/// The row of a swarm that failed: why, in the last line of the error.
fn print_failure(n: usize, (mw, direct, link, offers, secure): Setting, e: &anyhow::Error) {
    let mw = middleware_label(mw, direct);
    let why = format!("{e:#}");
    let why = why
        .lines()
        .rev()
        .find(|l| !l.trim().is_empty())
        .unwrap_or("");
    println!(
        "{n:>6} {mw:>5} {link:>5} {offers:>7} {:>8}     failed: {why}",
        security_label(secure)
    );
}

/// The security column's word for a protection: `none`, `sign` or `encrypt`.
fn security_label(secure: Option<Protection>) -> String {
    secure.map_or("none".into(), |p| format!("{p:?}").to_lowercase())
}
