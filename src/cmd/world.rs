//! `evoswarm sense | draw-trajectory`: tools on the Jasmine world (the trajectory format is in
//! [`crate::results::trajectory`]).

use crate::results::trajectory::read_trajectory;
use crate::util::draw::trajectory_picture;
use crate::util::io::Limit;
use crate::util::io::read_input;
use anyhow::{Context, Result, bail};
use arena_sim::{ArenaConfig, FieldConfig, Pose, World};
use serde::Deserialize;
use std::path::Path;
use std::path::PathBuf;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Scene {
    #[serde(default)]
    field: FieldConfig,
    #[serde(default)]
    robot: Vec<toml::Value>,
}

/// Reads a scene: optional `[field]` overrides and `[[robot]]` tables with `x`, `y`, `heading`.
pub fn load_scene(path: &Path) -> Result<(ArenaConfig, Vec<Pose>)> {
    let origin = path.display().to_string();
    let text = read_input(path, Limit::CONFIG)?;
    let scene: Scene = toml::from_str(&text).with_context(|| format!("scene {origin}"))?;
    let poses = scene
        .robot
        .into_iter()
        .enumerate()
        .map(|(i, v)| Pose::deserialize(v).with_context(|| format!("scene {origin}: robot {i}")))
        .collect::<Result<Vec<_>>>()?;
    let cfg = ArenaConfig {
        field: scene.field,
        ..ArenaConfig::default()
    };
    Ok((cfg, poses))
}

/// The sensor lines of a scene: one line per robot, 7 values.
pub fn sense_lines(cfg: &ArenaConfig, poses: &[Pose]) -> Result<Vec<String>> {
    let w = World::from_poses(cfg, poses, 0)?;
    Ok(w.reports()
        .iter()
        .map(|r| {
            r.ir.iter()
                .map(|v| v.to_string())
                .collect::<Vec<_>>()
                .join(" ")
        })
        .collect())
}

pub fn sense_cmd(scene: &Path) -> Result<()> {
    let (cfg, poses) = load_scene(scene)?;
    for line in sense_lines(&cfg, &poses).with_context(|| format!("scene {}", scene.display()))? {
        println!("{line}");
    }
    Ok(())
}

pub fn draw_trajectory_cmd(file: &Path, robots: Option<&[u32]>, out: Option<&Path>) -> Result<()> {
    let origin = file.display().to_string();
    let (cfg, mut tracks) = read_trajectory(&read_input(file, Limit::TRAJECTORY)?, &origin)?;
    if let Some(ids) = robots {
        tracks.retain(|t| ids.contains(&t.robot));
        if tracks.is_empty() {
            bail!("{origin}: none of the robots {ids:?} is in the file");
        }
    }
    let pic = trajectory_picture(&cfg.field, cfg.robot_size, &tracks);
    let stem = out
        .map(Path::to_path_buf)
        .unwrap_or_else(|| file.with_extension(""));
    for p in pic.save(&stem, 0.75)? {
        eprintln!("wrote {}", p.display());
    }
    Ok(())
}
/// `evoswarm sense`.
#[derive(clap::Args)]
pub struct SenseArgs {
    #[arg(long)]
    pub scene: PathBuf,
}

impl SenseArgs {
    pub fn run(self) -> Result<()> {
        sense_cmd(&self.scene)
    }
}

/// `evoswarm draw-trajectory`.
#[derive(clap::Args)]
pub struct DrawTrajectoryArgs {
    pub file: PathBuf,
    /// Only these robots (comma separated ids).
    #[arg(long, value_delimiter = ',')]
    pub robots: Option<Vec<u32>>,
    /// Output path without extension (default: FILE without its extension).
    #[arg(long)]
    pub out: Option<PathBuf>,
}

impl DrawTrajectoryArgs {
    pub fn run(self) -> Result<()> {
        draw_trajectory_cmd(&self.file, self.robots.as_deref(), self.out.as_deref())
    }
}
