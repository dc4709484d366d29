//! The automaton tools of `evoswarm`, driven from the outside like a user would.

use std::io::Write;
use std::path::PathBuf;
use std::process::{Command, Output, Stdio};

pub fn evoswarm(args: &[&str], stdin: Option<&str>) -> Output {
    let mut child = Command::new(env!("CARGO_BIN_EXE_evoswarm"))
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

pub fn scratch(name: &str, content: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("evoswarm-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let p = dir.join(name);
    std::fs::write(&p, content).expect("write scratch file");
    p
}

fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}
fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

const FIG5A: &str = "# Fig. 5 (a)\nstate 1 Move(1)\nstate 2 TurnLeft(1)\n1 -> 2 : h1 > 30\n2 -> 1 : (h1 <= 30 OR h2 ~ 40)\n";

#[test]
fn encode_then_decode_gives_the_automaton_back() {
    let f = scratch("fig5a.marb", FIG5A);
    let enc = evoswarm(&["encode", f.to_str().unwrap()], None);
    assert!(enc.status.success(), "{}", stderr(&enc));
    let gene = stdout(&enc);
    assert!(
        gene.trim().split(' ').all(|w| w.parse::<u8>().is_ok()),
        "{gene}"
    );
    let dec = evoswarm(&["decode", "-"], Some(&gene));
    assert!(dec.status.success(), "{}", stderr(&dec));
    assert_eq!(stdout(&dec), FIG5A.trim_start_matches("# Fig. 5 (a)\n"));
}

#[test]
fn the_universal_translator_decodes_its_own_gene_to_itself() {
    let g0 = stdout(&evoswarm(&["universal", "--gene"], None));
    let u = stdout(&evoswarm(&["universal"], None));
    let dec = evoswarm(&["decode", "-", "--kind", "mapt"], Some(&g0));
    assert_eq!(stdout(&dec), u);
    // And with u given explicitly as a translator file.
    let uf = scratch("u.mapt", &u);
    let dec2 = evoswarm(
        &[
            "decode",
            "-",
            "--kind",
            "mapt",
            "--translator",
            uf.to_str().unwrap(),
        ],
        Some(&g0),
    );
    assert_eq!(stdout(&dec2), u);
}

#[test]
fn trace_prints_state_and_operation_per_row() {
    let f = scratch("trace.marb", FIG5A);
    let s = scratch(
        "rows.csv",
        "h1,h2,h3,h4,h5,h6,h7\n0,0,0,0,0,0,0\n31,0,0,0,0,0,0\n99,40,0,0,0,0,0\n99,0,0,0,0,0,0\n",
    );
    let o = evoswarm(
        &[
            "trace",
            f.to_str().unwrap(),
            "--sensors",
            s.to_str().unwrap(),
        ],
        None,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(
        stdout(&o),
        "1 Move(1)\n2 TurnLeft(1)\n1 Move(1)\n2 TurnLeft(1)\n"
    );
}

#[test]
fn draw_prints_dot() {
    let f = scratch("draw.marb", FIG5A);
    let o = evoswarm(&["draw", f.to_str().unwrap()], None);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stdout(&o).starts_with("digraph marb {"));
    assert!(stdout(&o).contains("q1 -> q2 [label=\"h1 > 30\"];"));
}

#[test]
fn bad_files_name_the_line_and_exit_non_zero() {
    let f = scratch("bad.marb", "state 1 Move(1)\n1 -> 3 : h1 > 30\n");
    let o = evoswarm(&["encode", f.to_str().unwrap()], None);
    assert!(!o.status.success());
    let e = stderr(&o);
    assert!(e.contains("bad.marb is not a valid marb file"), "{e}");
    assert!(e.contains("line 2: state 3 is not declared"), "{e}");
    let o = evoswarm(&["decode", "-"], Some("1 2 300"));
    assert!(!o.status.success());
    assert!(
        stderr(&o).contains("-:1: `300` is not a byte"),
        "{}",
        stderr(&o)
    );
    let s = scratch("bad.csv", "1,2,3,4,5,6,7\n1,2,3\n");
    let o = evoswarm(
        &[
            "trace",
            f.to_str().unwrap(),
            "--sensors",
            s.to_str().unwrap(),
        ],
        None,
    );
    assert!(!o.status.success());
}
