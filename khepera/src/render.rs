//! Pictures of a world, the robot and its trajectory, as PNG or SVG.
//!
//! One image cell per bitmap cell (2 mm) times `scale`. Obstacles are dark
//! grey, lamps yellow with their 250 mm reach as a faint ring, the robot a
//! circle with a line along its heading, the trajectory a blue line.

use std::fmt::Write as _;
use std::io::BufWriter;
use std::path::Path;

use crate::robot::{Pose, ROBOT_DIAMETER_MM};
use crate::world::{World, BITMAP_SIDE, CELL_MM};
use crate::worldfile::WorldError;

/// What to draw on top of the world.
#[derive(Clone, Debug, Default)]
pub struct Scene<'a> {
    /// The robot, if any.
    pub robot: Option<Pose>,
    /// A trajectory of poses, drawn as a line.
    pub trail: &'a [Pose],
}

type Rgb = [u8; 3];
const BACKGROUND: Rgb = [250, 250, 246];
const OBSTACLE: Rgb = [70, 70, 78];
const LAMP: Rgb = [240, 190, 20];
const LAMP_OFF: Rgb = [150, 140, 110];
const REACH: Rgb = [246, 226, 150];
const TRAIL: Rgb = [40, 110, 220];
const ROBOT: Rgb = [200, 40, 40];

struct Canvas {
    side: usize,
    px: Vec<Rgb>,
}

impl Canvas {
    fn put(&mut self, x: i64, y: i64, c: Rgb) {
        if x >= 0 && y >= 0 && (x as usize) < self.side && (y as usize) < self.side {
            self.px[y as usize * self.side + x as usize] = c;
        }
    }
    fn disc(&mut self, cx: f64, cy: f64, r: f64, c: Rgb, ring: bool) {
        let (x0, x1) = ((cx - r - 1.0) as i64, (cx + r + 1.0) as i64);
        let (y0, y1) = ((cy - r - 1.0) as i64, (cy + r + 1.0) as i64);
        for y in y0..=y1 {
            for x in x0..=x1 {
                let d = ((x as f64 + 0.5 - cx).powi(2) + (y as f64 + 0.5 - cy).powi(2)).sqrt();
                if (ring && (d - r).abs() < 0.75) || (!ring && d <= r) {
                    self.put(x, y, c);
                }
            }
        }
    }
    fn line(&mut self, a: (f64, f64), b: (f64, f64), c: Rgb) {
        let n = ((b.0 - a.0).abs().max((b.1 - a.1).abs()) * 2.0).ceil().max(1.0) as usize;
        for k in 0..=n {
            let t = k as f64 / n as f64;
            let (x, y) = (a.0 + (b.0 - a.0) * t, a.1 + (b.1 - a.1) * t);
            self.put(x as i64, y as i64, c);
        }
    }
}

fn raster(world: &World, scene: &Scene, scale: usize) -> Canvas {
    let side = BITMAP_SIDE * scale;
    let mut cv = Canvas {
        side,
        px: vec![BACKGROUND; side * side],
    };
    let s = scale as f64 / CELL_MM;
    for l in world.lamps() {
        if l.on {
            cv.disc(l.x * s, l.y * s, 250.0 * s, REACH, true);
        }
    }
    for y in 0..side {
        for x in 0..side {
            if world.bitmap.get((x / scale) as i32, (y / scale) as i32) {
                cv.px[y * side + x] = OBSTACLE;
            }
        }
    }
    for l in world.lamps() {
        cv.disc(l.x * s, l.y * s, 8.0 * s, if l.on { LAMP } else { LAMP_OFF }, false);
    }
    for w in scene.trail.windows(2) {
        cv.line((w[0].x * s, w[0].y * s), (w[1].x * s, w[1].y * s), TRAIL);
    }
    if let Some(p) = scene.robot {
        let r = ROBOT_DIAMETER_MM / 2.0 * s;
        cv.disc(p.x * s, p.y * s, r, ROBOT, true);
        let tip = (p.x * s + r * libm::cos(p.alpha), p.y * s - r * libm::sin(p.alpha));
        cv.line((p.x * s, p.y * s), tip, ROBOT);
    }
    cv
}

/// Writes a PNG of `world` with `scene` at `scale` pixels per bitmap cell.
pub fn write_png(world: &World, scene: &Scene, scale: usize, path: &Path) -> Result<(), WorldError> {
    let io = |source| WorldError::Io {
        file: path.display().to_string(),
        source,
    };
    let cv = raster(world, scene, scale.max(1));
    let file = std::fs::File::create(path).map_err(io)?;
    let mut enc = png::Encoder::new(BufWriter::new(file), cv.side as u32, cv.side as u32);
    enc.set_color(png::ColorType::Rgb);
    enc.set_depth(png::BitDepth::Eight);
    let to_io = |e: png::EncodingError| io(std::io::Error::other(e.to_string()));
    let mut w = enc.write_header().map_err(to_io)?;
    let data: Vec<u8> = cv.px.iter().flatten().copied().collect();
    w.write_image_data(&data).map_err(to_io)?;
    w.finish().map_err(to_io)
}

/// The SVG text of `world` with `scene`, in mm (1000 x 1000 view box).
pub fn svg(world: &World, scene: &Scene) -> String {
    let hex = |c: Rgb| format!("#{:02x}{:02x}{:02x}", c[0], c[1], c[2]);
    let mut s = String::new();
    let _ = writeln!(
        s,
        r#"<svg xmlns="http://www.w3.org/2000/svg" viewBox="0 0 1000 1000" width="1000" height="1000"><rect width="1000" height="1000" fill="{}"/>"#,
        hex(BACKGROUND)
    );
    let _ = write!(s, r#"<g fill="{}">"#, hex(OBSTACLE));
    for (x, y, n) in world.bitmap.runs() {
        let _ = write!(s, r#"<rect x="{}" y="{}" width="{}" height="2"/>"#, x * 2, y * 2, n * 2);
    }
    s.push_str("</g>\n");
    for l in world.lamps() {
        if l.on {
            let _ = writeln!(
                s,
                r#"<circle cx="{}" cy="{}" r="250" fill="none" stroke="{}" stroke-width="2"/>"#,
                l.x,
                l.y,
                hex(REACH)
            );
        }
        let _ = writeln!(
            s,
            r#"<circle cx="{}" cy="{}" r="8" fill="{}"/>"#,
            l.x,
            l.y,
            hex(if l.on { LAMP } else { LAMP_OFF })
        );
    }
    if !scene.trail.is_empty() {
        let pts: Vec<String> = scene.trail.iter().map(|p| format!("{:.1},{:.1}", p.x, p.y)).collect();
        let _ = writeln!(
            s,
            r#"<polyline points="{}" fill="none" stroke="{}" stroke-width="2"/>"#,
            pts.join(" "),
            hex(TRAIL)
        );
    }
    if let Some(p) = scene.robot {
        let r = ROBOT_DIAMETER_MM / 2.0;
        let _ = writeln!(
            s,
            r#"<circle cx="{:.1}" cy="{:.1}" r="{r}" fill="none" stroke="{c}" stroke-width="2"/><line x1="{:.1}" y1="{:.1}" x2="{:.1}" y2="{:.1}" stroke="{c}" stroke-width="2"/>"#,
            p.x,
            p.y,
            p.x,
            p.y,
            p.x + r * libm::cos(p.alpha),
            p.y - r * libm::sin(p.alpha),
            c = hex(ROBOT)
        );
    }
    s.push_str("</svg>\n");
    s
}

/// Writes the SVG of `world` with `scene`.
pub fn write_svg(world: &World, scene: &Scene, path: &Path) -> Result<(), WorldError> {
    std::fs::write(path, svg(world, scene)).map_err(|source| WorldError::Io {
        file: path.display().to_string(),
        source,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn svg_draws_trail_robot_and_lamps() {
        let w = World::from_objects(
            "t",
            vec![crate::Object {
                kind: crate::ObjectKind::LampOn,
                x: 300,
                y: 300,
                alpha_deg: 0,
            }],
        );
        let trail = [
            Pose::from_degrees(100.0, 100.0, 0.0),
            Pose::from_degrees(150.0, 120.0, 0.0),
        ];
        let s = svg(
            &w,
            &Scene {
                robot: Some(trail[1]),
                trail: &trail,
            },
        );
        assert!(s.contains(r#"<polyline points="100.0,100.0 150.0,120.0""#), "{s}");
        assert!(s.contains(r#"cx="300" cy="300" r="250""#));
        assert!(s.contains(r#"cx="150.0" cy="120.0" r="27.5""#));
    }

    #[test]
    fn png_marks_obstacles_and_the_trail() {
        let w = World::walled("walls");
        let trail = [
            Pose::from_degrees(200.0, 500.0, 0.0),
            Pose::from_degrees(800.0, 500.0, 0.0),
        ];
        let cv = raster(
            &w,
            &Scene {
                robot: None,
                trail: &trail,
            },
            1,
        );
        assert_eq!(cv.px[0], OBSTACLE);
        assert_eq!(cv.px[250 * 500 + 250], TRAIL);
        assert_eq!(cv.px[100 * 500 + 250], BACKGROUND);
    }
}
