//! `fitness.png` / `fitness.svg`: a panel per module, fitness over its
//! generations.

use cambrain_survival::plot::{Anchor, Axes, Figure, Rgb};

use crate::Curve;

/// Colour of the best-fitness line (the page uses the same).
pub const BEST: Rgb = [31, 90, 180];
/// Colour of the mean-fitness line.
pub const MEAN: Rgb = [110, 160, 220];
/// Colour of the worst-fitness line.
pub const WORST: Rgb = [190, 205, 225];
/// Colour of validation rounds.
pub const VALIDATION: Rgb = [230, 120, 20];
/// Colour of stage targets.
pub const TARGET: Rgb = [200, 40, 40];
const BOUNDARY: Rgb = [150, 150, 150];
const INK: Rgb = [40, 40, 40];

const W: u32 = 900;
const PANEL: u32 = 290;

/// The fitness figure: for each module, best, mean and worst fitness per
/// generation, validation rounds as dots, each stage's target as a red
/// segment over the stage, and grey lines where a stage begins.
pub fn fitness_figure(curves: &[Curve]) -> Figure {
    let n = curves.len().max(1) as u32;
    let mut f = Figure::new(W, PANEL * n + 10);
    for (k, c) in curves.iter().enumerate() {
        let top = k as f64 * PANEL as f64;
        let len = c.points.len().max(2) as f64;
        let values = c
            .points
            .iter()
            .flat_map(|p| [Some(p.best), Some(p.mean), p.worst, p.validation])
            .flatten()
            .chain(c.stages.iter().filter_map(|s| s.target))
            .filter(|v| v.is_finite());
        let (lo, hi) = values.fold((0.0f64, 1.0f64), |(lo, hi), v| (lo.min(v), hi.max(v)));
        let ax = Axes {
            x0: 60.0,
            y0: top + 40.0,
            w: W as f64 - 250.0,
            h: PANEL as f64 - 100.0,
            xmin: -0.5,
            xmax: len - 0.5,
            ymin: lo,
            ymax: hi,
        };
        f.text(
            ax.x0,
            top + 18.0,
            14.0,
            Anchor::Start,
            format!("{}: fitness per generation", c.module),
            INK,
        );
        f.axes(&ax, "generation (all stages of the module, in order)", "fitness", None);
        for s in &c.stages {
            let (a, b) = (s.span.0 as f64, s.span.1 as f64);
            if s.span.0 > 0 {
                let x = ax.px(a - 0.5);
                f.line(vec![(x, ax.y0), (x, ax.y0 + ax.h)], BOUNDARY, 1.0);
            }
            f.text(
                ax.px(a - 0.5) + 3.0,
                ax.y0 + 12.0,
                10.0,
                Anchor::Start,
                format!("{}", s.stage),
                BOUNDARY,
            );
            if let Some(t) = s.target {
                f.line(vec![ax.pt(a - 0.5, t), ax.pt(b + 0.5, t)], TARGET, 1.5);
            }
        }
        let series = |get: &dyn Fn(&crate::Point) -> Option<f64>| -> Vec<(f64, f64)> {
            c.points
                .iter()
                .filter_map(|p| get(p).filter(|v| v.is_finite()).map(|v| ax.pt(p.x as f64, v)))
                .collect()
        };
        f.line(series(&|p| p.worst), WORST, 1.5);
        f.line(series(&|p| Some(p.mean)), MEAN, 1.5);
        f.line(series(&|p| Some(p.best)), BEST, 2.0);
        for (x, y) in series(&|p| p.validation) {
            f.circle(x, y, 3.5, Some(VALIDATION), None);
        }
        // Stage names beside the plot, in order.
        let lx = ax.x0 + ax.w + 16.0;
        f.legend(
            lx,
            ax.y0 + 4.0,
            &[
                ("best", BEST),
                ("mean", MEAN),
                ("worst", WORST),
                ("validation", VALIDATION),
                ("target", TARGET),
            ],
        );
        for (i, s) in c.stages.iter().enumerate() {
            f.text(
                lx,
                ax.y0 + 110.0 + i as f64 * 15.0,
                10.0,
                Anchor::Start,
                short(&format!("{} {} ({})", s.stage, s.name, s.generations), 26),
                INK,
            );
        }
    }
    f
}

/// `s` cut to `n` characters, with ".." where it was cut (the PNG's font
/// is wide and has no ellipsis).
fn short(s: &str, n: usize) -> String {
    if s.chars().count() <= n {
        s.to_string()
    } else {
        s.chars().take(n - 2).chain("..".chars()).collect()
    }
}
