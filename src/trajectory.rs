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

use crate::draw::Track;
use anyhow::{Context, Result, bail};
use arena_sim::{ArenaConfig, Pose};
use std::collections::BTreeMap;
use std::fmt::Write;

/// Writes the header of a trajectory file.
pub fn trajectory_header(cfg: &ArenaConfig) -> String {
    let f = &cfg.field;
    format!(
        "# evoswarm trajectory v1\n# field width={} height={} middle_wall={} wall_x={} gate_width={} gate_y={} robot_size={}\nrobot,cycle,x,y,heading\n",
        f.width,
        f.height,
        f.middle_wall,
        f.wall_x(),
        f.gate_width,
        f.gate_y(),
        cfg.robot_size
    )
}

/// One row of a trajectory file.
pub fn trajectory_row(out: &mut String, robot: usize, cycle: u64, p: &Pose) {
    let _ = writeln!(
        out,
        "{robot},{cycle},{:.3},{:.3},{:.3}",
        p.x, p.y, p.heading
    );
}

/// Reads a trajectory file: the arena (field and robot size) and the tracks by robot id.
pub fn read_trajectory(text: &str, origin: &str) -> Result<(ArenaConfig, Vec<Track>)> {
    let mut cfg = ArenaConfig::default();
    let mut tracks: BTreeMap<u32, Vec<Pose>> = BTreeMap::new();
    for (k, line) in text.lines().enumerate() {
        let line = line.trim();
        let at = |m: String| anyhow::anyhow!("{origin}:{}: {m}", k + 1);
        if let Some(rest) = line.strip_prefix("# field ") {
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
            continue;
        }
        if line.is_empty() || line.starts_with('#') || line.starts_with("robot,") {
            continue;
        }
        let cols: Vec<&str> = line.split(',').collect();
        if cols.len() != 5 {
            return Err(at(format!(
                "expected 5 columns robot,cycle,x,y,heading, found {}",
                cols.len()
            )));
        }
        let robot = cols[0]
            .trim()
            .parse::<u32>()
            .map_err(|_| at(format!("robot `{}` is not an id", cols[0])))?;
        let f = |i: usize, name: &str| {
            cols[i]
                .trim()
                .parse::<f64>()
                .ok()
                .filter(|v| v.is_finite())
                .ok_or_else(|| at(format!("{name} `{}` is not a finite number", cols[i])))
        };
        tracks.entry(robot).or_default().push(Pose {
            x: f(2, "x")?,
            y: f(3, "y")?,
            heading: f(4, "heading")?,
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
        let mut s = trajectory_header(&cfg);
        trajectory_row(
            &mut s,
            3,
            1,
            &Pose {
                x: 1.0,
                y: 2.0,
                heading: 3.0,
            },
        );
        trajectory_row(
            &mut s,
            0,
            1,
            &Pose {
                x: 4.0,
                y: 5.0,
                heading: 6.0,
            },
        );
        trajectory_row(
            &mut s,
            3,
            2,
            &Pose {
                x: 7.0,
                y: 8.0,
                heading: 9.0,
            },
        );
        let (back, tracks) = read_trajectory(&s, "t").unwrap();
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
        assert_eq!(tracks[1].poses.len(), 2);
        let e = read_trajectory("0,1,2,x,4\n", "t.csv")
            .unwrap_err()
            .to_string();
        assert_eq!(e, "t.csv:1: y `x` is not a finite number");
    }
}
