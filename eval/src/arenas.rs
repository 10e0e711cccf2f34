//! Arenas built in code: the default evaluation arena.

use std::sync::Arc;

use cambrain_khepera::world::wall_bricks;
use cambrain_khepera::{Object, ObjectKind, World};

use crate::{Fitness, ModuleInputs, StartPoses, Task};

/// A walled 1000 x 1000 mm arena with a few bricks and corks inside: the
/// arena of the default Avoiding Obstacle evaluation.
pub fn obstacle_arena() -> World {
    let mut objects = wall_bricks();
    let brick = |x, y, alpha_deg| Object {
        kind: ObjectKind::Brick,
        x,
        y,
        alpha_deg,
    };
    let cork = |x, y| Object {
        kind: ObjectKind::Cork,
        x,
        y,
        alpha_deg: 0,
    };
    objects.extend([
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
    ]);
    World::from_objects("obstacle-arena", objects)
}

/// The default Avoiding Obstacle evaluation: the obstacle arena, random start
/// poses, the 8 IR inputs, 2 trials of 800 steps with noise (spec 5.9).
pub fn default_avoid_task() -> Task {
    Task {
        world: Arc::new(obstacle_arena()),
        starts: StartPoses::Random {
            region: [60.0, 60.0, 940.0, 940.0],
        },
        inputs: ModuleInputs::Ir,
        fitness: Fitness::AvoidObstacle,
        steps: 800,
        trials: 2,
        noise: true,
    }
}
