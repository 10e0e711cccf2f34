use super::*;
use cambrain_eval::arenas::survival_arena;
use cambrain_eval::Braitenberg;

fn baseline_modules() -> Modules {
    Modules {
        avoid: Box::new(Braitenberg::AvoidObstacle),
        follow: Box::new(Braitenberg::FollowLight),
    }
}

fn readings(max_ir: u16, min_light: u16) -> SensorReadings {
    let mut s = SensorReadings {
        ir: [0; 8],
        light: [500; 8],
        ..SensorReadings::default()
    };
    s.ir[2] = max_ir;
    s.light[5] = min_light;
    s
}

#[test]
fn the_states_use_the_papers_thresholds() {
    let cfg = SurvivalConfig::default();
    let lamp = (800.0, 200.0);
    let at = |x, y| Pose::from_degrees(x, y, 0.0);
    let (p, _) = situation(&cfg, &readings(701, 401), &at(800.0, 340.0), lamp, 2500.0);
    assert_eq!(
        p,
        [true, true, true, true, false],
        "in area (140 mm), obstacles close, near, light low"
    );
    let (p, _) = situation(&cfg, &readings(700, 400), &at(800.0, 360.0), lamp, 2500.0);
    assert_eq!(
        p,
        [false, false, true, false, false],
        "exactly 700: neither close nor nothing around"
    );
    let (p, _) = situation(&cfg, &readings(699, 50), &at(100.0, 900.0), lamp, 2500.0);
    assert_eq!(
        p,
        [false, false, false, false, true],
        "990 mm from the lamp is not near"
    );
    let (_, g) = situation(&cfg, &readings(0, 500), &at(100.0, 900.0), lamp, 2000.0);
    assert_eq!(g, [0.2, 0.0], "full battery (m - n)/m; not zero only below half");
    let (_, g) = situation(&cfg, &readings(0, 500), &at(100.0, 900.0), lamp, 1000.0);
    assert_eq!(g, [0.6, 1.0]);
}

#[test]
fn a_cork_between_two_sensors_rays_pins_going_straight_unless_blocked_moves_count() {
    // A pose from a training survival run that ended pinned (arena 2^63 +
    // 907, EXPERIMENTS.md section 3, "A blocked move as an obstacle close"):
    // a cork touches the robot ahead and to its right, between two IR
    // sensors' rays (one side sensor reads 600, the others 0), 830 mm from
    // the lamp.
    use cambrain_eval::generate::{generate, ArenaKind, TRAINING_SEED_BIT};
    let world = generate(ArenaKind::Survival, TRAINING_SEED_BIT + 907);
    let lamp = world.lamps().iter().find(|l| l.on).map(|l| (l.x, l.y)).unwrap();
    let pose = Pose::from_degrees(297.705, 870.201, 157.072);
    let mut robot = Robot::new(pose);
    let mut rng = stream(1, 0, Stream::Sim);
    let before = robot.sense(&world, &mut rng, false);
    assert!(before.max_ir() < 700, "the cork reads {:?}", before.ir);
    assert!(
        robot.act(&world, 5, 5, &mut rng, false),
        "Going Straight drives into the cork"
    );
    assert_eq!(
        robot.pose, pose,
        "KSim's collision rule puts the robot back where it was"
    );
    let after = robot.sense(&world, &mut rng, false);
    assert!(after.stalled && after.max_ir() < 700);
    let d = ((pose.x - lamp.0).powi(2) + (pose.y - lamp.1).powi(2)).sqrt();
    assert!(
        d > 800.0,
        "far from the lamp ({d:.0} mm): Following Light is not executable"
    );
    let (paper, _) = situation(&SurvivalConfig::default(), &after, &pose, lamp, 2500.0);
    assert_eq!(
        paper,
        [false, false, false, true, true],
        "the paper's states: nothing around, so Going Straight again, for ever"
    );
    let cfg = SurvivalConfig {
        blocked_is_close: true,
        ..SurvivalConfig::default()
    };
    let (p, _) = situation(&cfg, &after, &pose, lamp, 2500.0);
    assert_eq!(
        p,
        [false, true, false, true, false],
        "obstacles close: Avoiding Obstacle's turn"
    );
    let (p, _) = situation(&cfg, &before, &pose, lamp, 2500.0);
    assert_eq!(
        p,
        [false, false, false, true, true],
        "before the blocked move the IR maximum decides, with the option too"
    );
}

#[test]
fn the_battery_drains_one_per_step_and_recharges_200_inside_the_area() {
    let world = survival_arena();
    let t = run(
        &world,
        &mut baseline_modules(),
        Policy::Maes(Box::new(Network::paper())),
        &SurvivalConfig::default(),
        7,
    )
    .unwrap();
    assert!(t.rows.len() > 10);
    for w in t.rows.windows(2) {
        let (a, b) = (&w[0], &w[1]);
        let mut want = a.battery - 1.0;
        if a.selected == Some(RB) && a.props[0] {
            want = (want + 200.0).min(2500.0);
        }
        assert_eq!(b.battery, want, "step {}", a.step);
        if a.selected == Some(GS) {
            assert_eq!(a.motors, (5, 5));
        }
        if a.selected == Some(RB) {
            assert_eq!(a.motors, (0, 0));
        }
        if let Some(s) = a.selected {
            let ex = [a.props[0], a.props[3] && a.props[2], a.props[1], a.props[4]];
            assert!(
                ex[s],
                "step {}: selected {} while not executable",
                a.step, BEHAVIOURS[s]
            );
        }
    }
    let s = &t.summary;
    assert_eq!(s.steps_survived as usize, t.rows.len());
    assert_eq!(s.recharges, s.selections["recharging_battery"]);
    assert_eq!(s.selections.values().sum::<u32>() + s.idle_steps, s.steps_survived);
    if !s.capped {
        assert!(s.final_battery <= 0.0);
    }
    // Without recharging, 2500 units last exactly 2500 steps.
    if s.recharges == 0 {
        assert_eq!(s.steps_survived, 2500);
    }
}

#[test]
fn the_same_seed_gives_the_same_run_and_another_seed_another() {
    let world = survival_arena();
    let cfg = SurvivalConfig {
        max_steps: 3000,
        ..SurvivalConfig::default()
    };
    let go = |seed| {
        trace_csv(
            &run(
                &world,
                &mut baseline_modules(),
                Policy::Maes(Box::new(Network::paper())),
                &cfg,
                seed,
            )
            .unwrap(),
        )
    };
    assert_eq!(go(3), go(3));
    assert_ne!(go(3), go(4));
}

#[test]
fn the_priority_baseline_recharges_whenever_it_can_and_random_picks_only_executable_nodes() {
    let world = survival_arena();
    let cfg = SurvivalConfig {
        max_steps: 6000,
        ..SurvivalConfig::default()
    };
    let t = run(&world, &mut baseline_modules(), Policy::Priority, &cfg, 1).unwrap();
    for r in &t.rows {
        if r.props[0] {
            assert_eq!(r.selected, Some(RB), "step {}", r.step);
        }
    }
    let t = run(&world, &mut baseline_modules(), Policy::Random, &cfg, 1).unwrap();
    let mut seen = [false; 4];
    for r in &t.rows {
        let ex = [r.props[0], r.props[3] && r.props[2], r.props[1], r.props[4]];
        if let Some(s) = r.selected {
            assert!(ex[s]);
            seen[s] = true;
        }
    }
    assert!(seen[AO] && seen[GS], "{seen:?}");
}

#[test]
fn a_world_without_a_lamp_or_a_foreign_network_is_refused_with_a_reason() {
    let world = cambrain_eval::arenas::obstacle_arena();
    let e = run(
        &world,
        &mut baseline_modules(),
        Policy::Priority,
        &SurvivalConfig::default(),
        1,
    )
    .err()
    .unwrap();
    assert!(e.to_string().contains("no lit lamp"), "{e}");
    let net = Network::from_toml("propositions = [\"p\"]\n[[node]]\nname = \"n\"\npre = [\"p\"]\n").unwrap();
    let e = run(
        &survival_arena(),
        &mut baseline_modules(),
        Policy::Maes(Box::new(net)),
        &SurvivalConfig::default(),
        1,
    )
    .err()
    .unwrap();
    assert!(e.to_string().contains("nodes must be"), "{e}");
    let cfg = SurvivalConfig {
        start: Some([5.0, 5.0, 0.0]),
        ..SurvivalConfig::default()
    };
    let e = run(&survival_arena(), &mut baseline_modules(), Policy::Priority, &cfg, 1)
        .err()
        .unwrap();
    assert!(e.to_string().contains("obstacle"), "{e}");
}

#[test]
fn every_output_file_is_written_and_the_csv_has_one_row_per_step() {
    let world = survival_arena();
    let cfg = SurvivalConfig {
        max_steps: 400,
        ..SurvivalConfig::default()
    };
    let t = run(
        &world,
        &mut baseline_modules(),
        Policy::Maes(Box::new(Network::paper())),
        &cfg,
        2,
    )
    .unwrap();
    let dir = std::env::temp_dir().join(format!("cambrain-survival-test-{}", std::process::id()));
    let files = write_outputs(&t, &world, &dir).unwrap();
    assert_eq!(files.len(), OUTPUT_FILES.len(), "nothing more, nothing less: {files:?}");
    for name in OUTPUT_FILES {
        let p = dir.join(name);
        assert!(files.contains(&p), "{name} listed");
        assert!(std::fs::metadata(&p).unwrap().len() > 100, "{name} written");
    }
    let csv = std::fs::read_to_string(dir.join("trace.csv")).unwrap();
    assert_eq!(csv.lines().count(), 401);
    assert!(csv.starts_with("step,x_mm,y_mm,heading_deg,battery,in_recharge_area,"));
    let s: Summary = serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    assert_eq!(s, t.summary);
    let _ = std::fs::remove_dir_all(&dir);
}
