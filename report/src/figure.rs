//! `fitness.png` / `fitness.svg`: a panel per module, fitness over its
//! generations.

use cambrain_survival::plot::{Anchor, Axes, Figure, Rgb};
use cambrain_survival::setup::PAPER_STEPS;

use crate::study::{pooled_survival, Row};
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

/// Colours of the study's arena kinds: room, corridor, maze.
const KINDS: [Rgb; 3] = [[31, 90, 180], [230, 120, 20], [60, 150, 70]];
/// The circling Braitenberg baseline.
const BASELINE: Rgb = [140, 140, 140];
/// The straight-searching baseline.
const STRAIGHT: Rgb = [70, 70, 70];
/// The random policy's survival.
const RANDOM: Rgb = [175, 125, 205];
/// Seeds that meet the bar.
const OK: Rgb = [40, 140, 60];
const STUDY_PANEL: u32 = 270;

/// `study.png` / `study.svg`: a panel per measure the study has, a column
/// per run seed, the bar as a red line and the hand-written
/// baselines as grey ones.
///
/// - Avoiding Obstacle: collisions per step in each arena kind, a dot a
///   kind, hollow where the kind's mean speed is at most half of full.
/// - Following Light: the share of start poses that reached the lamp,
///   hollow where the trials collided in 5 % or more of their steps on the
///   way.
/// - Survival: the share of runs that lived the paper's 4690 steps, with
///   the random policy's share as a small purple dot.
///
/// A seed that meets a module's whole bar is marked `OK` above its column;
/// survival's bar is on all runs together, which its title gives.
pub fn study_figure(rows: &[Row], base: &Row, straight: &Row) -> Figure {
    let avoid = rows.iter().any(|r| !r.avoid.is_empty());
    let follow = rows.iter().any(|r| r.follow.is_some());
    let survive = pooled_survival(rows).is_some();
    let panels = [avoid, follow, survive].iter().filter(|&&p| p).count().max(1) as u32;
    let mut f = Figure::new(W, STUDY_PANEL * panels + 10);
    let n = rows.len().max(1) as f64;
    let xticks: Vec<(f64, String)> = rows
        .iter()
        .enumerate()
        .map(|(i, r)| (i as f64, r.seed.map_or("-".into(), |s| s.to_string())))
        .collect();
    let mut top = 0.0;
    // A panel's frame, title and legend (with notes below it), one under
    // the other.
    let mut panel = |f: &mut Figure, title: String, ylabel: &str, ymax: f64, legend: &[(&str, Rgb)], notes: &[&str]| {
        let ax = Axes {
            x0: 60.0,
            y0: top + 46.0,
            w: W as f64 - 320.0,
            h: STUDY_PANEL as f64 - 110.0,
            xmin: -0.6,
            xmax: n - 0.4,
            ymin: 0.0,
            ymax,
        };
        f.text(ax.x0, top + 18.0, 14.0, Anchor::Start, title, INK);
        f.axes_labelled(&ax, "run seed", ylabel, &xticks, None);
        let lx = ax.x0 + ax.w + 16.0;
        f.legend(lx, ax.y0 + 4.0, legend);
        for (j, note) in notes.iter().enumerate() {
            let y = ax.y0 + 14.0 + 18.0 * legend.len() as f64 + 14.0 * j as f64;
            f.text(lx, y, 11.0, Anchor::Start, *note, INK);
        }
        top += STUDY_PANEL as f64;
        ax
    };
    let level = |f: &mut Figure, ax: &Axes, y: f64, colour: Rgb| {
        f.line(vec![ax.pt(ax.xmin, y), ax.pt(ax.xmax, y)], colour, 1.5);
    };
    let ok_mark = |f: &mut Figure, ax: &Axes, i: usize| {
        f.text(ax.px(i as f64), ax.y0 + 12.0, 10.0, Anchor::Middle, "OK", OK);
    };
    let at_bar = |k: usize| format!("{k} of {} seeds at the bar", rows.len());
    if avoid {
        let worst = |r: &Row| r.avoid.iter().map(|(_, a)| a.collision_rate).fold(0.0, f64::max);
        let hi = rows.iter().chain([base]).map(worst).fold(0.0, f64::max);
        let ymax = (100.0 * hi * 1.15).max(10.0).ceil();
        let ok = rows.iter().filter(|r| r.avoid_ok()).count();
        let ax = panel(
            &mut f,
            format!("Avoiding Obstacle: collisions ({})", at_bar(ok)),
            "% of steps with a collision",
            ymax,
            &[
                ("rooms", KINDS[0]),
                ("corridors", KINDS[1]),
                ("mazes", KINDS[2]),
                ("the bar: under 5 %", TARGET),
                ("Braitenberg, worst kind", BASELINE),
            ],
            &["hollow: at most half speed"],
        );
        level(&mut f, &ax, 5.0, TARGET);
        if !base.avoid.is_empty() {
            level(&mut f, &ax, 100.0 * worst(base), BASELINE);
        }
        for (i, r) in rows.iter().enumerate() {
            for (k, (_, a)) in r.avoid.iter().enumerate().take(KINDS.len()) {
                let (x, y) = ax.pt(i as f64 + (k as f64 - 1.0) * 0.2, (100.0 * a.collision_rate).min(ymax));
                let fill = (a.mean_speed > 0.5).then_some(KINDS[k]);
                f.circle(x, y, 4.0, fill, Some(KINDS[k]));
            }
            if r.avoid_ok() {
                ok_mark(&mut f, &ax, i);
            }
        }
    }
    if follow {
        let ok = rows.iter().filter(|r| r.follow_ok()).count();
        let ax = panel(
            &mut f,
            format!("Following Light: lamp reached ({})", at_bar(ok)),
            "% of start poses from which it reached the lamp",
            100.0,
            &[
                ("evolved champion", BEST),
                ("the bar: 80 %", TARGET),
                ("Braitenberg", BASELINE),
                ("the same, searching straight", STRAIGHT),
            ],
            &["hollow: 5 % or more collisions", "on the way"],
        );
        level(&mut f, &ax, 80.0, TARGET);
        for (r, c) in [(base, BASELINE), (straight, STRAIGHT)] {
            if let Some(b) = r.follow {
                level(&mut f, &ax, 100.0 * b.reach_rate, c);
            }
        }
        for (i, r) in rows.iter().enumerate() {
            let Some(fl) = r.follow else { continue };
            let (x, y) = ax.pt(i as f64, 100.0 * fl.reach_rate);
            let fill = (fl.collision_rate_before_reach < 0.05).then_some(BEST);
            f.circle(x, y, 4.5, fill, Some(BEST));
            if fl.ok() {
                ok_mark(&mut f, &ax, i);
            }
        }
    }
    // The bar is on all runs together, as the study's table gives it.
    if let Some((all, _)) = pooled_survival(rows) {
        let ax = panel(
            &mut f,
            format!("Survival: {:.1} % of all runs lived {PAPER_STEPS} steps", 100.0 * all),
            &format!("% of runs that lived {PAPER_STEPS} steps, by run seed"),
            100.0,
            &[
                ("Maes network, evolved modules", BEST),
                ("random policy, same modules", RANDOM),
                ("the bar: 80 % of all runs", TARGET),
                ("Braitenberg modules", BASELINE),
                ("the same, searching straight", STRAIGHT),
            ],
            &[],
        );
        level(&mut f, &ax, 80.0, TARGET);
        for (r, c) in [(base, BASELINE), (straight, STRAIGHT)] {
            if let Some(s) = &r.survival {
                level(&mut f, &ax, 100.0 * s.reached_paper, c);
            }
        }
        for (i, r) in rows.iter().enumerate() {
            let Some(s) = &r.survival else { continue };
            let (x, y) = ax.pt(i as f64 + 0.15, 100.0 * s.random_reached_paper);
            f.circle(x, y, 3.0, Some(RANDOM), None);
            let (x, y) = ax.pt(i as f64 - 0.05, 100.0 * s.reached_paper);
            f.circle(x, y, 4.5, Some(BEST), Some(BEST));
        }
    }
    f
}
