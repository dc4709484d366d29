//! The trajectory file (`trajectory.csv`): a self-describing CSV of robot poses. Two comment
//! lines name the format and the field it was recorded in, so that `evoswarm draw-trajectory`
//! and `inspect` can draw it without the run's configuration:
//!
//! ```text
//! # evoswarm trajectory v1
//! # field width=1440 height=980 middle_wall=true wall_x=720 gate_width=190 gate_y=490 robot_size=26
//! robot,cycle,x,y,heading
//! 0,297001,412.118,96.532,270.000
//! ```
//!
//! Positions in mm, headings in degrees counter-clockwise from +x.

use crate::util::draw::Track;
use anyhow::{Context, Result, bail};
use arena_sim::{ArenaConfig, Pose};
use serde::{Deserialize, Serialize, Serializer};
use std::collections::BTreeMap;

/// One row of a trajectory file.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct TrajectoryRow {
    pub robot: u32,
    pub cycle: u64,
    /// mm, written with three decimals.
    #[serde(serialize_with = "three_decimals")]
    pub x: f64,
    #[serde(serialize_with = "three_decimals")]
    pub y: f64,
    /// Degrees counter-clockwise from +x, written with three decimals.
    #[serde(serialize_with = "three_decimals")]
    pub heading: f64,
}

fn three_decimals<S: Serializer>(v: &f64, s: S) -> Result<S::Ok, S::Error> {
    s.collect_str(&format_args!("{v:.3}"))
}

impl TrajectoryRow {
    pub fn new(robot: usize, cycle: u64, p: &Pose) -> TrajectoryRow {
        TrajectoryRow {
            robot: robot as u32,
            cycle,
            x: p.x,
            y: p.y,
            heading: p.heading,
        }
    }
}

/// The two comment lines that open a trajectory file.
fn comment_lines(cfg: &ArenaConfig) -> String {
    let f = &cfg.field;
    format!(
        "# evoswarm trajectory v1\n# field width={} height={} middle_wall={} wall_x={} gate_width={} gate_y={} robot_size={}\n",
        f.width,
        f.height,
        f.middle_wall,
        f.wall_x(),
        f.gate_width,
        f.gate_y(),
        cfg.robot_size
    )
}

/// A whole trajectory file: the comment lines, the column names and `rows`.
pub fn write_trajectory(
    cfg: &ArenaConfig,
    rows: impl IntoIterator<Item = TrajectoryRow>,
) -> Result<Vec<u8>> {
    let mut out = comment_lines(cfg).into_bytes();
    let mut w = csv::Writer::from_writer(&mut out);
    for r in rows {
        w.serialize(r)?;
    }
    w.flush()?;
    drop(w);
    Ok(out)
}

/// The arena of a `# field key=value …` comment line; `at` names the place of an error.
fn read_field(rest: &str, at: &dyn Fn(String) -> anyhow::Error) -> Result<ArenaConfig> {
    let mut cfg = ArenaConfig::default();
    for kv in rest.split_whitespace() {
        let Some((key, v)) = kv.split_once('=') else {
            return Err(at(format!("expected key=value, found `{kv}`")));
        };
        let num = || {
            v.parse::<f64>()
                .map_err(|_| at(format!("{key} = `{v}` is not a number")))
        };
        match key {
            "width" => cfg.field.width = num()?,
            "height" => cfg.field.height = num()?,
            "wall_x" => cfg.field.wall_x = Some(num()?),
            "gate_width" => cfg.field.gate_width = num()?,
            "gate_y" => cfg.field.gate_y = Some(num()?),
            "robot_size" => cfg.robot_size = num()?,
            "middle_wall" => cfg.field.middle_wall = v == "true",
            _ => return Err(at(format!("unknown field key `{key}`"))),
        }
    }
    Ok(cfg)
}

/// Reads a trajectory file: the arena (field and robot size) and the tracks by robot id.
pub fn read_trajectory(text: &str, origin: &str) -> Result<(ArenaConfig, Vec<Track>)> {
    let mut cfg = ArenaConfig::default();
    for (k, line) in text.lines().enumerate() {
        if let Some(rest) = line.trim().strip_prefix("# field ") {
            cfg = read_field(rest, &|m| anyhow::anyhow!("{origin}:{}: {m}", k + 1))?;
        }
    }
    let mut tracks: BTreeMap<u32, Vec<Pose>> = BTreeMap::new();
    let mut r = csv::ReaderBuilder::new()
        .comment(Some(b'#'))
        .trim(csv::Trim::All)
        .from_reader(text.as_bytes());
    for row in r.deserialize::<TrajectoryRow>() {
        let row = row.map_err(|e| {
            let line = e.position().map_or(0, |p| p.line());
            anyhow::anyhow!("{origin}:{line}: {e} (columns: robot,cycle,x,y,heading)")
        })?;
        if ![row.x, row.y, row.heading].iter().all(|v| v.is_finite()) {
            bail!(
                "{origin}: robot {} at cycle {}: a pose that is not finite",
                row.robot,
                row.cycle
            );
        }
        tracks.entry(row.robot).or_default().push(Pose {
            x: row.x,
            y: row.y,
            heading: row.heading,
        });
    }
    if tracks.is_empty() {
        bail!("{origin}: no trajectory rows");
    }
    cfg.validate()
        .with_context(|| format!("{origin}: field header"))?;
    Ok((
        cfg,
        tracks
            .into_iter()
            .map(|(robot, poses)| Track { robot, poses })
            .collect(),
    ))
}

#[cfg(test)]
mod tests {
    use super::*;
    use arena_sim::FieldConfig;

    #[test]
    fn trajectory_files_round_trip() {
        let cfg = ArenaConfig::default();
        let pose = |x: f64| Pose {
            x,
            y: x + 1.0,
            heading: x + 2.0,
        };
        let rows = [
            TrajectoryRow::new(3, 1, &pose(1.0)),
            TrajectoryRow::new(0, 1, &pose(4.0)),
            TrajectoryRow::new(3, 2, &pose(7.0)),
        ];
        let bytes = write_trajectory(&cfg, rows).unwrap();
        let text = String::from_utf8(bytes).unwrap();
        assert!(
            text.contains("robot,cycle,x,y,heading\n3,1,1.000,2.000,3.000\n"),
            "{text}"
        );
        let (back, tracks) = read_trajectory(&text, "t").unwrap();
        assert_eq!(
            back,
            ArenaConfig {
                field: FieldConfig {
                    wall_x: Some(720.0),
                    gate_y: Some(490.0),
                    ..FieldConfig::default()
                },
                ..cfg
            }
        );
        assert_eq!(tracks.len(), 2);
        assert_eq!(tracks[1].robot, 3);
        assert_eq!(tracks[1].poses, vec![pose(1.0), pose(7.0)]);
        let e = read_trajectory("robot,cycle,x,y,heading\n0,1,2,x,4\n", "t.csv")
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("t.csv:2: ") && e.contains("field 3"), "{e}");
        let e = read_trajectory("robot,cycle,x,y,heading\n0,1,2,NaN,4\n", "t.csv")
            .unwrap_err()
            .to_string();
        assert!(e.contains("not finite"), "{e}");
    }
}
