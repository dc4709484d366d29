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
