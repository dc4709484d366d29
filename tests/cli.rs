//! The automaton tools of `evoswarm`, driven from the outside like a user would.

use crate::util::{evoswarm, fails, scratch, stderr, stdout};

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
fn each_universal_translator_decodes_its_own_gene_to_itself() {
    let mut seen = Vec::new();
    for name in ["triples", "blocks"] {
        let g0 = stdout(&evoswarm(&["universal", "--gene", "--name", name], None));
        let u = stdout(&evoswarm(&["universal", "--name", name], None));
        let dec = evoswarm(
            &["decode", "-", "--kind", "mapt", "--universal", name],
            Some(&g0),
        );
        assert_eq!(stdout(&dec), u, "{name}");
        // Each encodes Fig. 5a its own way, and decodes its own gene back.
        let f = scratch("fig5a-u.marb", FIG5A);
        let gene = stdout(&evoswarm(
            &["encode", f.to_str().unwrap(), "--universal", name],
            None,
        ));
        let back = evoswarm(&["decode", "-", "--universal", name], Some(&gene));
        assert_eq!(stdout(&back), FIG5A.trim_start_matches("# Fig. 5 (a)\n"));
        seen.push((g0, gene));
    }
    assert_ne!(seen[0], seen[1]);
    let bad = evoswarm(&["universal", "--name", "pairs"], None);
    assert!(
        stderr(&bad).contains("expected triples or blocks"),
        "{}",
        stderr(&bad)
    );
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
    let e = fails(&o, "bad.marb is not a valid marb file");
    assert!(e.contains("line 2: state 3 is not declared"), "{e}");
    fails(
        &evoswarm(&["decode", "-"], Some("1 2 300")),
        "-:1: `300` is not a byte",
    );
    // Issue 12: an empty gene printed nothing at all; the empty automaton is said.
    let o = evoswarm(&["decode", "-"], Some(""));
    assert!(o.status.success());
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(
        out.starts_with("# the empty automaton: no states (0 gene bytes)"),
        "{out}"
    );
    // A valid automaton with a bad sensor file: the CSV's line is named (the case used to trace
    // the invalid automaton above, so it passed whatever the CSV check did).
    let good = scratch("good.marb", FIG5A);
    let s = scratch("bad.csv", "1,2,3,4,5,6,7\n1,2,3\n");
    let o = evoswarm(
        &[
            "trace",
            good.to_str().unwrap(),
            "--sensors",
            s.to_str().unwrap(),
        ],
        None,
    );
    fails(&o, "bad.csv:2: expected 7 sensor values (h1..h7), found 3");
}

#[test]
fn inputs_past_their_bounds_are_refused_before_they_are_read_whole() {
    // Issue 12: encoding a 50 MB automaton peaked at 2.3 GB. Now a file past its bound is
    // refused by name, and an automaton whose gene no robot could carry is not encoded.
    let huge = format!("state 1 Stop\n{}", "#\n".repeat(3 << 20));
    let f = scratch("huge.marb", &huge);
    fails(
        &evoswarm(&["encode", f.to_str().unwrap()], None),
        "huge.marb holds more than 4194304 bytes (allowed for an automaton: 0..=4194304)",
    );
    // 255 states, each with 100 transitions of three comparisons: within the text bound, but
    // its gene is longer than a robot's.
    let mut text = String::new();
    for q in 1..=255 {
        text += &format!("state {q} Move(3)\n");
    }
    for q in 1..=255u32 {
        for k in 0..100u32 {
            text += &format!(
                "{q} -> {} : (h1 > {} AND (h2 < 9 OR h3 = 7))\n",
                (q + k) % 255 + 1,
                k % 255 + 1
            );
        }
    }
    assert!(text.len() < 4 << 20);
    let f = scratch("wide.marb", &text);
    let o = evoswarm(&["encode", f.to_str().unwrap()], None);
    let e = fails(
        &o,
        "wide.marb is too large for a robot: the encoded gene has",
    );
    assert!(e.contains("bytes (allowed: 0..=65536)"), "{e}");
    let gene = "7 ".repeat(65_537);
    fails(
        &evoswarm(&["decode", "-"], Some(&gene)),
        "-: the given gene has 65537 bytes (allowed: 0..=65536)",
    );
}

/// `evoswarm sense` on a scene file `name` with `scene`: its standard output (it must succeed).
fn sense(name: &str, scene: &str) -> String {
    let file = scratch(name, scene);
    let o = evoswarm(&["sense", "--scene", file.to_str().unwrap()], None);
    assert!(o.status.success(), "{}", stderr(&o));
    stdout(&o)
}

#[test]
fn sense_prints_seven_values_per_robot() {
    let two = sense(
        "scene.toml",
        "# Facing the right wall 50 mm away, and a robot in front of the gate.\n[[robot]]\nx = 1390\ny = 700\nheading = 0\n\n[[robot]]\nx = 620\ny = 490\nheading = 0\n",
    );
    assert_eq!(two, "134 96 78 0 0 0 78\n0 0 9 0 0 0 9\n");
    // A smaller field given in the scene.
    let small = sense(
        "small.toml",
        "[field]\nwidth = 500\nheight = 500\nmiddle_wall = false\n[[robot]]\nx = 450\ny = 250\nheading = 0\n",
    );
    assert_eq!(small, "134 96 78 0 0 0 78\n");
}

/// Regression (issue 10): a robot too far away to be read hid nothing, so the wall behind it was
/// sensed. The closest obstacle in the cone decides: here the robot, which reads 0 on sensor 2.
#[test]
fn sense_reads_the_closest_obstacle_not_the_wall_behind_a_robot() {
    let alone = sense(
        "alone.toml",
        "# Facing the right wall 200 mm away.\n[[robot]]\nx = 1240\ny = 700\nheading = 0\n",
    );
    assert_eq!(alone, "7 1 0 0 0 0 0\n");
    let between = sense(
        "between.toml",
        "# The same, with a robot 140 mm ahead, between the sensors and the wall.\n[[robot]]\nx = 1240\ny = 700\nheading = 0\n[[robot]]\nx = 1380\ny = 700\nheading = 0\n",
    );
    assert_eq!(between.lines().next(), Some("2 0 0 0 0 0 0"));
}

#[test]
fn bad_scenes_name_the_robot_and_the_field() {
    let cases = [
        (
            "[[robot]]\nx = 100\ny = 100\nheading = 0\n[[robot]]\nx = 1500\ny = 100\nheading = 0\n",
            "robot 1 at (1500, 100) does not fit inside the field (0..1440 × 0..980 mm",
        ),
        (
            "[[robot]]\nx = 100\ny = 100\nheading = 0\n[[robot]]\nx = 110\ny = 100\nheading = 0\n",
            "robot 1 overlaps robot 0",
        ),
        (
            "[[robot]]\nx = 100\ny = 100\nheading = 0\nz = 3\n",
            "robot 0: unknown field `z`",
        ),
        ("[field]\nwidht = 3\n", "unknown field `widht`"),
        (
            "[[robot]]\nx = 100\nheading = 0\n",
            "robot 0: missing field `y`",
        ),
    ];
    for (i, (text, want)) in cases.iter().enumerate() {
        let f = scratch(&format!("bad{i}.toml"), text);
        let o = evoswarm(&["sense", "--scene", f.to_str().unwrap()], None);
        assert!(!o.status.success());
        assert!(stderr(&o).contains(want), "case {i}: {}", stderr(&o));
    }
}

#[test]
fn draw_trajectory_writes_svg_and_png() {
    let f = scratch(
        "track.csv",
        "# evoswarm trajectory v1\n# field width=1440 height=980 middle_wall=true wall_x=720 gate_width=190 gate_y=490 robot_size=26\nrobot,cycle,x,y,heading\n0,1,100,100,0\n0,2,104,100,0\n1,1,500,500,90\n1,2,500,504,90\n",
    );
    let o = evoswarm(
        &["draw-trajectory", f.to_str().unwrap(), "--robots", "1"],
        None,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let svg = std::fs::read_to_string(f.with_extension("svg")).unwrap();
    assert!(
        svg.contains("500.00,480.00 500.00,476.00"),
        "only robot 1's track: {svg}"
    );
    assert!(!svg.contains("100.00,880.00"));
    assert!(f.with_extension("png").exists());
}

/// Issue 12: a trajectory file whose header gives a field of 10⁷ mm made `draw-trajectory` try
/// to allocate 225 TB for its picture; the header is validated like a configuration.
#[test]
fn draw_trajectory_refuses_a_header_field_past_its_bound() {
    let f = scratch(
        "huge-field.csv",
        "# evoswarm trajectory v1\n# field width=10000000 height=980 middle_wall=true wall_x=720 gate_width=190 gate_y=490 robot_size=26\nrobot,cycle,x,y,heading\n0,1,100,100,0\n",
    );
    fails(
        &evoswarm(&["draw-trajectory", f.to_str().unwrap()], None),
        "field header: field.width = 10000000 is out of range (allowed: > 0 and <= 100000 mm",
    );
    assert!(!f.with_extension("png").exists());
}

/// Issue 27: `evoswarm solo` runs one robot alone and draws its trajectory.
#[test]
fn solo_draws_one_robot_alone_and_reports_what_it_did() {
    let f = scratch(
        "solo-wall.marb",
        include_str!("../docs/results/baselines/wall-follower.marb"),
    );
    let out = f.with_file_name("solo-pic.svg");
    let o = evoswarm(
        &[
            "solo",
            f.to_str().unwrap(),
            "--cycles",
            "6000",
            "--seed",
            "1",
            "--out",
            out.to_str().unwrap(),
        ],
        None,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let text = stdout(&o);
    assert!(text.contains("6000 cycles alone"), "{text}");
    let passings: u32 = text
        .split(" gate passings")
        .next()
        .and_then(|s| s.rsplit(' ').next())
        .and_then(|n| n.parse().ok())
        .unwrap_or_else(|| panic!("{text}"));
    assert!(passings >= 2, "{text}");
    let svg = std::fs::read_to_string(&out).unwrap();
    assert!(
        svg.contains("<svg") && svg.contains("polyline"),
        "{svg:.200}"
    );
    assert!(std::fs::metadata(out.with_extension("png")).unwrap().len() > 1000);
    // A missing automaton is named.
    let bad = evoswarm(&["solo", "/nonexistent.marb"], None);
    assert!(!bad.status.success());
    assert!(
        stderr(&bad).contains("/nonexistent.marb"),
        "{}",
        stderr(&bad)
    );
}

/// Issue 27: `evoswarm gpm-stats` measures both translators and both readings of M.
#[test]
fn gpm_stats_prints_robustness_for_both_translators_and_readings() {
    let o = evoswarm(
        &[
            "gpm-stats",
            "--genes",
            "30",
            "--events",
            "300",
            "--mutations",
            "2",
        ],
        None,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let text = stdout(&o);
    for u in ["triples", "blocks"] {
        for scope in ["byte", "gene"] {
            let rows: Vec<&str> = text
                .lines()
                .filter(|l| l.starts_with(u) && l.split_whitespace().nth(1) == Some(scope))
                .collect();
            // Grown genes, the encoded wall follower and avoider (and blocks' positional one).
            assert_eq!(
                rows.len(),
                if u == "blocks" { 4 } else { 3 },
                "{u} {scope}: {text}"
            );
            for r in rows {
                let share: f64 = r
                    .split_whitespace()
                    .rev()
                    .nth(1)
                    .unwrap()
                    .trim_end_matches('%')
                    .parse()
                    .unwrap();
                assert!((0.0..=100.0).contains(&share), "{r}");
            }
        }
    }
}

/// The architecture stays as docs/ARCHITECTURE.md draws it (issue 29): no import circle
/// between the files or the folders of any crate, no folder importing one its `mod.rs` does
/// not allow, and no function over 80 lines without a reason beside it. The reader is
/// `scripts/architecture.py`.
#[test]
fn the_crates_have_no_import_circle_and_no_unexplained_long_function() {
    let o = std::process::Command::new("python3")
        .arg(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/scripts/architecture.py"
        ))
        .arg("--check")
        .output()
        .expect("python3 runs");
    assert!(
        o.status.success(),
        "scripts/architecture.py --check:\n{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
}

/// The architecture reader finds what it is there to find: a circle through a `use` and an
/// inline path, a folder importing what its `mod.rs` does not allow, a long function, and a
/// page whose import table is not the measured one.
#[test]
fn the_architecture_reader_finds_a_circle_a_forbidden_import_and_a_long_function() {
    let src = crate::util::tmp("architecture", "src");
    std::fs::create_dir_all(src.join("low")).unwrap();
    let w = |p: &str, t: &str| std::fs::write(src.join(p), t).unwrap();
    w("lib.rs", "pub mod a;\npub mod b;\npub mod low;\n");
    w("a.rs", "use crate::b::B;\npub struct A;\n");
    let body = "    let x = 1;\n".repeat(81);
    w(
        "b.rs",
        &format!("pub struct B;\nfn f() {{\n{body}    crate::a::A;\n}}\n"),
    );
    w(
        "low/mod.rs",
        "//! Low.\n//!\n//! May import: nothing of this crate.\n\npub mod c;\n",
    );
    w("low/c.rs", "use crate::a::A;\n");
    let doc = src.with_extension("md");
    let stale = format!(
        "<!-- imports: {} -->\n| old |\n<!-- /imports -->\n",
        src.display()
    );
    std::fs::write(&doc, stale).unwrap();
    let o = std::process::Command::new("python3")
        .arg(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/scripts/architecture.py"
        ))
        .arg("--check")
        .arg("--src")
        .arg(&src)
        .arg("--doc")
        .arg(&doc)
        .output()
        .expect("python3 runs");
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(!o.status.success(), "{out}");
    assert!(out.contains("circle: a.rs -> b.rs -> a.rs"), "{out}");
    assert!(out.contains("low/c.rs imports a.rs"), "{out}");
    assert!(out.contains("long function: b.rs f (84 lines)"), "{out}");
    assert!(out.contains("is not the measured one"), "{out}");
}
