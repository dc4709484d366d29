//! `evoswarm`: the command-line tool of the evoswarm project.
//!
//! Subcommands work on automata in the text form (`encode`, `decode`, `trace`, `draw`) and print
//! benchmark figures (`bench`). Errors are printed with their causes and exit non-zero.

use clap::{Parser, Subcommand};
use evoswarm::args::{ConfigArgs, OutputArgs};
use evoswarm::automata_cmd::{self, Kind};
use evoswarm::{bench, io, world_cmd};
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Duration;

#[derive(Parser)]
#[command(
    name = "evoswarm",
    version,
    about = "Decentralized online evolution of robot swarms with a completely evolvable genotype-phenotype mapping"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run a swarm evolving in one process (defaults: the paper's 30 robots, 300,000 cycles, flexible GPM).
    Run {
        #[command(flatten)]
        cfg: ConfigArgs,
        #[command(flatten)]
        output: OutputArgs,
        /// Continue the run in DIR from its newest checkpoint (its config.toml; no other
        /// configuration flags), to the results it would have had without stopping.
        #[arg(long, value_name = "DIR", conflicts_with = "out")]
        resume: Option<PathBuf>,
        #[command(flatten)]
        watch: evoswarm::run_cmd::WatchArgs,
    },
    /// Run a distributed swarm: an arena process and one ROS 2 robot process per robot, in a
    /// private network namespace, each logging to the results folder's logs/ (defaults: the
    /// paper's 30 robots and 300,000 cycles).
    Launch {
        /// Number of robot processes (the same as --set robots=N).
        #[arg(long)]
        robots: Option<usize>,
        #[command(flatten)]
        cfg: ConfigArgs,
        #[command(flatten)]
        output: OutputArgs,
        /// private: a network namespace of the swarm's own (no root needed, nothing changes on
        /// the host); host: the host's network.
        #[arg(long, value_enum, default_value = "private")]
        netns: evoswarm::ros::launch::NetNs,
        /// DDS domain id (default: ROS_DOMAIN_ID, else 0).
        #[arg(long, value_parser = clap::value_parser!(u16).range(0..=232))]
        domain_id: Option<u16>,
        /// Folder of the arena_node and robot_node binaries (default: next to evoswarm).
        #[arg(long)]
        bin_dir: Option<PathBuf>,
        /// Continue the interrupted run in DIR from its newest checkpoint, the robots from
        /// their states of that cycle (its logs/launch.toml; no other configuration flags).
        #[arg(long, value_name = "DIR", conflicts_with_all = ["out", "robots"])]
        resume: Option<PathBuf>,
        /// Start only robots FIRST..LAST (inclusive) here, for a swarm spread over hosts: each
        /// host launches its part with the same configuration and DDS domain (default: all).
        #[arg(long, value_name = "FIRST..LAST", value_parser = evoswarm::ros::launch::parse_ids)]
        robot_ids: Option<(u32, u32)>,
        /// Start no arena here (it runs on another host); this host's robots end with its run.
        #[arg(long)]
        no_arena: bool,
        /// Show the swarm live on a web page (the URL is printed): `evoswarm view` as one more
        /// node on the swarm's domain, its page served on the host.
        #[arg(long)]
        view: bool,
        /// Record every topic into <out>/rosbag2 (rosbag2 MCAP: `ros2 bag info/play`, Foxglove).
        #[arg(long)]
        record: bool,
        /// DDS Security (SROS2): every process authenticated with its own enclave of
        /// --keystore (default: a new keystore in <out>/keystore), unauthenticated participants
        /// shut out, and each robot speaking only for itself (docs/SECURITY.md).
        #[arg(long)]
        secure: bool,
        /// The keystore of --secure (`evoswarm keystore create`): an enclave per robot and the
        /// arena's, /arena.
        #[arg(long, value_name = "DIR", requires = "secure")]
        keystore: Option<PathBuf>,
        #[command(flatten)]
        serve: evoswarm::view::cmd::ServeArgs,
    },
    /// Watch a swarm on a web page: a live distributed swarm (no DIR: the swarm of the
    /// configuration on the DDS domain), or a finished run (a results folder or a recording)
    /// with a time slider.
    View {
        /// A results folder, a rosbag2 folder or an .mcap file (none: a live swarm).
        dir: Option<PathBuf>,
        #[command(flatten)]
        serve: evoswarm::view::cmd::ServeArgs,
        #[command(flatten)]
        cfg: ConfigArgs,
        /// DDS domain id of a live swarm (default: ROS_DOMAIN_ID, else 0).
        #[arg(long, value_parser = clap::value_parser!(u16).range(0..=232))]
        domain_id: Option<u16>,
        /// A finished run plays at real time × SPEED (0: as fast as it goes).
        #[arg(long, default_value_t = 1.0)]
        speed: f64,
    },
    /// Record every topic of a live distributed swarm into a rosbag2 folder (MCAP) until
    /// Ctrl-C or the end of its run.
    Record {
        /// The rosbag2 folder to create.
        #[arg(long)]
        out: PathBuf,
        #[command(flatten)]
        cfg: ConfigArgs,
        /// DDS domain id (default: ROS_DOMAIN_ID, else 0).
        #[arg(long, value_parser = clap::value_parser!(u16).range(0..=232))]
        domain_id: Option<u16>,
    },
    /// Play a recording: into the web view (default), or with --publish on its topics again,
    /// with /clock, at real time × --speed.
    Replay {
        /// An .mcap file, a rosbag2 folder or a results folder holding one.
        file: PathBuf,
        /// Real time × SPEED (0: as fast as it goes).
        #[arg(long, default_value_t = 1.0)]
        speed: f64,
        /// Publish the recorded topics on the DDS domain instead of showing them.
        #[arg(long)]
        publish: bool,
        /// DDS domain id for --publish (default: ROS_DOMAIN_ID, else 0).
        #[arg(long, value_parser = clap::value_parser!(u16).range(0..=232))]
        domain_id: Option<u16>,
        #[command(flatten)]
        serve: evoswarm::view::cmd::ServeArgs,
        #[command(flatten)]
        cfg: ConfigArgs,
    },
    /// Run a grid of configurations × seeds in parallel (resumable), e.g. the paper's three blocks.
    Sweep {
        #[command(flatten)]
        cfg: ConfigArgs,
        #[command(flatten)]
        sweep: SweepArgs,
    },
    /// Compare two selections of runs from sweep aggregates (Welch CI, Mann–Whitney U, effect sizes).
    Compare {
        /// FILE[:BLOCK[:EPS_LO-EPS_HI]], e.g. sweeps/paper/aggregate.csv:flexible:0.42-1.15
        a: evoswarm::compare::Selection,
        /// The second selection, e.g. sweeps/paper/aggregate.csv:fixed
        b: evoswarm::compare::Selection,
        /// The column of aggregate.csv to compare.
        #[arg(long, value_enum, default_value_t = evoswarm::compare::Metric::GatePassingsPer100Cycles)]
        metric: evoswarm::compare::Metric,
    },
    /// Show an earlier run's summary and draw its pictures again.
    Inspect {
        /// A results folder written by `evoswarm run`.
        dir: PathBuf,
    },
    /// Print a gene that the universal translator u decodes to the automaton in FILE.
    Encode {
        /// Automaton in the text form (`-` for standard input).
        file: PathBuf,
        /// Automaton kind (default: mapt for *.mapt files, else marb).
        #[arg(long, value_enum)]
        kind: Option<Kind>,
        /// Which universal translator u: triples or blocks (brain.universal).
        #[arg(long, default_value_t = robot_node::Universal::default())]
        universal: robot_node::Universal,
    },
    /// Decode a gene (decimal bytes) into an automaton and print it in the text form.
    Decode {
        /// File of decimal bytes separated by spaces, commas or newlines (`-` for standard input).
        gene: PathBuf,
        /// What to decode into.
        #[arg(long, value_enum, default_value = "marb")]
        kind: Kind,
        /// Translator (MAPT text form) to decode with (default: the universal translator u).
        #[arg(long)]
        translator: Option<PathBuf>,
        /// Which universal translator u without --translator: triples or blocks.
        #[arg(long, default_value_t = robot_node::Universal::default(), conflicts_with = "translator")]
        universal: robot_node::Universal,
    },
    /// Run a behaviour automaton on rows of 7 sensor values and print `<state> <operation>` per row.
    Trace {
        /// Behaviour automaton (MARB text form).
        file: PathBuf,
        /// CSV with rows of 7 sensor values (h1..h7, each 0..=255).
        #[arg(long)]
        sensors: PathBuf,
    },
    /// Print an automaton as Graphviz DOT, and write SVG where Graphviz is installed.
    Draw {
        file: PathBuf,
        #[arg(long, value_enum)]
        kind: Option<Kind>,
        /// SVG output path (default: FILE with extension .svg).
        #[arg(long)]
        svg: Option<PathBuf>,
        /// Only the states reachable from the initial state (the part that can ever run).
        #[arg(long)]
        reachable: bool,
    },
    /// Print the 7 sensor values of every robot of a scene (TOML: [[robot]] x, y, heading; optional [field]).
    Sense {
        #[arg(long)]
        scene: PathBuf,
    },
    /// Run one robot with a behaviour automaton alone in the field and draw its trajectory (SVG
    /// and PNG, the start marked with an X), as the paper's Fig. 7–9.
    Solo {
        /// Behaviour automaton (MARB text form), e.g. a run's best.marb.
        automaton: PathBuf,
        #[arg(long, default_value_t = 5000)]
        cycles: u64,
        /// Seed of the start pose (drawn as a run places its robots).
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Picture path; .svg and .png are written beside each other (default:
        /// AUTOMATON-solo.svg/.png next to the automaton).
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Draw a recorded trajectory file (CSV robot,cycle,x,y,heading) as SVG and PNG.
    DrawTrajectory {
        file: PathBuf,
        /// Only these robots (comma separated ids).
        #[arg(long, value_delimiter = ',')]
        robots: Option<Vec<u32>>,
        /// Output path without extension (default: FILE without its extension).
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Print the universal translator u (text form) or its self-reproducing gene g0.
    Universal {
        /// Print g0 instead of u.
        #[arg(long)]
        gene: bool,
        /// Which one: triples or blocks (brain.universal).
        #[arg(long, default_value_t = robot_node::Universal::default())]
        name: robot_node::Universal,
    },
    /// What each universal translator makes of the genes mutation M grows (the share of `true`
    /// edges and of sensing automata, under the paper's finishing rule and the rule before
    /// issue 10), and how robust its decodings are to one mutation event (byte and gene scope).
    GpmStats {
        /// Genes per length.
        #[arg(long, default_value_t = 2000)]
        genes: usize,
        /// Mutation events grown per gene (a run has cycles / t_mut = 3,000), comma-separated.
        #[arg(long, value_delimiter = ',', default_value = "300,3000")]
        events: Vec<u64>,
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Gene-changing mutation events per grown gene in the robustness table (100 × as many
        /// for each hand-written behaviour).
        #[arg(long, default_value_t = 5)]
        mutations: usize,
    },
    /// DDS Security keystores in the SROS2 layout (docs/SECURITY.md).
    Keystore {
        #[command(subcommand)]
        what: KeystoreWhat,
    },
    /// Speak in other robots' names on a swarm's DDS domain (the attacker of the security
    /// tests): genome offers with a plausible fitness and operations. Its credentials are
    /// whatever ROS_SECURITY_* give it.
    Forge {
        #[command(flatten)]
        cfg: ConfigArgs,
        /// DDS domain id (default: ROS_DOMAIN_ID, else 0).
        #[arg(long, value_parser = clap::value_parser!(u16).range(0..=232))]
        domain_id: Option<u16>,
        /// The robots to speak for (comma separated; default: every robot of the configuration).
        #[arg(long = "as", value_name = "IDS", value_delimiter = ',')]
        targets: Vec<u32>,
        /// Leave these robots out of the default --as (comma separated).
        #[arg(
            long,
            value_name = "IDS",
            value_delimiter = ',',
            conflicts_with = "targets"
        )]
        except: Vec<u32>,
        /// The fitness claimed (default: 90 % of the highest plausible fitness).
        #[arg(long)]
        fitness: Option<f64>,
        /// How long to forge, in seconds.
        #[arg(long, default_value_t = 30.0)]
        seconds: f64,
        /// The DDS Security enclave (as --ros-args --enclave).
        #[arg(long)]
        enclave: Option<String>,
    },
    /// Benchmarks that print their figures.
    Bench {
        #[command(subcommand)]
        what: BenchWhat,
        /// Measuring time per figure, in seconds.
        #[arg(long, default_value_t = 0.5, global = true)]
        seconds: f64,
    },
}

/// What `evoswarm sweep` runs besides the configuration: which blocks, how many seeds, where.
#[derive(clap::Args)]
struct SweepArgs {
    /// The paper's blocks: flexible (50 eps_trans values from 0.01 to 2.00 permille), fixed
    /// (M at eps = 5 permille), mold (the M_old stand-in), paper (all three), or question
    /// (the 18 eps_trans values within 0.42..1.15 permille against fixed, as many runs each).
    #[arg(long)]
    preset: Option<String>,
    /// A grid axis KEY=V1,V2,... (repeatable; the grid is their product). With --preset, the
    /// preset's blocks are run at every point of the grid (blocks named <block>+<point>).
    #[arg(long, value_name = "KEY=V1,V2,...")]
    vary: Vec<String>,
    /// Seeds 1..=N per point (presets: per eps_trans value; the single-setting blocks get
    /// 50 × N so that every block has as many runs; default 10, the paper's).
    #[arg(long, default_value_t = 10)]
    runs: u64,
    /// Cycles per run (default: the configuration's, the paper's 300,000).
    #[arg(long)]
    cycles: Option<u64>,
    /// Worker threads (default: all cores).
    #[arg(long)]
    jobs: Option<usize>,
    /// Sweep folder (default: sweeps/<preset>); rerun with the same arguments to resume.
    #[arg(long)]
    out: Option<PathBuf>,
    /// Run only shard I of N (runs k with k mod N = I − 1, in definition order), anywhere: no
    /// aggregate; join the shards' folders with --merge.
    #[arg(long, value_name = "I/N", conflicts_with = "merge")]
    shard: Option<evoswarm::sweep::Shard>,
    /// Join the run folders of shards (same sweep arguments) into --out and write the
    /// aggregate, the same as one sweep run in one place; runs nothing.
    #[arg(long, value_name = "DIR", num_args = 1..)]
    merge: Vec<PathBuf>,
    #[arg(long)]
    quiet: bool,
}

#[derive(Subcommand)]
enum KeystoreWhat {
    /// A new keystore in DIR: one CA, the governance, and the enclaves /robot_0 … /robot_<N-1>,
    /// /arena and /tools, each with the permissions of its role.
    Create {
        dir: PathBuf,
        /// Robots in the swarm (an enclave each).
        #[arg(long)]
        robots: usize,
        /// sign: authenticated and tamper-proof; encrypt: also confidential.
        #[arg(long, value_enum, default_value = "sign")]
        protection: evoswarm::keystore::Protection,
        /// Validity of the certificates and permissions, in days.
        #[arg(long, default_value_t = 3650, value_parser = clap::value_parser!(u32).range(1..=36500))]
        days: u32,
    },
    /// Add (or renew) enclave NAME (/robot_<i>, /arena, or a tools name) to the keystore in
    /// DIR, signed by its CA.
    Enclave {
        dir: PathBuf,
        name: String,
        /// Validity of the certificate and permissions, in days.
        #[arg(long, default_value_t = 3650, value_parser = clap::value_parser!(u32).range(1..=36500))]
        days: u32,
        /// A certificate that expired yesterday, its permissions still valid (to test that a
        /// swarm refuses it).
        #[arg(long)]
        expired: bool,
    },
}

#[derive(Subcommand)]
enum BenchWhat {
    /// Decode throughput for genes of 300 and 3,000 bytes, the translator fixpoint, a brain cycle.
    Brain,
    /// Cost of one world step per robot for 30, 300 and 3,000 robots at the paper's density.
    World,
    /// One whole run on one thread without recording (default: the paper's 30 robots × 300,000 cycles).
    Run {
        #[command(flatten)]
        cfg: ConfigArgs,
    },
    /// Lockstep cycles/s, start-up time and CPU per process of distributed swarms (N robot processes).
    Distributed {
        /// Swarm sizes (comma separated).
        #[arg(long, value_delimiter = ',', default_value = "10,30,60")]
        robots: Vec<usize>,
        /// Cycles per size (long enough to see the steady state after discovery).
        #[arg(long, default_value_t = 10000)]
        cycles: u64,
        #[arg(long, value_enum, default_value = "private")]
        netns: evoswarm::ros::launch::NetNs,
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
        link: Vec<evoswarm::config::Link>,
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
        protection: Vec<evoswarm::keystore::Protection>,
    },
}

fn keystore_cmd(what: KeystoreWhat) -> anyhow::Result<()> {
    use evoswarm::keystore::{self, Validity};
    match what {
        KeystoreWhat::Create {
            dir,
            robots,
            protection,
            days,
        } => {
            let v = Validity {
                days,
                expired: false,
            };
            keystore::create(&dir, robots, protection, v)?;
            println!(
                "keystore for {robots} robots ({protection:?} protection) in {}",
                dir.display()
            );
        }
        KeystoreWhat::Enclave {
            dir,
            name,
            days,
            expired,
        } => {
            let e = keystore::enclave(&dir, &name, Validity { days, expired })?;
            println!("enclave {name} in {}", e.display());
        }
    }
    Ok(())
}

fn bench_cmd(what: BenchWhat, seconds: f64) -> anyhow::Result<()> {
    anyhow::ensure!(
        seconds.is_finite() && seconds > 0.0 && seconds <= 600.0,
        "--seconds = {seconds} is out of range (allowed: > 0 and <= 600)"
    );
    let budget = Duration::from_secs_f64(seconds);
    match what {
        BenchWhat::Brain => {
            bench::brain(budget);
            Ok(())
        }
        BenchWhat::World => bench::world(budget),
        BenchWhat::Run { cfg } => bench::run(&cfg.layers()?.build()?),
        BenchWhat::Distributed {
            robots,
            cycles,
            netns,
            bin_dir,
            loss,
            link,
            secure,
            protection,
        } => {
            let mut security = vec![None];
            if secure {
                security.extend(protection.into_iter().map(Some));
            }
            evoswarm::ros::bench::distributed(
                &robots,
                &evoswarm::ros::bench::DistributedBench {
                    links: link,
                    cycles,
                    bin_dir,
                    netns,
                    loss,
                    security,
                },
            )
        }
    }
}

fn run(cli: Cli) -> anyhow::Result<ExitCode> {
    let done: anyhow::Result<()> = match cli.command {
        Command::Run {
            cfg,
            output,
            resume,
            watch,
        } => match resume {
            Some(dir) => {
                cfg.refuse_with("--resume")?;
                evoswarm::run_cmd::resume_cmd(&dir, output.quiet, &watch)
            }
            None => evoswarm::run_cmd::run_cmd(
                &cfg.layers()?,
                output.out.as_deref(),
                output.quiet,
                &watch,
            ),
        },
        Command::View {
            dir,
            serve,
            cfg,
            domain_id,
            speed,
        } => match dir {
            Some(d) => evoswarm::view::cmd::replay_view(&d, &cfg.layers()?, &serve, speed),
            None => {
                let domain = evoswarm::ros::domain_id(domain_id)?;
                evoswarm::ros::init_logging(None);
                evoswarm::view::cmd::live_view(&cfg.layers()?, domain, &serve)
            }
        },
        Command::Record {
            out,
            cfg,
            domain_id,
        } => {
            let domain = evoswarm::ros::domain_id(domain_id)?;
            evoswarm::ros::init_logging(None);
            let stop = evoswarm::signals::stop_flag()?;
            evoswarm::ros::tools::record(&cfg.layers()?.build()?, domain, &out, &stop).map(|_| ())
        }
        Command::Replay {
            file,
            speed,
            publish,
            domain_id,
            serve,
            cfg,
        } => {
            if publish {
                let domain = evoswarm::ros::domain_id(domain_id)?;
                evoswarm::ros::init_logging(None);
                evoswarm::view::check_speed(speed).map_err(|e| anyhow::anyhow!("--{e}"))?;
                let rec = evoswarm::bag::read(&file)?;
                let layers = cfg.layers()?;
                let stop = evoswarm::signals::stop_flag()?;
                let n =
                    evoswarm::ros::tools::publish(&rec, &layers.build()?, domain, speed, &stop)?;
                println!("published {n} messages on DDS domain {domain}");
                Ok(())
            } else {
                evoswarm::view::cmd::replay_view(&file, &cfg.layers()?, &serve, speed)
            }
        }
        Command::Launch {
            robots,
            cfg,
            output,
            netns,
            domain_id,
            bin_dir,
            resume,
            robot_ids,
            no_arena,
            view,
            record,
            serve,
            secure,
            keystore,
        } => {
            if resume.is_some() {
                cfg.refuse_with("--resume")?;
            }
            let mut layers = cfg.layers()?;
            if let Some(n) = robots {
                layers.set.insert(0, format!("robots={n}"));
            }
            let code = evoswarm::ros::launch::launch_cmd(&evoswarm::ros::launch::LaunchOptions {
                layers,
                out: output.out,
                quiet: output.quiet,
                netns,
                domain: domain_id,
                bin_dir,
                resume,
                robot_ids,
                arena: !no_arena,
                view: view.then_some(serve),
                record,
                secure: secure.then_some(keystore),
            })?;
            return Ok(code);
        }
        Command::Inspect { dir } => evoswarm::inspect::inspect_cmd(&dir),
        Command::Compare { a, b, metric } => evoswarm::compare::compare_cmd(&a, &b, metric),
        Command::Sweep { cfg, sweep } => sweep_cmd(cfg, sweep),
        Command::Encode {
            file,
            kind,
            universal,
        } => automata_cmd::encode_cmd(&file, kind, universal),
        Command::Decode {
            gene,
            kind,
            translator,
            universal,
        } => automata_cmd::decode_cmd(&gene, kind, translator.as_ref(), universal),
        Command::Trace { file, sensors } => automata_cmd::trace_cmd(&file, &sensors),
        Command::Draw {
            file,
            kind,
            svg,
            reachable,
        } => automata_cmd::draw_cmd(&file, kind, svg.as_ref(), reachable),
        Command::Sense { scene } => world_cmd::sense_cmd(&scene),
        Command::Solo {
            automaton,
            cycles,
            seed,
            out,
        } => evoswarm::solo::solo_cmd(&automaton, cycles, seed, out.as_deref()),
        Command::DrawTrajectory { file, robots, out } => {
            world_cmd::draw_trajectory_cmd(&file, robots.as_deref(), out.as_deref())
        }
        Command::Universal { gene, name } => {
            if gene {
                println!("{}", io::format_gene(name.initial_gene()));
            } else {
                print!("{}", robot_node::text::print(name.translator()));
            }
            Ok(())
        }
        Command::GpmStats {
            genes,
            events,
            seed,
            mutations,
        } => evoswarm::gpm_stats::gpm_stats_cmd(genes, &events, seed, mutations),
        Command::Bench { what, seconds } => bench_cmd(what, seconds),
        Command::Keystore { what } => keystore_cmd(what),
        Command::Forge {
            cfg,
            domain_id,
            targets,
            except,
            fitness,
            seconds,
            enclave,
        } => {
            let cfg = cfg.layers()?.build()?;
            let domain = evoswarm::ros::domain_id(domain_id)?;
            evoswarm::ros::init_logging(None);
            let fitness = fitness.unwrap_or(0.9 * cfg.brain.fitness_bounds().1);
            let targets = match targets.is_empty() {
                true => evoswarm::ros::forge::ForgeOptions::all_but(&cfg, &except),
                false => targets,
            };
            anyhow::ensure!(
                seconds.is_finite() && seconds > 0.0 && seconds <= 86_400.0,
                "--seconds = {seconds} is out of range (allowed: > 0 and <= 86400)"
            );
            let stop = evoswarm::signals::stop_flag()?;
            let opts = evoswarm::ros::forge::ForgeOptions {
                targets,
                fitness,
                seconds,
                enclave,
            };
            let f = evoswarm::ros::forge::forge(&cfg, domain, &opts, &stop)?;
            println!("{}", evoswarm::ros::forge::report(&f));
            Ok(())
        }
    };
    done.map(|()| ExitCode::SUCCESS)
}

fn sweep_cmd(cfg: ConfigArgs, args: SweepArgs) -> anyhow::Result<()> {
    use evoswarm::sweep;
    let SweepArgs {
        preset,
        vary,
        runs,
        cycles,
        jobs,
        out,
        shard,
        merge,
        quiet,
    } = args;
    anyhow::ensure!(
        cfg.seed.is_none(),
        "--seed: a sweep runs seeds 1..=--runs at every point"
    );
    anyhow::ensure!(
        (1..=100_000).contains(&runs),
        "--runs = {runs} is out of range (allowed: 1..=100000)"
    );
    let mut layers = cfg.layers()?;
    if let Some(c) = cycles {
        layers.set.push(format!("cycles={c}"));
    }
    let base = layers.build()?;
    let grid = sweep::grid(&vary, runs)?;
    let blocks = match &preset {
        Some(p) if vary.is_empty() => sweep::preset(p, runs)?,
        Some(p) => sweep::cross(sweep::preset(p, runs)?, &grid)?,
        None => vec![grid],
    };
    let total: u64 = blocks
        .iter()
        .map(|b| b.runs.saturating_mul(b.points.len() as u64))
        .fold(0, u64::saturating_add);
    anyhow::ensure!(
        total <= sweep::MAX_RUNS,
        "the sweep holds {total} runs (allowed: 1..={}); use fewer --runs or points",
        sweep::MAX_RUNS
    );
    let name = preset.clone().unwrap_or_else(|| "grid".into());
    let out = out.unwrap_or_else(|| PathBuf::from(format!("sweeps/{name}")));
    let jobs = jobs.unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    anyhow::ensure!(
        (1..=1024).contains(&jobs),
        "--jobs = {jobs} is out of range (allowed: 1..=1024)"
    );
    let def = sweep::Sweep {
        base: base.to_toml(),
        blocks,
    };
    let summaries = if merge.is_empty() {
        let stop = evoswarm::signals::stop_flag()?;
        sweep::run_sweep(&def, &out, jobs, quiet, &stop, shard)?
    } else {
        sweep::merge(&def, &out, &merge)?
    };
    if let Some(s) = shard {
        if !quiet {
            println!(
                "shard {}/{}: {} runs done in {}; join the shards with the same arguments and \
                 --merge DIR…",
                s.index,
                s.count,
                summaries.len(),
                out.display()
            );
        }
        return Ok(());
    }
    if !quiet {
        println!(
            "{} runs; aggregate in {}",
            summaries.len(),
            out.join("aggregate.csv").display()
        );
        print!("{}", std::fs::read_to_string(out.join("points.csv"))?);
    }
    Ok(())
}

fn main() -> ExitCode {
    match run(Cli::parse()) {
        Ok(code) => code,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}
