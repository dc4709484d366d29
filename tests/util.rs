//! Helpers every integration module shares: running `evoswarm` as a process, its output, and
//! fresh scratch folders per test process.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};

/// The `evoswarm` binary under test.
pub fn evoswarm_bin() -> &'static str {
    env!("CARGO_BIN_EXE_evoswarm")
}

/// Runs `evoswarm` with `args`, feeding `stdin`, and waits for it.
pub fn evoswarm(args: &[&str], stdin: Option<&str>) -> Output {
    let mut child = Command::new(evoswarm_bin())
        .args(args)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("spawn evoswarm");
    let mut input = child.stdin.take().expect("piped");
    input
        .write_all(stdin.unwrap_or("").as_bytes())
        .expect("write stdin");
    drop(input);
    child.wait_with_output().expect("wait")
}

/// Runs `evoswarm` with `args`, asserts success and returns its standard output.
pub fn ok(args: &[&str]) -> String {
    let o = evoswarm(args, None);
    assert!(o.status.success(), "evoswarm {args:?}: {}", stderr(&o));
    stdout(&o)
}

/// Asserts that `o` failed with `want` in its standard error; returns the standard error.
pub fn fails(o: &Output, want: &str) -> String {
    let e = stderr(o);
    assert!(!o.status.success(), "it succeeded: {e}");
    assert!(e.contains(want), "{e}");
    e
}

/// Rows of a run folder's time series so far.
pub fn rows(d: &Path) -> usize {
    std::fs::read_to_string(d.join("timeseries.csv")).map_or(0, |t| t.lines().count())
}

/// A number that differs from run to run (the tests print what they draw from it).
pub fn nanos() -> usize {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .unwrap()
        .subsec_nanos() as usize
}

/// Asserts that run folders `a` and `b` hold the same `files`, naming the first line that
/// differs.
pub fn same_files(a: &Path, b: &Path, files: &[&str]) {
    for f in files {
        let (x, y) = (
            std::fs::read_to_string(a.join(f)).unwrap(),
            std::fs::read_to_string(b.join(f)).unwrap(),
        );
        if let Some((k, (l, r))) = x
            .lines()
            .zip(y.lines())
            .enumerate()
            .find(|(_, (l, r))| l != r)
        {
            panic!("{f}: first difference at line {k}: {l} | {r}");
        }
        assert_eq!(x, y, "{f} differs");
    }
}

pub fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// A fresh (removed) folder `evoswarm-<area>-<pid>-<name>` in the temporary directory.
pub fn tmp(area: &str, name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("evoswarm-{area}-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

/// A file `name` with `content` in this test process's scratch folder.
pub fn scratch(name: &str, content: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("evoswarm-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let p = dir.join(name);
    std::fs::write(&p, content).expect("write scratch file");
    p
}

/// A summary without its `execution` key (what two runs of the same configuration share).
pub fn run_part(dir: &Path) -> serde_json::Value {
    let text = std::fs::read_to_string(dir.join("summary.json")).expect("summary.json");
    let mut v: serde_json::Value = serde_json::from_str(&text).expect("json");
    v.as_object_mut()
        .expect("object")
        .remove("execution")
        .expect("has execution");
    v
}

/// Fails the calling test, naming the Debian package, when none of `commands` is on the PATH
/// (the tests' system packages: `scripts/setup-tests` installs them).
pub fn need(commands: &[&str], package: &str) {
    let on_path = |c: &&str| {
        std::env::var_os("PATH")
            .is_some_and(|p| std::env::split_paths(&p).any(|d| d.join(c).is_file()))
    };
    assert!(
        commands.iter().any(on_path),
        "this test needs `{}` from the Debian package {package}: run scripts/setup-tests \
         (as root it installs it; otherwise `sudo apt-get install {package}`)",
        commands[0]
    );
}
