//! Arenas built in code: the incremental stages of Avoiding Obstacle
//! (corridors, then the goal arena, which is also the default evaluation's)
//! and of Following Light (a lamp ahead, at any bearing, behind obstacles). `worlds/` holds them as KSim
//! world files (a test keeps the files and this code in step).

use std::sync::Arc;

use cambrain_khepera::world::wall_bricks;
use cambrain_khepera::{Object, ObjectKind, World};

use crate::{Fitness, ModuleInputs, StartPoses, Task};

/// Inner width of the corridors, mm (2.5 robot diameters).
pub const CORRIDOR_MM: i32 = 140;
/// A brick is 20 mm thick: a wall's bricks sit this far outside the corridor.
const HALF_BRICK: i32 = 10;

fn brick(x: i32, y: i32, alpha_deg: i32) -> Object {
    Object {
        kind: ObjectKind::Brick,
        x,
        y,
        alpha_deg,
    }
}

/// Bricks along an axis-aligned segment, 50 mm apart, covering it end to end.
fn wall(a: (i32, i32), b: (i32, i32), out: &mut Vec<Object>) {
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    assert!(dx == 0 || dy == 0, "corridor walls are axis-aligned");
    let len = dx.abs().max(dy.abs());
    let n = (len + 49) / 50;
    for k in 0..n.max(1) {
        // Centres spread so the first and last bricks end at a and b.
        let t = if n <= 1 {
            0.5
        } else {
            (25 + k * (len - 50) / (n - 1).max(1)) as f64 / len.max(1) as f64
        };
        let x = a.0 + (dx as f64 * t).round() as i32;
        let y = a.1 + (dy as f64 * t).round() as i32;
        out.push(brick(x, y, if dx == 0 { 90 } else { 0 }));
    }
}

/// A corridor of inner width [`CORRIDOR_MM`] along an axis-aligned centre
/// line, closed at both ends, inside KSim's walled arena.
pub fn corridor(name: &str, centre: &[(i32, i32)]) -> World {
    let mut objects = wall_bricks();
    let h = CORRIDOR_MM / 2 + HALF_BRICK;
    // Offset lines: at each vertex move by h along the left normals of the
    // segments meeting there (Y grows downwards).
    let dir = |a: (i32, i32), b: (i32, i32)| ((b.0 - a.0).signum(), (b.1 - a.1).signum());
    let n = centre.len();
    for side in [1, -1] {
        let mut pts = Vec::with_capacity(n);
        for i in 0..n {
            let din = if i > 0 {
                dir(centre[i - 1], centre[i])
            } else {
                dir(centre[0], centre[1])
            };
            let dout = if i + 1 < n { dir(centre[i], centre[i + 1]) } else { din };
            // Left normal of (dx, dy) on screen is (dy, -dx).
            let (nx, ny) = if din == dout {
                (din.1, -din.0)
            } else {
                (din.1 + dout.1, -din.0 - dout.0)
            };
            let ext = |d: (i32, i32), s: i32| (d.0 * s, d.1 * s);
            let mut p = (centre[i].0 + side * h * nx, centre[i].1 + side * h * ny);
            // Close the ends: extend the end points outwards by h.
            if i == 0 {
                let e = ext(din, -h);
                p = (p.0 + e.0, p.1 + e.1);
            }
            if i + 1 == n {
                let e = ext(dout, h);
                p = (p.0 + e.0, p.1 + e.1);
            }
            pts.push(p);
        }
        for w in pts.windows(2) {
            wall(w[0], w[1], &mut objects);
        }
    }
    // End caps.
    for (end, d) in [
        (centre[0], dir(centre[1], centre[0])),
        (centre[n - 1], dir(centre[n - 2], centre[n - 1])),
    ] {
        let c = (end.0 + d.0 * h, end.1 + d.1 * h);
        let (nx, ny) = (d.1, -d.0);
        wall((c.0 - nx * h, c.1 - ny * h), (c.0 + nx * h, c.1 + ny * h), &mut objects);
    }
    World::from_objects(name, objects)
}

/// Stage 1 of Avoiding Obstacle: a straight corridor, bottom to top.
pub fn straight_corridor() -> World {
    corridor("corridor-straight", &[(500, 900), (500, 100)])
}

/// Stage 2: straight up, then a right turn.
pub fn right_turn_corridor() -> World {
    corridor("corridor-right", &[(300, 900), (300, 300), (900, 300)])
}

/// Stage 3: up, right, up, left, up: left and right turns.
pub fn left_right_corridor() -> World {
    corridor(
        "corridor-left-right",
        &[(200, 900), (200, 650), (700, 650), (700, 350), (300, 350), (300, 100)],
    )
}

/// A walled 1000 x 1000 mm arena with a few bricks and corks inside: the
/// goal arena of Avoiding Obstacle and of the default evaluation.
pub fn obstacle_arena() -> World {
    walled(
        "obstacle-arena",
        None,
        vec![
            brick(300, 300, 0),
            brick(350, 300, 0),
            brick(700, 250, 90),
            brick(700, 300, 90),
            brick(250, 700, 45),
            brick(650, 700, 0),
            brick(700, 700, 0),
            brick(500, 500, 90),
            cork(450, 200),
            cork(800, 500),
            cork(200, 500),
            cork(500, 820),
        ],
    )
}

fn cork(x: i32, y: i32) -> Object {
    Object {
        kind: ObjectKind::Cork,
        x,
        y,
        alpha_deg: 0,
    }
}

/// KSim's walled arena: first the lamp (if any, KSim lists lamps first), then
/// the wall bricks, then `inside`.
fn walled(name: &str, lamp_at: Option<(i32, i32)>, inside: Vec<Object>) -> World {
    let mut objects: Vec<Object> = lamp_at.map(|(x, y)| lamp(x, y)).into_iter().collect();
    objects.extend(wall_bricks());
    objects.extend(inside);
    World::from_objects(name, objects)
}

fn lamp(x: i32, y: i32) -> Object {
    Object {
        kind: ObjectKind::LampOn,
        x,
        y,
        alpha_deg: 0,
    }
}

/// Stage 1 of Following Light: a lamp near the top wall of an empty walled
/// arena (the robot starts below it, facing it).
pub fn lamp_ahead() -> World {
    walled("lamp-ahead", Some((500, 200)), vec![])
}

/// Stage 2: a lamp in the middle of an empty walled arena (the robot starts
/// anywhere, facing anywhere).
pub fn lamp_centre() -> World {
    walled("lamp-centre", Some((500, 500)), vec![])
}

/// Stage 3: a lamp in the middle, half hidden behind bricks and corks.
pub fn lamp_obstacles() -> World {
    walled(
        "lamp-obstacles",
        Some((500, 500)),
        vec![
            brick(500, 380, 0),
            brick(550, 380, 0),
            brick(380, 550, 90),
            brick(620, 600, 90),
            brick(300, 250, 0),
            brick(750, 800, 0),
            cork(250, 750),
            cork(780, 300),
            cork(450, 650),
        ],
    )
}

/// The survival arena (spec 5.18; the paper's Figure 6 is not recoverable):
/// a walled arena with bricks and corks inside and one lamp near the top
/// right corner, whose 150 mm recharge area is kept clear. The robot starts
/// in the opposite corner.
pub fn survival_arena() -> World {
    walled(
        "survival",
        Some((800, 200)),
        vec![
            brick(300, 300, 0),
            brick(350, 300, 0),
            brick(500, 480, 90),
            brick(500, 530, 90),
            brick(250, 650, 45),
            brick(700, 700, 0),
            brick(750, 700, 0),
            brick(550, 230, 90),
            cork(400, 800),
            cork(650, 450),
            cork(200, 450),
            cork(850, 550),
        ],
    )
}

/// Every arena of this module, by file name.
pub fn all() -> Vec<(&'static str, World)> {
    vec![
        ("corridor-straight.world", straight_corridor()),
        ("corridor-right.world", right_turn_corridor()),
        ("corridor-left-right.world", left_right_corridor()),
        ("obstacle-arena.world", obstacle_arena()),
        ("lamp-ahead.world", lamp_ahead()),
        ("lamp-centre.world", lamp_centre()),
        ("lamp-obstacles.world", lamp_obstacles()),
        ("survival.world", survival_arena()),
    ]
}

/// The default Avoiding Obstacle evaluation: the obstacle arena, random start
/// poses, the 8 IR inputs, 2 trials of 800 steps with noise (spec 5.9).
pub fn default_avoid_task() -> Task {
    Task {
        worlds: vec![Arc::new(obstacle_arena())],
        starts: StartPoses::Random {
            region: [60.0, 60.0, 940.0, 940.0],
            away_from_lamp_mm: 0.0,
        },
        inputs: ModuleInputs::Ir,
        fitness: Fitness::AvoidObstacle,
        steps: 800,
        trials: 2,
        noise: true,
    }
}
