//! Contract tests of the evaluator: determinism, golden values, bad input.

use cambrain_brain::{BrainConfig, Chromosome, Dims};
use cambrain_eval::arenas::default_avoid_task;
use cambrain_eval::{evaluate, evaluate_traced, EvalError, StartPoses};
use rand::SeedableRng;
use rand_pcg::Pcg64Mcg;
use sha2::{Digest, Sha256};

fn chromosomes(n: u64) -> Vec<Chromosome> {
    let dims = BrainConfig::default().space().unwrap();
    (0..n)
        .map(|s| Chromosome::random(dims, 0.08, &mut Pcg64Mcg::seed_from_u64(s)))
        .collect()
}

#[test]
fn same_inputs_same_fitness_bit_for_bit() {
    let task = default_avoid_task();
    let cfg = BrainConfig::default();
    for c in chromosomes(4) {
        let a = evaluate(&cfg, &c, &task, 99).unwrap();
        let b = evaluate(&cfg, &c, &task, 99).unwrap();
        assert_eq!(a.fitness.to_bits(), b.fitness.to_bits());
        assert_eq!(a, b);
        let traced = evaluate_traced(&cfg, &c, &task, 99).unwrap();
        assert_eq!(
            traced.fitness.to_bits(),
            a.fitness.to_bits(),
            "recording must not change the result"
        );
        assert_eq!(traced.trials[0].poses.len(), 801);
        let opts = cambrain_eval::Options {
            record: false,
            prune: false,
        };
        let full = cambrain_eval::evaluate_with(&cfg, &c, &task, 99, opts).unwrap();
        assert_eq!(full, a, "pruning must not change the result");
    }
}

/// `evaluate_until` is `evaluate` while `stop` says no, to the bit, and
/// asks it before each trial and every `STOP_EVERY_STEPS` steps within
/// one; once it says yes the evaluation ends there with `None`.
#[test]
fn an_evaluation_stops_within_a_trial_once_asked_and_is_unchanged_otherwise() {
    use cambrain_eval::STOP_EVERY_STEPS;
    let mut task = default_avoid_task();
    task.trials = 3;
    // Not a multiple of the interval: the last ask of a trial is at step 192.
    task.steps = 3 * STOP_EVERY_STEPS + 10;
    let per_trial = 1 + (task.steps - 1) / STOP_EVERY_STEPS;
    assert_eq!(per_trial, 4);
    let cfg = BrainConfig::default();
    for c in chromosomes(3) {
        let asked = std::cell::Cell::new(0);
        let never = || {
            asked.set(asked.get() + 1);
            false
        };
        let whole = cambrain_eval::evaluate_until(&cfg, &c, &task, 99, &never)
            .unwrap()
            .unwrap();
        assert_eq!(whole, evaluate(&cfg, &c, &task, 99).unwrap());
        assert_eq!(
            asked.get(),
            task.trials * per_trial,
            "before each trial and every {STOP_EVERY_STEPS} steps"
        );
        for after in 0..task.trials * per_trial {
            let asked = std::cell::Cell::new(0);
            let stop = || {
                asked.set(asked.get() + 1);
                asked.get() > after
            };
            assert_eq!(cambrain_eval::evaluate_until(&cfg, &c, &task, 99, &stop).unwrap(), None);
            assert_eq!(asked.get(), after + 1, "stopped at its ask {after}");
        }
    }
}

#[test]
fn golden_fitness_values() {
    let task = default_avoid_task();
    let cfg = BrainConfig::default();
    let mut h = Sha256::new();
    let mut moved = 0;
    for (i, c) in chromosomes(12).iter().enumerate() {
        let e = evaluate(&cfg, c, &task, 1000 + i as u64).unwrap();
        h.update(e.fitness.to_bits().to_le_bytes());
        moved += e.trials.iter().any(|t| t.mean_speed != 0.0) as u32;
    }
    assert!(
        moved > 0,
        "no random chromosome moved the robot: the hash would say little"
    );
    let hash: String = h.finalize().iter().map(|b| format!("{b:02x}")).collect();
    assert_eq!(hash, "542a21aa1c862e6584cc5a4f365bd0c1283febec32aa7f520b41ef8e898369f2");
}

#[test]
fn a_silent_network_stands_still_and_scores_zero() {
    // No seeds and no direction bits: the input axons reach nothing.
    let dims = Dims::new(24, 24, 1).unwrap();
    let silent = Chromosome::from_segments(dims, vec![0; dims.cells()]).unwrap();
    let e = evaluate_traced(&BrainConfig::default(), &silent, &default_avoid_task(), 5).unwrap();
    assert_eq!(e.fitness, 0.0);
    for t in &e.trials {
        assert_eq!(t.mean_speed, 0.0);
        assert!(t.poses.windows(2).all(|w| w[0].x == w[1].x && w[0].y == w[1].y));
    }
}

#[test]
fn bad_inputs_are_errors() {
    let task = default_avoid_task();
    let small = Chromosome::from_segments(Dims::new(10, 10, 1).unwrap(), vec![0; 100]).unwrap();
    let e = evaluate(&BrainConfig::default(), &small, &task, 1).unwrap_err();
    assert!(e.to_string().contains("100 segments"), "{e}");
    let mut t = task.clone();
    t.steps = 0;
    assert!(matches!(
        evaluate(&BrainConfig::default(), &chromosomes(1)[0], &t, 1),
        Err(EvalError::BadTask(_))
    ));
    let mut t = task.clone();
    t.starts = StartPoses::Random {
        region: [10.0, 10.0, 20.0, 20.0],
        away_from_lamp_mm: 0.0,
    };
    let e = evaluate(&BrainConfig::default(), &chromosomes(1)[0], &t, 1).unwrap_err();
    assert!(matches!(e, EvalError::NoStartPose { .. }), "{e}");
}

#[test]
fn following_light_scores_nothing_in_the_dark() {
    // The obstacle arena has no lamp: without noise every light reading is
    // 500 and lambda is 0 at every step (with noise it would be up to 0.06).
    let mut task = default_avoid_task();
    task.noise = false;
    task.fitness = cambrain_eval::Fitness::FollowLight;
    task.inputs = cambrain_eval::ModuleInputs::Light;
    let avoid = default_avoid_task();
    let cfg = BrainConfig::default();
    let mut scored = 0;
    for (i, c) in chromosomes(12).iter().enumerate() {
        assert_eq!(evaluate(&cfg, c, &task, i as u64).unwrap().fitness, 0.0);
        scored += (evaluate(&cfg, c, &avoid, i as u64).unwrap().fitness > 0.0) as u32;
    }
    assert!(
        scored > 0,
        "no chromosome scored under Avoiding Obstacle either: the test would say little"
    );
}

#[test]
fn shipped_arena_files_match_the_code_that_draws_them() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../worlds");
    for (name, world) in cambrain_eval::arenas::all() {
        let file = cambrain_khepera::worldfile::load(&dir.join(name))
            .unwrap_or_else(|e| panic!("{e} (regenerate with: cargo run -p cambrain-eval --example arenas -- worlds)"));
        assert_eq!(file.bitmap, world.bitmap, "{name} differs from arenas.rs");
        assert_eq!(file.objects, world.objects, "{name} differs from arenas.rs");
    }
}

#[test]
fn corridor_starts_are_free_and_walls_are_close() {
    use cambrain_khepera::{Pose, Robot};
    use rand::SeedableRng;
    for (world, (x, y)) in [
        (cambrain_eval::arenas::straight_corridor(), (500.0, 860.0)),
        (cambrain_eval::arenas::right_turn_corridor(), (300.0, 860.0)),
        (cambrain_eval::arenas::left_right_corridor(), (200.0, 860.0)),
    ] {
        let mut r = Robot::new(Pose::from_degrees(x, y, 90.0));
        let s = r.sense(&world, &mut Pcg64Mcg::seed_from_u64(0), false);
        assert!(
            s.ir[0] > 0 && s.ir[5] > 0,
            "{}: side walls unseen {:?}",
            world.name,
            s.ir
        );
        assert!(
            s.ir[2] == 0 && s.ir[3] == 0,
            "{}: something ahead {:?}",
            world.name,
            s.ir
        );
        // Driving straight up, the robot does not touch a wall for 100 mm.
        for _ in 0..20 {
            assert!(
                !r.act(&world, 10, 10, &mut Pcg64Mcg::seed_from_u64(0), false),
                "{}",
                world.name
            );
        }
    }
}

/// Drives each `(steps, (l, r))` phase in turn, then stands still.
struct Scripted {
    phases: Vec<(u32, (i32, i32))>,
    step: u32,
}

impl cambrain_eval::Driver for Scripted {
    fn start_trial(&mut self, _: &mut cambrain_brain::Pcg64Fast) {
        self.step = 0;
    }
    fn drive(&mut self, _: &cambrain_khepera::SensorReadings, _: &mut cambrain_brain::Pcg64Fast) -> (i32, i32) {
        self.step += 1;
        let mut end = 0;
        for &(n, wheels) in &self.phases {
            end += n;
            if self.step <= end {
                return wheels;
            }
        }
        (0, 0)
    }
}

/// One noiseless trial of 300 steps in lamp-ahead.world (its lamp at (500,
/// 200)), from `[x, y, heading]`, scored by `fitness`.
fn lamp_ahead_task(fitness: cambrain_eval::Fitness, pose: [f64; 3]) -> cambrain_eval::Task {
    cambrain_eval::Task {
        worlds: vec![std::sync::Arc::new(cambrain_eval::arenas::lamp_ahead())],
        starts: StartPoses::Fixed {
            poses: vec![pose],
            jitter_mm: 0.0,
            jitter_deg: 0.0,
        },
        inputs: cambrain_eval::ModuleInputs::Light,
        fitness,
        steps: 300,
        trials: 1,
        noise: false,
    }
}

/// `task` driven by [`Scripted`] `phases`.
fn scripted(task: &cambrain_eval::Task, phases: &[(u32, (i32, i32))]) -> cambrain_eval::Evaluation {
    let mut d = Scripted {
        phases: phases.to_vec(),
        step: 0,
    };
    cambrain_eval::run_trials(&mut d, task, 5, false).unwrap()
}

#[test]
fn reaching_a_lamp_scores_the_approach_and_the_arrival() {
    use cambrain_eval::{Fitness, Task};
    // The lamp of lamp-ahead.world is at (500, 200); the robot starts 230 mm
    // below it, facing it, without noise.
    let task = |x: f64, y: f64, deg: f64| lamp_ahead_task(Fitness::ReachLight, [x, y, deg]);
    let run = |t: &Task, phases: &[(u32, (i32, i32))]| scripted(t, phases);
    let ahead = task(500.0, 430.0, 90.0);
    // Straight at it: 5 mm a step, within 100 mm after 130 mm.
    let e = run(&ahead, &[(300, (10, 10))]);
    let at = e.trials[0].reached_lamp.expect("drives straight into reach");
    assert!((25..=27).contains(&at), "reached at step {at}");
    assert_eq!(e.fitness, 1.0 - at as f64 / 600.0);
    // It drives on into the lamp and pushes: after arriving, that costs
    // nothing.
    assert!(e.trials[0].collisions > 200, "{e:?}");
    assert_eq!(e.trials[0].collisions_on_the_way, 0);
    let stop = run(&ahead, &[(30, (10, 10))]);
    assert_eq!(stop.trials[0].collisions, 0);
    assert_eq!(stop.fitness, e.fitness);
    // Arriving later scores less, and never below a half.
    let slow = run(&ahead, &[(300, (3, 3))]);
    let slow_at = slow.trials[0].reached_lamp.expect("slowly into reach");
    assert!(
        slow_at > at && slow.fitness < e.fitness && slow.fitness >= 0.5,
        "{slow:?}"
    );
    // Part of the way: 10 steps forward (50 mm of the 230), then still.
    let part = run(&ahead, &[(10, (10, 10))]);
    assert_eq!(part.trials[0].reached_lamp, None);
    assert!((part.fitness - 0.5 * 50.0 / 230.0).abs() < 1e-6, "{}", part.fitness);
    // Standing still or backing away closes nothing.
    assert_eq!(run(&ahead, &[(300, (0, 0))]).fitness, 0.0);
    assert_eq!(run(&ahead, &[(300, (-10, -10))]).fitness, 0.0);
    // Collisions before arriving cost their share of the steps, to the
    // fourth power (REACH_COLLISION_POWER): push into
    // the bottom wall for 45 steps, turn round, drive to the lamp and stop.
    let bumpy = run(
        &task(500.0, 930.0, -90.0),
        &[(45, (10, 10)), (16, (-10, 10)), (150, (10, 10))],
    );
    let (c, at) = (
        bumpy.trials[0].collisions,
        bumpy.trials[0].reached_lamp.expect("arrives"),
    );
    assert!(c > 20, "{bumpy:?}");
    assert_eq!(bumpy.trials[0].collisions_on_the_way, c);
    let want = (1.0 - at as f64 / 600.0) * (1.0 - c as f64 / at as f64).powi(4);
    assert!((bumpy.fitness - want).abs() < 1e-12, "{} against {want}", bumpy.fitness);
    // The per-step fitness is unchanged: it scores the same approach.
    let fl = Task {
        fitness: Fitness::FollowLight,
        ..ahead.clone()
    };
    assert!(run(&fl, &[(300, (10, 10))]).fitness > 0.0);
}

/// `reach_light_explore` scores a trial that never arrives by its search as
/// well as its approach: of two robots that close nothing, the one that
/// drives through more of the room's squares scores more, in proportion;
/// one that arrives scores as under `reach_light`.
#[test]
fn the_exploring_fitness_rewards_the_search_of_a_trial_that_never_arrives() {
    use cambrain_eval::{Fitness, Task};
    let task = |fitness: Fitness, deg: f64| lamp_ahead_task(fitness, [500.0, 430.0, deg]);
    let run = |t: &Task, phases: &[(u32, (i32, i32))]| scripted(t, phases).fitness;
    // Facing away from the lamp (at (500, 200)): standing still stays in
    // one square; driving 300 mm away (60 steps of 5 mm) goes through four
    // (y 430 to 730, squares of 100 mm). Neither closes any distance.
    let away = [(60, (10, 10)), (240, (0, 0))];
    let (still, moved) = (
        run(&task(Fitness::ReachLightExplore, -90.0), &[(300, (0, 0))]),
        run(&task(Fitness::ReachLightExplore, -90.0), &away),
    );
    assert!(still > 0.0 && (moved - 4.0 * still).abs() < 1e-12, "{still} {moved}");
    assert!(moved < 0.5, "searching never scores what arriving does");
    // `reach_light` sees none of it.
    assert_eq!(run(&task(Fitness::ReachLight, -90.0), &[(300, (0, 0))]), 0.0);
    assert_eq!(run(&task(Fitness::ReachLight, -90.0), &away), 0.0);
    // Arriving scores the same under both.
    let straight = [(300, (10, 10))];
    let arrived = run(&task(Fitness::ReachLightExplore, 90.0), &straight);
    assert!(arrived > 0.5);
    assert_eq!(arrived, run(&task(Fitness::ReachLight, 90.0), &straight));
}

/// `reach_light_strict` scores a trial as `reach_light` does but for the
/// power of its collision-free share on the way: the same clean arrival
/// scores the same, the same bumpy one scores by the eighth power.
#[test]
fn the_strict_fitness_costs_collisions_on_the_way_to_the_eighth_power() {
    use cambrain_eval::{Fitness, REACH_COLLISION_POWER, STRICT_COLLISION_POWER};
    let run = |f: Fitness, at: [f64; 3], phases: &[(u32, (i32, i32))]| scripted(&lamp_ahead_task(f, at), phases);
    let clean = [(300, (10, 10))];
    let ahead = [500.0, 430.0, 90.0];
    assert_eq!(
        run(Fitness::ReachLightStrict, ahead, &clean).fitness,
        run(Fitness::ReachLight, ahead, &clean).fitness
    );
    // Into the bottom wall for 45 steps, round, and to the lamp (as in the
    // test of `reach_light` above).
    let bumpy = [(45, (10, 10)), (16, (-10, 10)), (150, (10, 10))];
    let below = [500.0, 930.0, -90.0];
    let (strict, reach) = (
        run(Fitness::ReachLightStrict, below, &bumpy),
        run(Fitness::ReachLight, below, &bumpy),
    );
    let (c, at) = (
        strict.trials[0].collisions_on_the_way,
        strict.trials[0].reached_lamp.expect("arrives"),
    );
    assert!(c > 20, "{strict:?}");
    let free = 1.0 - c as f64 / at as f64;
    let arrival = 1.0 - at as f64 / 600.0;
    assert!((strict.fitness - arrival * free.powf(STRICT_COLLISION_POWER)).abs() < 1e-12);
    assert!((reach.fitness - arrival * free.powf(REACH_COLLISION_POWER)).abs() < 1e-12);
    assert!(strict.fitness < reach.fitness);
}

/// `reach_light_bar` scores a trial 1 for arriving and 0 for not, less
/// twice its share of collided steps on the way: a clean arrival scores 1
/// however late, a bumpy one 1 - 2 c / t, and a clean miss 0 however close
/// it came.
#[test]
fn the_bar_fitness_counts_arriving_less_twice_the_collisions_on_the_way() {
    use cambrain_eval::{Fitness, BAR_COLLISION_WEIGHT};
    let run =
        |at: [f64; 3], phases: &[(u32, (i32, i32))]| scripted(&lamp_ahead_task(Fitness::ReachLightBar, at), phases);
    let ahead = [500.0, 430.0, 90.0];
    let clean = run(ahead, &[(300, (10, 10))]);
    assert!(clean.trials[0].reached_lamp.is_some());
    assert_eq!(clean.trials[0].collisions_on_the_way, 0);
    assert_eq!(clean.fitness, 1.0);
    // Into the bottom wall for 45 steps, round, and to the lamp.
    let bumpy = run(
        [500.0, 930.0, -90.0],
        &[(45, (10, 10)), (16, (-10, 10)), (150, (10, 10))],
    );
    let (c, at) = (
        bumpy.trials[0].collisions_on_the_way,
        bumpy.trials[0].reached_lamp.expect("arrives"),
    );
    assert!(c > 20, "{bumpy:?}");
    assert!((bumpy.fitness - (1.0 - BAR_COLLISION_WEIGHT * c as f64 / at as f64)).abs() < 1e-12);
    // Standing still in front of the lamp: no arrival, no collision.
    let still = run(ahead, &[(300, (0, 0))]);
    assert!(still.trials[0].reached_lamp.is_none());
    assert_eq!(still.fitness, 0.0);
}

/// `avoid_obstacle_bar` scores a trial its per-step speed capped at 3/4 of
/// full speed (the cap scores 1, a collided step 0), less ten times its
/// share of collided steps: turning and nearness to walls cost nothing,
/// collisions cost far more than the speed they buy.
#[test]
fn the_avoid_bar_fitness_is_capped_speed_less_ten_times_the_collisions() {
    use cambrain_eval::{Fitness, AVOID_BAR_COLLISION_WEIGHT, CAUTIOUS_SPEED};
    assert_eq!(AVOID_BAR_COLLISION_WEIGHT, 10.0);
    let run =
        |at: [f64; 3], phases: &[(u32, (i32, i32))]| scripted(&lamp_ahead_task(Fitness::AvoidObstacleBar, at), phases);
    // Full speed into the bottom wall, and pushing on against it: every
    // step that moved scores the cap's 1.
    let wall = run([500.0, 930.0, -90.0], &[(300, (10, 10))]);
    let c = wall.trials[0].collisions;
    assert!(c > 20 && c < 300, "{wall:?}");
    let expected = (300 - c) as f64 / 300.0 - 10.0 * c as f64 / 300.0;
    assert!(
        (wall.fitness - expected).abs() < 1e-12,
        "{} against {expected}",
        wall.fitness
    );
    assert!(wall.fitness < 0.0);
    // 0.6 of full speed for 20 steps, then still: no collision, 0.6 / 0.75
    // a moving step.
    let slow = run([500.0, 930.0, 90.0], &[(20, (6, 6)), (280, (0, 0))]);
    assert_eq!(slow.trials[0].collisions, 0, "{slow:?}");
    let expected = 20.0 * 0.6 / CAUTIOUS_SPEED / 300.0;
    assert!(
        (slow.fitness - expected).abs() < 1e-12,
        "{} against {expected}",
        slow.fitness
    );
    // Turning on the spot moves nothing forward: 0, where a robot
    // driving straight at the cap would score 1.
    let spin = run([500.0, 930.0, 90.0], &[(300, (-10, 10))]);
    assert_eq!(spin.fitness, 0.0);
}

/// The artifact's JSON schema names every input and every fitness an
/// artifact can carry, by the names serde writes.
#[test]
fn the_artifact_schema_lists_every_input_and_fitness() {
    use cambrain_eval::{Fitness, ModuleInputs};
    // A variant added without adding it to `ALL` stops compiling here.
    for f in Fitness::ALL {
        match f {
            Fitness::AvoidObstacle
            | Fitness::FollowLight
            | Fitness::AvoidObstacleSafe
            | Fitness::AvoidObstacleCautious
            | Fitness::ReachLight
            | Fitness::ReachLightExplore
            | Fitness::ReachLightStrict
            | Fitness::ReachLightBar
            | Fitness::AvoidObstacleBar => {}
        }
    }
    for i in ModuleInputs::ALL {
        match i {
            ModuleInputs::Ir
            | ModuleInputs::Light
            | ModuleInputs::LightAndIr
            | ModuleInputs::LightAndIrBySide
            | ModuleInputs::LightAndIrBySideFrontMiddle
            | ModuleInputs::LightAndIrBySideStall
            | ModuleInputs::IrBySide => {}
        }
    }
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../protocol/schemas/artifact.schema.json");
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let schema: serde_json::Value = serde_json::from_str(&text).unwrap();
    let listed = |field: &str| -> Vec<String> {
        let e = &schema["properties"][field]["enum"];
        e.as_array()
            .unwrap_or_else(|| panic!("{}: properties.{field}.enum is not a list", path.display()))
            .iter()
            .map(|v| v.as_str().unwrap().to_string())
            .collect()
    };
    let name = |v: serde_json::Value| v.as_str().expect("a unit variant is a string").to_string();
    let fitness: Vec<String> = Fitness::ALL
        .iter()
        .map(|f| name(serde_json::to_value(f).unwrap()))
        .collect();
    let inputs: Vec<String> = ModuleInputs::ALL
        .iter()
        .map(|i| name(serde_json::to_value(i).unwrap()))
        .collect();
    assert_eq!(
        listed("fitness"),
        fitness,
        "{}: properties.fitness.enum",
        path.display()
    );
    assert_eq!(listed("inputs"), inputs, "{}: properties.inputs.enum", path.display());
}

#[test]
fn the_safe_avoid_obstacle_fitness_costs_collisions_to_the_fourth_power() {
    use cambrain_eval::{run_trials, Fitness, ModuleInputs, Task, REACH_COLLISION_POWER};
    // Drive into the bottom wall of an empty arena for the whole trial,
    // then the same trial without touching it.
    let task = |fitness, pose: [f64; 3]| Task {
        worlds: vec![std::sync::Arc::new(cambrain_khepera::World::walled("empty"))],
        starts: StartPoses::Fixed {
            poses: vec![pose],
            jitter_mm: 0.0,
            jitter_deg: 0.0,
        },
        inputs: ModuleInputs::Ir,
        fitness,
        steps: 100,
        trials: 1,
        noise: false,
    };
    let run = |t: &Task| {
        let mut d = Scripted {
            phases: vec![(100, (10, 10))],
            step: 0,
        };
        run_trials(&mut d, t, 5, false).unwrap()
    };
    let (plain, safe) = (
        run(&task(Fitness::AvoidObstacle, [500.0, 800.0, -90.0])),
        run(&task(Fitness::AvoidObstacleSafe, [500.0, 800.0, -90.0])),
    );
    let c = plain.trials[0].collisions;
    assert!(c > 20 && c < 100, "{plain:?}");
    let want = plain.fitness * (1.0 - c as f64 / 100.0).powf(REACH_COLLISION_POWER);
    assert!((safe.fitness - want).abs() < 1e-12, "{} against {want}", safe.fitness);
    assert!(safe.fitness < plain.fitness);
    // Without a collision (500 mm across the middle) the two agree.
    let (p, s) = (
        run(&task(Fitness::AvoidObstacle, [950.0, 500.0, 180.0])),
        run(&task(Fitness::AvoidObstacleSafe, [950.0, 500.0, 180.0])),
    );
    assert_eq!(p.trials[0].collisions, 0);
    assert!(p.fitness > 0.0 && p.fitness == s.fitness);
}
