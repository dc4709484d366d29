//! Pictures: a small list of shapes in field millimetres, written as SVG (always) and PNG; and
//! automata drawn from DOT by Graphviz when it is installed ([`render_svg`]).
//!
//! Trajectory pictures are drawn like the paper's Fig. 7–9: the field and its walls, the gate,
//! the chosen robots' paths, each robot drawn to scale at its last pose, and an X at its start.

use anyhow::{Context, Result};
use arena_sim::{FieldConfig, Pose};
use std::fmt::Write;
use std::path::Path;

/// An RGB colour.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Rgb(pub u8, pub u8, pub u8);

impl Rgb {
    fn hex(self) -> String {
        format!("#{:02x}{:02x}{:02x}", self.0, self.1, self.2)
    }
}

/// A palette that stays distinguishable for the first ten paths.
pub const PALETTE: [Rgb; 10] = [
    Rgb(31, 119, 180),
    Rgb(214, 39, 40),
    Rgb(44, 160, 44),
    Rgb(148, 103, 189),
    Rgb(255, 127, 14),
    Rgb(23, 190, 207),
    Rgb(140, 86, 75),
    Rgb(227, 119, 194),
    Rgb(127, 127, 127),
    Rgb(188, 189, 34),
];

#[derive(Clone, Debug)]
pub enum Shape {
    /// An open polyline.
    Line {
        points: Vec<(f64, f64)>,
        color: Rgb,
        width: f64,
    },
    /// A closed, filled polygon.
    Polygon { points: Vec<(f64, f64)>, fill: Rgb },
}

/// The longer side of a PNG picture at most, pixels: a 100 m field at 0.75 px/mm would be
/// 75,000 px square (22 GB of pixels); the SVG beside it keeps every detail.
pub const MAX_PNG_SIDE: u32 = 4096;

/// Shapes on a `width × height` mm canvas, y pointing up (the field's frame).
#[derive(Clone, Debug)]
pub struct Picture {
    pub width: f64,
    pub height: f64,
    pub shapes: Vec<Shape>,
}

impl Picture {
    pub fn to_svg(&self) -> String {
        let mut s = String::new();
        let _ = writeln!(
            s,
            r#"<svg xmlns="http://www.w3.org/2000/svg" viewBox="0 0 {w} {h}" width="{w}" height="{h}">"#,
            w = self.width,
            h = self.height
        );
        let _ = writeln!(
            s,
            r#"<rect width="{}" height="{}" fill="white"/>"#,
            self.width, self.height
        );
        let pts = |p: &[(f64, f64)]| {
            p.iter()
                .map(|(x, y)| format!("{:.2},{:.2}", x, self.height - y))
                .collect::<Vec<_>>()
                .join(" ")
        };
        for sh in &self.shapes {
            match sh {
                Shape::Line {
                    points,
                    color,
                    width,
                } => {
                    let _ = writeln!(
                        s,
                        r#"<polyline points="{}" fill="none" stroke="{}" stroke-width="{width}" stroke-linejoin="round" stroke-linecap="round"/>"#,
                        pts(points),
                        color.hex()
                    );
                }
                Shape::Polygon { points, fill } => {
                    let _ = writeln!(
                        s,
                        r#"<polygon points="{}" fill="{}"/>"#,
                        pts(points),
                        fill.hex()
                    );
                }
            }
        }
        s.push_str("</svg>\n");
        s
    }

    /// Rasterises at `scale` pixels per mm (callers keep it within [`MAX_PNG_SIDE`]).
    pub fn to_png(&self, scale: f64, path: &Path) -> Result<()> {
        use tiny_skia::{Color, FillRule, Paint, PathBuilder, Pixmap, Stroke, Transform};
        let (w, h) = (
            (self.width * scale).ceil() as u32,
            (self.height * scale).ceil() as u32,
        );
        let mut pm = Pixmap::new(w.max(1), h.max(1)).context("picture too large for PNG")?;
        pm.fill(Color::WHITE);
        let map = |&(x, y): &(f64, f64)| ((x * scale) as f32, ((self.height - y) * scale) as f32);
        for sh in &self.shapes {
            let (points, closed) = match sh {
                Shape::Line { points, .. } => (points, false),
                Shape::Polygon { points, .. } => (points, true),
            };
            let mut pb = PathBuilder::new();
            let mut it = points.iter().map(map);
            let Some((x0, y0)) = it.next() else { continue };
            pb.move_to(x0, y0);
            for (x, y) in it {
                pb.line_to(x, y);
            }
            if closed {
                pb.close();
            }
            let Some(p) = pb.finish() else { continue };
            let mut paint = Paint {
                anti_alias: true,
                ..Paint::default()
            };
            match sh {
                Shape::Line { color, width, .. } => {
                    paint.set_color_rgba8(color.0, color.1, color.2, 255);
                    let stroke = Stroke {
                        width: (*width * scale) as f32,
                        line_join: tiny_skia::LineJoin::Round,
                        line_cap: tiny_skia::LineCap::Round,
                        ..Stroke::default()
                    };
                    pm.stroke_path(&p, &paint, &stroke, Transform::identity(), None);
                }
                Shape::Polygon { fill, .. } => {
                    paint.set_color_rgba8(fill.0, fill.1, fill.2, 255);
                    pm.fill_path(&p, &paint, FillRule::Winding, Transform::identity(), None);
                }
            }
        }
        pm.save_png(path)
            .with_context(|| format!("writing {}", path.display()))
    }

    /// Writes `<stem>.svg` and `<stem>.png` (at `png_scale` pixels per mm, or smaller, so that
    /// its longer side stays within [`MAX_PNG_SIDE`] pixels); returns the paths written.
    pub fn save(&self, stem: &Path, png_scale: f64) -> Result<Vec<std::path::PathBuf>> {
        let svg = stem.with_extension("svg");
        std::fs::write(&svg, self.to_svg())
            .with_context(|| format!("writing {}", svg.display()))?;
        let png = stem.with_extension("png");
        let fit = MAX_PNG_SIDE as f64 / self.width.max(self.height).max(1.0);
        self.to_png(png_scale.min(fit), &png)?;
        Ok(vec![svg, png])
    }
}

/// One robot's path for a trajectory picture.
#[derive(Clone, Debug)]
pub struct Track {
    pub robot: u32,
    pub poses: Vec<Pose>,
}

fn square(p: &Pose, size: f64) -> Vec<(f64, f64)> {
    let (s, c) = p.heading.to_radians().sin_cos();
    let h = size / 2.0;
    [(h, h), (-h, h), (-h, -h), (h, -h)]
        .iter()
        .map(|&(x, y)| (p.x + c * x - s * y, p.y + s * x + c * y))
        .collect()
}

/// The field with its walls and gate, the tracks, robots to scale at their last pose (a white
/// mark on the front edge shows the heading) and an X at every start.
pub fn trajectory_picture(field: &FieldConfig, robot_size: f64, tracks: &[Track]) -> Picture {
    let (w, h) = (field.width, field.height);
    let black = Rgb(0, 0, 0);
    let wall = 4.0;
    let mut shapes = vec![Shape::Line {
        points: vec![(0.0, 0.0), (w, 0.0), (w, h), (0.0, h), (0.0, 0.0)],
        color: black,
        width: wall,
    }];
    if field.middle_wall {
        let x = field.wall_x();
        let (lo, hi) = (
            field.gate_y() - field.gate_width / 2.0,
            field.gate_y() + field.gate_width / 2.0,
        );
        if lo > 0.0 {
            shapes.push(Shape::Line {
                points: vec![(x, 0.0), (x, lo)],
                color: black,
                width: wall,
            });
        }
        if hi < h {
            shapes.push(Shape::Line {
                points: vec![(x, hi), (x, h)],
                color: black,
                width: wall,
            });
        }
    }
    for (k, t) in tracks.iter().enumerate() {
        let color = PALETTE[k % PALETTE.len()];
        if t.poses.is_empty() {
            continue;
        }
        shapes.push(Shape::Line {
            points: t.poses.iter().map(|p| (p.x, p.y)).collect(),
            color,
            width: 1.5,
        });
        let s = t.poses[0];
        let x = 8.0;
        for (dx, dy) in [(x, x), (x, -x)] {
            shapes.push(Shape::Line {
                points: vec![(s.x - dx, s.y - dy), (s.x + dx, s.y + dy)],
                color: black,
                width: 2.0,
            });
        }
        let last = t.poses[t.poses.len() - 1];
        shapes.push(Shape::Polygon {
            points: square(&last, robot_size),
            fill: color,
        });
        let front = Pose {
            x: last.x + last.heading.to_radians().cos() * robot_size * 0.35,
            y: last.y + last.heading.to_radians().sin() * robot_size * 0.35,
            heading: last.heading,
        };
        shapes.push(Shape::Polygon {
            points: square(&front, robot_size * 0.25),
            fill: Rgb(255, 255, 255),
        });
    }
    Picture {
        width: w,
        height: h,
        shapes,
    }
}

/// Renders DOT to SVG with Graphviz's `dot` when it is installed; returns whether it did.
pub fn render_svg(dot_text: &str, svg: &Path) -> Result<bool> {
    use std::io::Write;
    use std::process::{Command, Stdio};
    let child = Command::new("dot")
        .arg("-Tsvg")
        .arg("-o")
        .arg(svg)
        .stdin(Stdio::piped())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn();
    let Ok(mut child) = child else {
        return Ok(false);
    };
    child
        .stdin
        .take()
        .expect("piped")
        .write_all(dot_text.as_bytes())
        .context("writing to Graphviz")?;
    let out = child.wait_with_output().context("running Graphviz")?;
    anyhow::ensure!(
        out.status.success(),
        "Graphviz failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    Ok(true)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn svg_has_walls_gate_track_and_robot() {
        let tracks = [Track {
            robot: 0,
            poses: vec![
                Pose {
                    x: 100.0,
                    y: 100.0,
                    heading: 0.0,
                },
                Pose {
                    x: 200.0,
                    y: 150.0,
                    heading: 45.0,
                },
            ],
        }];
        let p = trajectory_picture(&FieldConfig::default(), 26.0, &tracks);
        let svg = p.to_svg();
        assert!(svg.contains(r#"viewBox="0 0 1440 980""#));
        // Middle wall in two pieces, leaving the gate 395..585 open (y flipped: 980 − y).
        assert!(
            svg.contains(r#"points="720.00,980.00 720.00,585.00""#),
            "{svg}"
        );
        assert!(svg.contains(r#"points="720.00,395.00 720.00,0.00""#));
        assert!(svg.contains(r#"points="100.00,880.00 200.00,830.00""#));
        assert_eq!(
            svg.matches("<polygon").count(),
            2,
            "robot body and heading mark"
        );
        let tmp = tempfile::tempdir().unwrap();
        let dir = tmp.path();
        let written = p.save(&dir.join("t"), 0.5).unwrap();
        let png = std::fs::read(&written[1]).unwrap();
        assert_eq!(&png[1..4], b"PNG");
    }
}
