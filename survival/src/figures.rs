//! The paper's figures from a survival trace, each as PNG and SVG:
//! - `trajectory`: the path coloured by the selected behaviour (Figure 9);
//! - `actions`: the selected action per step (Figure 10a, codes 1-4) over the
//!   battery level (Figure 10b, 1 = 1000 units);
//! - `activation`: each node's activation over time;
//! - `zoom`: one region's path and action sequence (Figure 11): the approach
//!   to the recharge area on the first visit (or the last 400 steps if the
//!   robot never got there).

use std::path::{Path, PathBuf};

use cambrain_khepera::world::{BITMAP_SIDE, CELL_MM};
use cambrain_khepera::World;

use crate::plot::{Anchor, Axes, Figure, Rgb};
use crate::{Trace, BEHAVIOURS};

/// One colour per behaviour, in [`BEHAVIOURS`] order, and one for "none".
pub const COLOURS: [Rgb; 5] = [
    [214, 39, 40],
    [240, 150, 0],
    [31, 119, 180],
    [44, 160, 44],
    [150, 150, 150],
];
/// Human names, in [`BEHAVIOURS`] order.
pub const LABELS: [&str; 4] = [
    "1 Recharging battery",
    "2 Following light",
    "3 Avoiding obstacle",
    "4 Going straight",
];

const INK: Rgb = [40, 40, 40];
const OBSTACLE: Rgb = [90, 90, 98];
const AREA: Rgb = [255, 240, 190];
const LAMP: Rgb = [240, 190, 20];

fn colour(sel: Option<usize>) -> Rgb {
    COLOURS[sel.unwrap_or(4)]
}

/// A window onto the arena: mm box `(x0, y0)`-`(x1, y1)` drawn at pixel
/// `(px, py)` with `k` pixels per mm.
struct View {
    x0: f64,
    y0: f64,
    x1: f64,
    y1: f64,
    px: f64,
    py: f64,
    k: f64,
}

impl View {
    fn at(&self, x: f64, y: f64) -> (f64, f64) {
        (self.px + (x - self.x0) * self.k, self.py + (y - self.y0) * self.k)
    }
}

fn draw_world(f: &mut Figure, world: &World, trace: &Trace, v: &View) {
    f.rect(v.px, v.py, (v.x1 - v.x0) * v.k, (v.y1 - v.y0) * v.k, [252, 252, 248]);
    let (ax, ay, ar) = trace.area;
    let (cx, cy) = v.at(ax, ay);
    f.circle(cx, cy, ar * v.k, Some(AREA), Some([230, 200, 120]));
    let cell = |c: f64| (c / CELL_MM) as i32;
    let (cx0, cx1) = (cell(v.x0).max(0), cell(v.x1).min(BITMAP_SIDE as i32 - 1));
    let (cy0, cy1) = (cell(v.y0).max(0), cell(v.y1).min(BITMAP_SIDE as i32 - 1));
    for y in cy0..=cy1 {
        let mut x = cx0;
        while x <= cx1 {
            if world.bitmap.get(x, y) {
                let start = x;
                while x <= cx1 && world.bitmap.get(x, y) {
                    x += 1;
                }
                let (px, py) = v.at(start as f64 * CELL_MM, y as f64 * CELL_MM);
                f.rect(px, py, (x - start) as f64 * CELL_MM * v.k, CELL_MM * v.k, OBSTACLE);
            }
            x += 1;
        }
    }
    for l in world.lamps() {
        let (lx, ly) = v.at(l.x, l.y);
        f.circle(lx, ly, (8.0 * v.k).max(3.0), Some(LAMP), Some(INK));
    }
}

/// Polylines of the path, one per run of steps with the same behaviour.
fn draw_path(f: &mut Figure, trace: &Trace, v: &View, range: std::ops::Range<usize>, width: f64) {
    let rows = &trace.rows[range];
    let mut i = 0;
    while i < rows.len() {
        let sel = rows[i].selected;
        let mut pts = vec![v.at(rows[i].x, rows[i].y)];
        let mut j = i + 1;
        while j < rows.len() && rows[j].selected == sel {
            pts.push(v.at(rows[j].x, rows[j].y));
            j += 1;
        }
        if j < rows.len() {
            pts.push(v.at(rows[j].x, rows[j].y));
        }
        if pts.len() == 1 {
            pts.push(pts[0]);
        }
        f.line(pts, colour(sel), width);
        i = j;
    }
    if let (Some(a), Some(b)) = (rows.first(), rows.last()) {
        let (sx, sy) = v.at(a.x, a.y);
        f.circle(sx, sy, 5.0, Some([255, 255, 255]), Some(INK));
        let (ex, ey) = v.at(b.x, b.y);
        f.circle(ex, ey, 5.0, Some(INK), None);
    }
}

fn legend(f: &mut Figure, x: f64, y: f64) {
    let entries: Vec<(&str, Rgb)> = LABELS.iter().zip(COLOURS).map(|(l, c)| (*l, c)).collect();
    f.legend(x, y, &entries);
}

fn title(f: &mut Figure, x: f64, text: &str, trace: &Trace) {
    let s = &trace.summary;
    f.text(x, 22.0, 15.0, Anchor::Start, text, INK);
    f.text(
        x,
        40.0,
        11.0,
        Anchor::Start,
        format!(
            "policy {}, seed {}: {} steps, {} recharges",
            s.policy, s.seed, s.steps_survived, s.recharges
        ),
        [100, 100, 100],
    );
}

/// Figure 9: the whole path, coloured by behaviour.
pub fn trajectory(trace: &Trace, world: &World) -> Figure {
    let mut f = Figure::new(860, 680);
    title(
        &mut f,
        20.0,
        "Trajectory coloured by the selected behaviour (paper Figure 9)",
        trace,
    );
    let v = View {
        x0: 0.0,
        y0: 0.0,
        x1: 1000.0,
        y1: 1000.0,
        px: 20.0,
        py: 60.0,
        k: 0.6,
    };
    draw_world(&mut f, world, trace, &v);
    draw_path(&mut f, trace, &v, 0..trace.rows.len(), 1.5);
    legend(&mut f, 640.0, 90.0);
    f.text(640.0, 190.0, 11.0, Anchor::Start, "open circle: start", INK);
    f.text(640.0, 208.0, 11.0, Anchor::Start, "filled circle: end", INK);
    f.text(640.0, 226.0, 11.0, Anchor::Start, "yellow disc: recharge area", INK);
    f
}

/// Action codes as runs: one rectangle per run of the same behaviour.
fn action_strip(f: &mut Figure, trace: &Trace, ax: &Axes, range: std::ops::Range<usize>) {
    let rows = &trace.rows[range];
    let mut i = 0;
    while i < rows.len() {
        let sel = rows[i].selected;
        let mut j = i + 1;
        while j < rows.len() && rows[j].selected == sel {
            j += 1;
        }
        if let Some(b) = sel {
            let code = (b + 1) as f64;
            let (x0, x1) = (ax.px(rows[i].step as f64), ax.px(rows[j - 1].step as f64 + 1.0));
            let y = ax.py(code);
            f.rect(x0, y - 5.0, (x1 - x0).max(1.0), 10.0, colour(sel));
        }
        i = j;
    }
}

/// Figure 10: (a) the action selected at each step, (b) the battery level.
pub fn actions(trace: &Trace) -> Figure {
    let mut f = Figure::new(1000, 600);
    title(
        &mut f,
        70.0,
        "Selected action per step (a) and battery level (b) (paper Figure 10)",
        trace,
    );
    let n = trace.rows.len().max(1) as f64;
    let a = Axes {
        x0: 70.0,
        y0: 80.0,
        w: 880.0,
        h: 200.0,
        xmin: 0.0,
        xmax: n,
        ymin: 0.5,
        ymax: 4.5,
    };
    let codes: Vec<(f64, String)> = (1..=4).map(|c| (c as f64, c.to_string())).collect();
    f.axes(
        &a,
        "",
        "(a) action: 1 recharging, 2 following light, 3 avoiding obstacle, 4 going straight",
        Some(&codes),
    );
    action_strip(&mut f, trace, &a, 0..trace.rows.len());
    let top = trace.rows.iter().map(|r| r.battery).fold(0.0, f64::max) / 1000.0;
    let b = Axes {
        x0: 70.0,
        y0: 350.0,
        w: 880.0,
        h: 190.0,
        xmin: 0.0,
        xmax: n,
        ymin: 0.0,
        ymax: top.max(0.1) * 1.05,
    };
    f.axes(&b, "robot step", "(b) battery (1 = 1000 units)", None);
    let pts: Vec<(f64, f64)> = trace
        .rows
        .iter()
        .map(|r| b.pt(r.step as f64, r.battery / 1000.0))
        .collect();
    f.line(pts, [30, 30, 30], 1.2);
    f
}

/// Each node's activation over time.
pub fn activation(trace: &Trace) -> Figure {
    let mut f = Figure::new(1000, 420);
    title(&mut f, 70.0, "Activation of each node over time", trace);
    let n = trace.rows.len().max(1) as f64;
    let top = trace.rows.iter().flat_map(|r| r.activation).fold(0.0, f64::max);
    let a = Axes {
        x0: 70.0,
        y0: 70.0,
        w: 700.0,
        h: 280.0,
        xmin: 0.0,
        xmax: n,
        ymin: 0.0,
        ymax: top.max(1.0) * 1.05,
    };
    f.axes(&a, "robot step", "activation (after the last cycle of the step)", None);
    for (b, c) in COLOURS.iter().enumerate().take(BEHAVIOURS.len()) {
        let pts: Vec<(f64, f64)> = trace
            .rows
            .iter()
            .map(|r| a.pt(r.step as f64, r.activation[b]))
            .collect();
        f.line(pts, *c, 1.0);
    }
    legend(&mut f, 790.0, 90.0);
    f
}

/// The steps the zoom figure shows: up to 400 before the first recharge and
/// 60 after, or the last 400.
pub fn zoom_range(trace: &Trace) -> std::ops::Range<usize> {
    let n = trace.rows.len();
    match trace.rows.iter().position(|r| r.selected == Some(crate::RB)) {
        Some(e) => e.saturating_sub(400)..(e + 60).min(n),
        None => n.saturating_sub(400)..n,
    }
}

/// Figure 11: one region's path and its action sequence.
pub fn zoom(trace: &Trace, world: &World) -> Figure {
    let mut f = Figure::new(900, 700);
    let range = zoom_range(trace);
    title(
        &mut f,
        20.0,
        &format!(
            "Action sequence in one region, steps {}-{} (paper Figure 11)",
            range.start,
            range.end.saturating_sub(1)
        ),
        trace,
    );
    let rows = &trace.rows[range.clone()];
    let (mut x0, mut y0, mut x1, mut y1) = (f64::MAX, f64::MAX, f64::MIN, f64::MIN);
    for r in rows {
        x0 = x0.min(r.x);
        y0 = y0.min(r.y);
        x1 = x1.max(r.x);
        y1 = y1.max(r.y);
    }
    if rows.is_empty() {
        (x0, y0, x1, y1) = (0.0, 0.0, 1000.0, 1000.0);
    }
    let side = ((x1 - x0).max(y1 - y0) + 120.0).max(200.0);
    let (cx, cy) = ((x0 + x1) / 2.0, (y0 + y1) / 2.0);
    let v = View {
        x0: cx - side / 2.0,
        y0: cy - side / 2.0,
        x1: cx + side / 2.0,
        y1: cy + side / 2.0,
        px: 20.0,
        py: 60.0,
        k: 480.0 / side,
    };
    draw_world(&mut f, world, trace, &v);
    draw_path(&mut f, trace, &v, range.clone(), 2.5);
    f.text(
        20.0,
        560.0,
        11.0,
        Anchor::Start,
        format!("{side:.0} mm square"),
        [100, 100, 100],
    );
    legend(&mut f, 540.0, 90.0);
    let a = Axes {
        x0: 60.0,
        y0: 590.0,
        w: 800.0,
        h: 70.0,
        xmin: range.start as f64,
        xmax: range.end.max(range.start + 1) as f64,
        ymin: 0.5,
        ymax: 4.5,
    };
    let codes: Vec<(f64, String)> = (1..=4).map(|c| (c as f64, c.to_string())).collect();
    f.axes(&a, "robot step", "", Some(&codes));
    action_strip(&mut f, trace, &a, range);
    f
}

/// Writes every figure as `<name>.png` and `<name>.svg` into `out`.
pub fn write_all(trace: &Trace, world: &World, out: &Path) -> std::io::Result<Vec<PathBuf>> {
    let mut paths = Vec::new();
    for (name, fig) in [
        ("trajectory", trajectory(trace, world)),
        ("actions", actions(trace)),
        ("activation", activation(trace)),
        ("zoom", zoom(trace, world)),
    ] {
        let stem = out.join(name);
        fig.write(&stem)?;
        paths.push(stem.with_extension("png"));
        paths.push(stem.with_extension("svg"));
    }
    Ok(paths)
}
