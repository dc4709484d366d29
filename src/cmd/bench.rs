//! `evoswarm bench …`: throughput figures printed by the tool itself (never asserted in tests,
//! since the machines are shared and noisy; compare ratios measured in one run).

use crate::swarm::args::ConfigArgs;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use robot_node::mutation::mutate_translator;
use robot_node::{
    Brain, BrainConfig, Mode, MutationParams, Perception, dec, initial_translator_gene, universal,
};
use std::hint::black_box;
use std::path::PathBuf;
use std::sync::Arc;
use std::time::{Duration, Instant};

/// Calls `f` repeatedly for about `budget` and returns the mean time per call.
pub fn time_per_call(budget: Duration, mut f: impl FnMut()) -> Duration {
    // Warm-up, then batches until the budget is spent.
    f();
    let start = Instant::now();
    let mut n = 0u64;
    while start.elapsed() < budget {
        for _ in 0..8 {
            f();
        }
        n += 8;
    }
    start.elapsed() / n as u32
}

fn fmt(d: Duration) -> String {
    let ns = d.as_nanos() as f64;
    if ns < 1e3 {
        format!("{ns:.0} ns")
    } else if ns < 1e6 {
        format!("{:.2} µs", ns / 1e3)
    } else {
        format!("{:.2} ms", ns / 1e6)
    }
}

/// Genes as evolution makes them: bytes near 0 on the byte circle (rounded N(0, 4²)), and
/// uniformly random bytes.
fn genes(len: usize, rng: &mut ChaCha8Rng) -> [(&'static str, Vec<u8>); 2] {
    let evolved = (0..len)
        .map(|_| {
            let z: f64 = rng.sample(rand_distr::StandardNormal);
            ((z * 4.0).round() as i64).rem_euclid(256) as u8
        })
        .collect();
    let uniform = (0..len).map(|_| rng.random()).collect();
    [("near-0", evolved), ("uniform", uniform)]
}

/// `evoswarm bench brain`: decoding, translator mutation, one brain cycle, sensing analysis.
pub fn brain(budget: Duration) {
    decoding(budget);
    translator_mutation(budget);
    brain_cycle(budget);
    sensing_analysis(budget);
}

/// Decoding with `u`, and whether its cost per byte is linear in the gene's length.
fn decoding(budget: Duration) {
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    println!("decode with the universal translator u (dec(g, u)):");
    let mut per_byte = Vec::new();
    for len in [300usize, 3000] {
        for (name, g) in genes(len, &mut rng) {
            let t = time_per_call(budget, || {
                black_box(dec(black_box(&g), universal()));
            });
            let b = dec(&g, universal());
            let mb_s = len as f64 / t.as_secs_f64() / 1e6;
            println!(
                "  |g| = {len:>5} {name:>8}: {:>10} per decode, {mb_s:6.1} MB/s  ({} states, {} transitions)",
                fmt(t),
                b.len(),
                b.transition_count()
            );
            per_byte.push((name, len, t.as_secs_f64() / len as f64));
        }
    }
    for name in ["near-0", "uniform"] {
        let at = |l| {
            per_byte
                .iter()
                .find(|p| p.0 == name && p.1 == l)
                .expect("measured")
                .2
        };
        println!(
            "  cost per byte at 3000 / at 300 ({name}): {:.2}  (1.00 = linear)",
            at(3000) / at(300)
        );
    }
}

/// Translator mutation with its fixpoint iteration, from the start `(g₀, u)`.
fn translator_mutation(budget: Duration) {
    println!(
        "translator mutation with fixpoint iteration, from (g0, u), |g0| = {}:",
        initial_translator_gene().len()
    );
    for (label, eps) in [
        ("eps_trans = 1 permille (default)", 0.001),
        ("eps_trans = 2 percent", 0.02),
    ] {
        let p = MutationParams {
            epsilon: eps,
            ..MutationParams::TRANSLATOR
        };
        let mut rng = ChaCha8Rng::seed_from_u64(2);
        let (mut calls, mut decodings, mut changed) = (0u64, 0u64, 0u64);
        let t = time_per_call(budget, || {
            let mut g = initial_translator_gene().to_vec();
            let mut t = universal().clone();
            let r = mutate_translator(&mut g, &mut t, &p, 100, &mut rng);
            calls += 1;
            decodings += r.decodings as u64;
            changed += r.changed as u64;
        });
        println!(
            "  {label:>32}: {:>10} per mutation, {:.2} decodings on average, {:.0}% changed the translator",
            fmt(t),
            decodings as f64 / calls as f64,
            100.0 * changed as f64 / calls as f64
        );
    }
}

/// One brain cycle (act + develop) of a robot that has evolved for a while.
fn brain_cycle(budget: Duration) {
    let mut b = Brain::new(
        0,
        7,
        Arc::new(BrainConfig {
            mode: Mode::Flexible,
            ..BrainConfig::default()
        }),
    );
    let mut cycle = 0u64;
    let perceive = |c: u64| Perception {
        ir: [(c * 7 % 256) as u8, 0, 3, (c % 40) as u8, 0, 9, 200],
        collisions: 0,
        passings: 0,
    };
    for _ in 0..50_000 {
        cycle += 1;
        b.step(cycle, &perceive(cycle));
    }
    let spread = b
        .behaviour_gene()
        .iter()
        .map(|&x| (x as i8).unsigned_abs())
        .max()
        .unwrap_or(0);
    println!(
        "evolved behaviour gene after 50,000 cycles (seed 7): |g| = {}, bytes within ±{spread} of 0 (mod 256)",
        b.behaviour_gene().len()
    );
    let t = time_per_call(budget, || {
        cycle += 1;
        black_box(b.step(cycle, &perceive(cycle)));
    });
    println!(
        "brain cycle (act + develop, after 50,000 cycles: {} states, |g| = {}): {} per cycle",
        b.behaviour().len(),
        b.behaviour_gene().len(),
        fmt(t)
    );
}

/// The exact sensing analysis (`robot_node::analysis`) of automata decoded from genes that
/// mutation M grew (as gpm-stats makes them).
fn sensing_analysis(budget: Duration) {
    for events in [300, 3000] {
        let genes =
            crate::cmd::gpm_stats::grown_genes(200, events, 1, &crate::cmd::gpm_stats::growth());
        let automata: Vec<robot_node::Marb> = genes.iter().map(|g| dec(g, universal())).collect();
        let undecided: u32 = automata
            .iter()
            .map(|a| robot_node::analysis::analyse(a).undecided)
            .sum();
        let mut k = 0;
        let t = time_per_call(budget, || {
            k = (k + 1) % automata.len();
            black_box(robot_node::analysis::analyse(&automata[k]));
        });
        println!(
            "sensing analysis of an automaton from a gene grown by {events} mutations ({:.1} states on average): {} per automaton, {undecided} of the 200 automata's questions undecided",
            automata.iter().map(|a| a.len()).sum::<usize>() as f64 / automata.len() as f64,
            fmt(t)
        );
    }
}

pub fn world(budget: Duration) -> anyhow::Result<()> {
    use arena_sim::{ArenaConfig, FieldConfig, World};
    println!("one world step (motion + collisions + all 7 sensors of every robot), paper density:");
    let mut base = None;
    for n in [30usize, 300, 3000] {
        let k = (n as f64 / 30.0).sqrt();
        let cfg = ArenaConfig {
            field: FieldConfig::scaled(k),
            ..ArenaConfig::default()
        };
        let mut w = World::random(&cfg, n, 1)?;
        let mut rng = ChaCha8Rng::seed_from_u64(2);
        let actions: Vec<Vec<_>> = (0..64)
            .map(|_| {
                (0..n)
                    .map(|_| arena_sim::Action::random(&mut rng))
                    .collect()
            })
            .collect();
        let mut i = 0;
        let t = time_per_call(budget, || {
            black_box(w.step(&actions[i % actions.len()]));
            i += 1;
        });
        let per_robot = t.as_secs_f64() / n as f64 * 1e9;
        let ratio = per_robot / *base.get_or_insert(per_robot);
        println!(
            "  N = {n:>5} ({:>6.0} × {:>5.0} mm): {:>10} per step, {per_robot:7.0} ns per robot  (× {ratio:.2} of N = 30)",
            cfg.field.width,
            cfg.field.height,
            fmt(t)
        );
    }
    Ok(())
}

/// Peak resident memory of this process so far, from `/proc/self/status` (Linux), in KiB.
pub fn peak_rss_kib() -> Option<u64> {
    let s = std::fs::read_to_string("/proc/self/status").ok()?;
    s.lines()
        .find_map(|l| l.strip_prefix("VmHWM:"))
        .and_then(|v| v.trim().trim_end_matches("kB").trim().parse().ok())
}

/// One whole run of `cfg` on this thread, without recording: cycles/s and the time of the run.
pub fn run(cfg: &crate::swarm::config::RunConfig) -> anyhow::Result<()> {
    use crate::swarm::contract::SwarmView;
    use crate::swarm::runner::Swarm;
    println!(
        "{} robots, {} cycles, {} GPM, seed {}, one thread, no recording:",
        cfg.robots, cfg.cycles, cfg.brain.mode, cfg.seed
    );
    let mut s = Swarm::new(cfg)?;
    let rss_before = peak_rss_kib();
    let start = Instant::now();
    let mut marks = Vec::new();
    let tenth = (cfg.cycles / 10).max(1);
    while s.cycle() < cfg.cycles {
        s.step();
        if s.cycle() % tenth == 0 {
            marks.push((s.cycle(), start.elapsed(), peak_rss_kib()));
        }
    }
    let el = start.elapsed().as_secs_f64();
    println!(
        "  {:.0} cycles/s, {:.0} robot-cycles/s; the run took {el:.2} s ({:.0}× the robots' real time of 11 ms per cycle)",
        cfg.cycles as f64 / el,
        (cfg.cycles * cfg.robots as u64) as f64 / el,
        cfg.cycles as f64 * 0.011 / el
    );
    println!(
        "  gate passings per 100 cycles {:.3}, checksum {}",
        s.totals().passings as f64 * 100.0 / cfg.cycles as f64,
        s.checksum()
    );
    let fmt_kib =
        |k: Option<u64>| k.map_or("?".to_string(), |k| format!("{:.1} MiB", k as f64 / 1024.0));
    println!(
        "  peak memory: {} before the loop; at each tenth of the run:",
        fmt_kib(rss_before)
    );
    let line: Vec<String> = marks.iter().map(|(_, _, m)| fmt_kib(*m)).collect();
    println!("    {}", line.join(", "));
    Ok(())
}
/// `bench run --results`: the same run as `evoswarm run` makes it, results folder and pictures
/// included (in a scratch folder, removed after), timed from the start to the last file.
pub fn run_with_results(cfg: &crate::swarm::config::RunConfig) -> anyhow::Result<()> {
    let scratch = tempfile::Builder::new()
        .prefix("evoswarm-bench-run-")
        .tempdir()?;
    let out = scratch.path().join("run");
    let stop = std::sync::atomic::AtomicBool::new(false);
    let start = Instant::now();
    let summary = crate::cmd::run::run_to(cfg, &out, true, &stop)?;
    let el = start.elapsed().as_secs_f64();
    let mut bytes = 0;
    let mut files = 0;
    for e in std::fs::read_dir(&out)? {
        let m = e?.metadata()?;
        if m.is_file() {
            bytes += m.len();
            files += 1;
        }
    }
    println!(
        "as `evoswarm run` makes it, with its results folder ({files} files, {:.1} MiB: time \
         series, trajectory, summary, best automaton, pictures):",
        bytes as f64 / (1024.0 * 1024.0)
    );
    println!(
        "  the run took {el:.2} s ({:.0} cycles/s), checksum {}",
        cfg.cycles as f64 / el,
        summary.checksum
    );
    Ok(())
}

/// `evoswarm bench`.
#[derive(clap::Args)]
pub struct BenchArgs {
    #[command(subcommand)]
    pub what: BenchWhat,
    /// Measuring time per figure, in seconds.
    #[arg(long, default_value_t = 0.5, global = true)]
    pub seconds: f64,
}

#[derive(clap::Subcommand)]
pub enum BenchWhat {
    /// Decode throughput for genes of 300 and 3,000 bytes, the translator fixpoint, a brain cycle.
    Brain,
    /// Cost of one world step per robot for 30, 300 and 3,000 robots at the paper's density.
    World,
    /// One whole run on one thread without recording (default: the paper's 30 robots × 300,000 cycles).
    Run {
        #[command(flatten)]
        cfg: ConfigArgs,
        /// Time the run as `evoswarm run` makes it, with its results folder (time series,
        /// trajectory, summary, best automaton, pictures) in a scratch folder, beside the run
        /// alone.
        #[arg(long)]
        results: bool,
    },
    /// Lockstep cycles/s, start-up time and CPU per process of distributed swarms (N robot processes).
    Distributed {
        /// Swarm sizes (comma separated).
        #[arg(long, value_delimiter = ',', default_value = "10,30,60")]
        robots: Vec<usize>,
        /// Cycles per size (long enough to see the steady state after discovery; 300000: the
        /// main job, `evoswarm launch`, whole).
        #[arg(long, default_value_t = 10000)]
        cycles: u64,
        #[arg(long, value_enum, default_value = "private")]
        netns: crate::ros::launch::NetNs,
        /// Folder of the arena_node and robot_node binaries (default: next to evoswarm).
        #[arg(long)]
        bin_dir: Option<PathBuf>,
        /// Drop this percentage of the UDP datagrams in the swarm's network namespace (an
        /// nftables rule; needs `nft`).
        #[arg(long, default_value_t = 0, value_parser = clap::value_parser!(u32).range(0..=90))]
        loss: u32,
        /// How the robots' bodies reach the arena (`distributed.link`), each measured (comma
        /// separated); `--loss` drops only UDP datagrams, so only DDS's.
        #[arg(long, value_enum, value_delimiter = ',', default_value = "dds,local")]
        link: Vec<crate::swarm::config::Link>,
        /// How genome offers reach the robots (`distributed.offers`), each measured (comma
        /// separated).
        #[arg(long, value_enum, value_delimiter = ',', default_value = "relayed")]
        offers: Vec<crate::swarm::config::Offers>,
        /// The middleware (`distributed.middleware`), each measured (comma separated); with
        /// zenoh the bench starts a router per swarm.
        #[arg(long, value_enum, value_delimiter = ',', default_value = "dds")]
        middleware: Vec<crate::swarm::config::Middleware>,
        /// DDS: `distributed.direct_send`, each measured (comma separated: `true,false` puts
        /// the event loop's path beside it, as `dds-q`).
        #[arg(long, value_delimiter = ',', default_value = "true")]
        direct_send: Vec<bool>,
        /// Also print each swarm's datagrams per second and per cycle over time after its
        /// start, in windows of 2 s (how discovery settles).
        #[arg(long)]
        timeline: bool,
        /// Also measure each swarm with DDS Security (a new keystore per swarm), with each
        /// protection of --protection, beside the swarm without.
        #[arg(long)]
        secure: bool,
        /// The protections that --secure measures (comma separated).
        #[arg(
            long,
            value_enum,
            value_delimiter = ',',
            default_value = "sign,encrypt",
            requires = "secure"
        )]
        protection: Vec<crate::ros::keystore::Protection>,
    },
}

impl BenchArgs {
    pub fn run(self) -> anyhow::Result<()> {
        let (what, seconds) = (self.what, self.seconds);
        anyhow::ensure!(
            seconds.is_finite() && seconds > 0.0 && seconds <= 600.0,
            "--seconds = {seconds} is out of range (allowed: > 0 and <= 600)"
        );
        let budget = std::time::Duration::from_secs_f64(seconds);
        match what {
            BenchWhat::Brain => {
                brain(budget);
                Ok(())
            }
            BenchWhat::World => world(budget),
            BenchWhat::Run { cfg, results } => {
                let cfg = cfg.layers()?.build()?;
                self::run(&cfg)?;
                if results {
                    self::run_with_results(&cfg)?;
                }
                Ok(())
            }
            BenchWhat::Distributed {
                robots,
                cycles,
                netns,
                bin_dir,
                loss,
                link,
                offers,
                middleware,
                direct_send,
                timeline,
                secure,
                protection,
            } => {
                let mut security = vec![None];
                if secure {
                    security.extend(protection.into_iter().map(Some));
                }
                crate::ros::bench::distributed(
                    &robots,
                    &crate::ros::bench::DistributedBench {
                        links: link,
                        offers,
                        middleware,
                        direct_send,
                        cycles,
                        bin_dir,
                        netns,
                        loss,
                        security,
                        timeline,
                    },
                )
            }
        }
    }
}
