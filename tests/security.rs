//! DDS Security (issue 28, docs/SECURITY.md): a `launch --secure` swarm with attackers on its
//! domain. Each attacker is `evoswarm forge`, started in the swarm's own network namespace
//! before the swarm, with the credentials one kind of attacker has: none, another CA's, an
//! expired certificate from the swarm's own CA, and a real robot's (robot 3's) speaking for
//! the others; and one from another DDS implementation, Cyclone DDS without credentials
//! (`tests/interop/cyclone_forge.py`). The same attackers against a swarm without security
//! change its run, so the secure run equalling the embedded run says something.

use crate::distributed::{EVOLVING, bin_dir, embedded, in_private_netns, same_results, summary};
use crate::util::evoswarm_bin;
use std::path::{Path, PathBuf};

fn tmp(name: &str) -> PathBuf {
    crate::util::tmp("sec", name)
}

/// The swarm of these tests: 8 robots, 2000 evolving cycles.
fn run_args(seed: &str) -> Vec<String> {
    let mut a: Vec<String> = ["--seed", seed, "--set", "robots=8", "--set", "cycles=2000"]
        .map(String::from)
        .to_vec();
    a.extend(EVOLVING.iter().map(|s| s.to_string()));
    a
}

/// [`run_args`] for a secure swarm under attack. Attackers and nine nodes, debug builds, on
/// two cores: an epoch's offers may take longer than the default 2 s to arrive (the run waits
/// for them; it is the same run). Likewise a perception to a robot whose keys the arena does
/// not hold yet in the first cycles (docs/SECURITY.md, "What remains open"): the arena waits
/// for its answer.
fn secure_run_args(seed: &str) -> Vec<String> {
    let mut a = run_args(seed);
    a.extend(
        [
            "--set",
            "distributed.offer_timeout_s=10",
            "--set",
            "distributed.timeout_s=30",
        ]
        .map(String::from),
    );
    a
}

/// The configuration that `args` (a list of `--set key=value` and others) give a node.
fn config_of(args: &[String]) -> evoswarm::swarm::config::RunConfig {
    let set = args
        .windows(2)
        .filter(|w| w[0] == "--set")
        .map(|w| w[1].clone())
        .collect();
    evoswarm::swarm::config::Layers {
        set,
        ..Default::default()
    }
    .build()
    .unwrap()
}

/// The embedded run of `args` in `base/embedded`.
fn embedded_of(base: &Path, args: &[String]) {
    let argv: Vec<&str> = args.iter().map(String::as_str).collect();
    embedded(&base.join("embedded"), &argv);
}

fn keystore(args: &[&str]) {
    let o = std::process::Command::new(evoswarm_bin())
        .arg("keystore")
        .args(args)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

/// A shell word.
fn q(s: impl AsRef<str>) -> String {
    format!("'{}'", s.as_ref().replace('\'', r"'\''"))
}

/// The environment of an attacker with the credentials of `enclave` in `keystore`.
fn creds(keystore: &Path, enclave: &str) -> String {
    format!(
        "ROS_SECURITY_ENABLE=true ROS_SECURITY_STRATEGY=Enforce ROS_SECURITY_KEYSTORE={} \
         ROS_SECURITY_ENCLAVE_OVERRIDE={enclave}",
        q(keystore.display().to_string())
    )
}

/// One attacker of [`attacked`].
enum Attacker<'a> {
    /// `evoswarm forge` with this environment (credentials) and these extra arguments.
    Forge(String, Vec<&'a str>),
    /// `tests/interop/cyclone_forge.py`: Cyclone DDS, no credentials.
    Cyclone,
}

/// The command line of `tests/interop/cyclone_forge.py` against the swarm of `cfg` on
/// `domain`, with the offer it forges written to `offer`: the swarm's start genome at 90 % of
/// the highest plausible fitness, as `evoswarm forge` sends it by default.
fn cyclone_forge(cfg: &evoswarm::swarm::config::RunConfig, domain: u16, offer: &Path) -> String {
    let genome = evoswarm::swarm::contract::new_brains(cfg, 0..1)
        .unwrap()
        .remove(0)
        .genome()
        .clone();
    let forged = evoswarm::protocol::convert::offer_msg(&robot_node::GenomeOffer {
        robot: 0,
        cycle: 0,
        fitness: 0.9 * cfg.brain.fitness_bounds().1,
        genome,
    });
    std::fs::write(offer, serde_json::to_string(&forged).unwrap()).unwrap();
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/interop/cyclone_forge.py");
    format!(
        "python3 {} --domain {domain} --offer {} --robots {} --t-repr {} --cycles {} \
         --period-ns {} --seconds 120",
        q(script.display().to_string()),
        q(offer.display().to_string()),
        cfg.robots,
        cfg.brain.t_repr,
        cfg.cycles,
        (cfg.distributed.period_ms * 1e6) as u64
    )
}

/// Runs a launch (`launch_args` after the common ones) in a private namespace with the
/// attackers `forges` (each with its log name) started first; returns the attackers' logs by
/// name.
fn attacked(
    domain: u16,
    out: &Path,
    args: &[String],
    launch_args: &[&str],
    forges: &[(Attacker, &str)],
) -> Vec<(String, String)> {
    let secure = launch_args.contains(&"--secure");
    let me = q(evoswarm_bin());
    let common: String = args.iter().map(q).collect::<Vec<_>>().join(" ");
    let logs = out.with_extension("forges");
    std::fs::create_dir_all(&logs).unwrap();
    let mut script = String::from("P=\n");
    for (attacker, name) in forges {
        let command = match attacker {
            Attacker::Forge(env, extra) => {
                let extra: String = extra.iter().map(q).collect::<Vec<_>>().join(" ");
                format!(
                    "env ROS_DOMAIN_ID={domain} {env} {me} forge {common} {extra} --seconds 120"
                )
            }
            Attacker::Cyclone => cyclone_forge(
                &config_of(args),
                domain,
                &logs.join(format!("{name}.offer.json")),
            ),
        };
        script += &format!(
            "{command} > {log} 2>&1 & P=\"$P $!\"\n",
            log = q(logs.join(format!("{name}.log")).display().to_string())
        );
    }
    // The attackers are there before the swarm.
    script += "sleep 1\n";
    script += &format!(
        "{me} launch --quiet --netns host --domain-id {domain} --out {} --bin-dir {} {common} {}\n",
        q(out.display().to_string()),
        q(bin_dir().display().to_string()),
        launch_args.iter().map(q).collect::<Vec<_>>().join(" ")
    );
    script += "rc=$?\nkill $P 2>/dev/null\nwait\nexit $rc\n";
    let mut c = in_private_netns("sh");
    c.args(["-c", &script]);
    let o = c.output().unwrap();
    // Exit code 3: the run ended but deviated from the lockstep run (robots stood still).
    let code = o.status.code();
    assert!(
        code == Some(0) || (code == Some(3) && !secure),
        "the attacked launch failed ({code:?}): {}\narena log:\n{}",
        String::from_utf8_lossy(&o.stderr),
        std::fs::read_to_string(out.join("logs/arena.log")).unwrap_or_default()
    );
    forges
        .iter()
        .map(|(_, name)| {
            let log = std::fs::read_to_string(logs.join(format!("{name}.log"))).unwrap();
            (name.to_string(), log)
        })
        .collect()
}

/// Forged offers (a plausible fitness, the coming epochs, every robot's name) and operations
/// from participants without credentials, with another CA's, with an expired certificate and
/// with a real robot's credentials change nothing in a secure swarm: it is the embedded run,
/// line by line of its records. The robot-credentialed forgeries reach the arena, which passes
/// offers on (`distributed.offers = "relayed"`), and are dropped there, as speaking for another
/// robot.
#[test]
fn forgeries_change_nothing_in_a_secure_swarm() {
    let base = tmp("forged-secure");
    let ks = base.join("keystore");
    let other = base.join("other-ca");
    keystore(&["create", ks.to_str().unwrap(), "--robots", "8"]);
    keystore(&["create", other.to_str().unwrap(), "--robots", "8"]);
    // Robot 9 of the swarm's own CA, expired yesterday.
    keystore(&["enclave", ks.to_str().unwrap(), "/robot_9", "--expired"]);
    let args = secure_run_args("11");
    embedded_of(&base, &args);
    let out = base.join("secure");
    let logs = attacked(
        110,
        &out,
        &args,
        &["--secure", "--keystore", ks.to_str().unwrap()],
        &[
            (Attacker::Forge(String::new(), vec![]), "none"),
            (
                Attacker::Forge(creds(&other, "/robot_0"), vec![]),
                "other-ca",
            ),
            (Attacker::Forge(creds(&ks, "/robot_9"), vec![]), "expired"),
            (
                Attacker::Forge(creds(&ks, "/robot_3"), vec!["--except", "3"]),
                "robot-3",
            ),
        ],
    );
    same_results(&base.join("embedded"), &out);
    for (name, log) in &logs {
        assert!(
            log.contains("forged "),
            "forge {name} did not forge:\n{log}"
        );
    }
    // The unauthenticated ones never heard the swarm's clock; robot 3's did (it is a member).
    for (name, log) in &logs[..3] {
        assert!(log.contains("clock heard: no"), "{name}: {log}");
    }
    let r3 = &logs[3].1;
    assert!(r3.contains("clock heard: up to cycle"), "{r3}");
    // Its own permissions kept it from writing another robot's operations at all.
    assert!(r3.contains("left out"), "{r3}");
    let arena = std::fs::read_to_string(out.join("logs/arena.log")).unwrap();
    assert!(
        arena.contains("an offer in robot 0's name from a writer without its certificate"),
        "the arena did not drop robot 3's offers in other names:\n{arena}"
    );
    assert_eq!(summary(&out)["execution"]["runner"], "distributed");
}

/// Runs `attacker` against a swarm without security in `tmp(name)` on `domain` and checks
/// that it changed the run (it heard the clock; the checksum is not the embedded run's).
fn changes_a_swarm_without_security(name: &str, domain: u16, attacker: Attacker) {
    let base = tmp(name);
    let args = run_args("11");
    embedded_of(&base, &args);
    let out = base.join("open");
    let logs = attacked(domain, &out, &args, &[], &[(attacker, "attacker")]);
    let log = &logs[0].1;
    assert!(log.contains("clock heard: up to cycle"), "{log}");
    let (e, d) = (summary(&base.join("embedded")), summary(&out));
    assert_ne!(
        e["checksum"], d["checksum"],
        "the forgeries changed nothing"
    );
}

/// The same attackers against a swarm without security: the forged offers are adopted and the
/// run is not the embedded run (the control of the test above).
#[test]
fn forgeries_change_a_swarm_without_security() {
    changes_a_swarm_without_security("forged-open", 111, Attacker::Forge(String::new(), vec![]));
}

/// The attacker from another DDS implementation: Cyclone DDS without credentials forging
/// offers and operations in every robot's name changes nothing in a secure swarm, which is the
/// embedded run, and never hears its clock.
#[test]
fn a_cyclone_dds_participant_without_credentials_changes_nothing_in_a_secure_swarm() {
    let base = tmp("cyclone-forged-secure");
    let ks = base.join("keystore");
    keystore(&["create", ks.to_str().unwrap(), "--robots", "8"]);
    let args = secure_run_args("11");
    embedded_of(&base, &args);
    let out = base.join("secure");
    let logs = attacked(
        113,
        &out,
        &args,
        &["--secure", "--keystore", ks.to_str().unwrap()],
        &[(Attacker::Cyclone, "cyclone")],
    );
    let log = &logs[0].1;
    assert!(log.contains("cyclone_forge: ok: forged "), "{log}");
    assert!(log.contains("clock heard: no"), "{log}");
    same_results(&base.join("embedded"), &out);
}

/// The control of the test above: the same Cyclone DDS attacker changes a swarm without
/// security (it hears the clock and its offers are adopted).
#[test]
fn a_cyclone_dds_participant_changes_a_swarm_without_security() {
    changes_a_swarm_without_security("cyclone-forged-open", 114, Attacker::Cyclone);
}

/// `evoswarm launch --secure --keystore ks` of `args` into `out` on `domain`, waited for.
fn launch_secure(domain: u16, out: &Path, ks: &Path, args: &[&str]) -> std::process::Output {
    std::process::Command::new(evoswarm_bin())
        .args([
            "launch",
            "--quiet",
            "--domain-id",
            &domain.to_string(),
            "--out",
        ])
        .arg(out)
        .arg("--bin-dir")
        .arg(bin_dir())
        .args(args)
        .arg("--secure")
        .arg("--keystore")
        .arg(ks)
        .output()
        .unwrap()
}

/// A secure swarm with encrypted protection is the embedded run too, and a node whose
/// enclave is missing refuses to start under `ROS_SECURITY_STRATEGY=Enforce`, naming it.
#[test]
fn an_encrypted_swarm_is_the_embedded_run_and_a_missing_enclave_is_named() {
    let base = tmp("encrypted");
    let ks = base.join("keystore");
    keystore(&[
        "create",
        ks.to_str().unwrap(),
        "--robots",
        "4",
        "--protection",
        "encrypt",
    ]);
    let args: Vec<&str> = vec!["--seed", "5", "--set", "robots=4", "--set", "cycles=600"];
    embedded(&base.join("embedded"), &args);
    let out = base.join("secure");
    let o = launch_secure(112, &out, &ks, &args);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    same_results(&base.join("embedded"), &out);
    // Six robots, four enclaves: refused before anything starts.
    let six = ["--set", "robots=6", "--set", "cycles=10"];
    let o = launch_secure(112, &base.join("six"), &ks, &six);
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(
        !o.status.success() && e.contains("no enclave /robot_4"),
        "{e}"
    );
    // A node asked to enforce security without its enclave's files says which.
    let o = std::process::Command::new(bin_dir().join("robot_node"))
        .args(["--robot", "0", "--set", "robots=1"])
        .args(["--ros-args", "--enclave", "/robot_77"])
        .env("ROS_SECURITY_ENABLE", "true")
        .env("ROS_SECURITY_STRATEGY", "Enforce")
        .env("ROS_SECURITY_KEYSTORE", &ks)
        .env("ROS_DOMAIN_ID", "112")
        .output()
        .unwrap();
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(
        !o.status.success() && e.contains("enclave /robot_77"),
        "{e}"
    );
}

/// Issue 28: an independent secure peer. Debian's Cyclone DDS 0.10 (its security plugins,
/// `apt-get install cyclonedds-dev cyclonedds-tools`) reads a secure swarm's genome offers
/// with the keystore's tools enclave, and reads nothing without credentials
/// (`tests/interop/cyclone_secure/reader.c`).
///
/// Ignored: blocked. The handshakes now complete (vendor/README.md, patch 10), but Cyclone
/// refuses rustdds's data-writer crypto tokens ("Invalid Crypto token", code 115), so it reads
/// nothing (docs/SECURITY.md, "What remains open").
/// Run it with `cargo nextest run --run-ignored only -E 'test(cyclone_dds_with)'`.
#[test]
#[ignore = "blocked: Cyclone DDS 0.10 refuses rustdds's data-writer crypto tokens (docs/SECURITY.md)"]
fn cyclone_dds_with_the_swarms_credentials_reads_a_secure_swarm() {
    let base = tmp("cyclone-secure");
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/interop/cyclone_secure");
    let build = base.join("build");
    std::fs::create_dir_all(&build).unwrap();
    let ran = |c: &mut std::process::Command| {
        let o = c.output().unwrap();
        assert!(
            o.status.success(),
            "{c:?}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
    };
    ran(std::process::Command::new("idlc")
        .current_dir(&build)
        .arg(src.join("offer.idl")));
    ran(std::process::Command::new("cc")
        .current_dir(&build)
        .args(["-O1", "-o", "reader", "offer.c", "-I."])
        .arg(src.join("reader.c"))
        .arg("-lddsc"));
    let ks = base.join("keystore");
    keystore(&["create", ks.to_str().unwrap(), "--robots", "4"]);
    let reader = q(build.join("reader").display().to_string());
    let tools = q(ks.join("enclaves/tools").display().to_string());
    let (creds, none) = (base.join("creds.txt"), base.join("none.txt"));
    let script = format!(
        "export CYCLONEDDS_URI='<CycloneDDS><Domain><General><Interfaces><NetworkInterface \
         name=\"lo\"/></Interfaces><AllowMulticast>true</AllowMulticast></General></Domain></CycloneDDS>'\n\
         {reader} 113 25 {tools} > {c} 2>&1 & A=$!\n{reader} 113 25 > {n} 2>&1 & B=$!\nsleep 1\n\
         {me} launch --quiet --netns host --secure --keystore {k} --out {o} --bin-dir {b} \
         --set robots=4 --set cycles=3000 --set brain.t_repr=50 --domain-id 113\nrc=$?\n\
         wait $A $B\nexit $rc\n",
        c = q(creds.display().to_string()),
        n = q(none.display().to_string()),
        me = q(evoswarm_bin()),
        k = q(ks.display().to_string()),
        o = q(base.join("run").display().to_string()),
        b = q(bin_dir().display().to_string()),
    );
    let mut c = in_private_netns("sh");
    c.args(["-c", &script]);
    let o = c.output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let count = |f: &Path| -> u64 {
        let t = std::fs::read_to_string(f).unwrap();
        let line = t
            .lines()
            .find(|l| l.starts_with("offers "))
            .unwrap_or_else(|| panic!("{t}"));
        line.split_whitespace().nth(1).unwrap().parse().unwrap()
    };
    assert!(
        count(&creds) > 0,
        "the credentialed Cyclone participant read no offers"
    );
    assert_eq!(
        count(&none),
        0,
        "an unauthenticated Cyclone participant read offers"
    );
}
