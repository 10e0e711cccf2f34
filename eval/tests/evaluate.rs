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
