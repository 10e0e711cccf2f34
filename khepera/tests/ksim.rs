//! KSim fidelity: shipped worlds, file errors, sensor values worked out by
//! hand from KSim's rules, the motor model, collisions, and a golden run.

use std::f64::consts::PI;
use std::path::PathBuf;

use cambrain_khepera::world::wall_bricks;
use cambrain_khepera::{worldfile, Bitmap, Object, ObjectKind, Pose, Robot, World};
use rand::SeedableRng;
use rand_pcg::Pcg64Mcg;
use sha2::{Digest, Sha256};

/// The KSim 2.0 world files (not part of this repository: see the README):
/// `$CAMBRAIN_KSIM_WORLDS`, or `../shared/ksim/worlds` beside it. Without
/// them a test says SKIPPED and passes, unless `CAMBRAIN_REQUIRE_KSIM=1`
/// (as in CI), which makes it fail.
fn worlds_dir(test: &str) -> Option<PathBuf> {
    let dir = std::env::var_os("CAMBRAIN_KSIM_WORLDS")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../shared/ksim/worlds"));
    if dir.is_dir() {
        return Some(dir);
    }
    let why = format!(
        "KSim worlds not found at {}: set CAMBRAIN_KSIM_WORLDS to the folder of KSim 2.0 .world files",
        dir.display()
    );
    assert!(std::env::var("CAMBRAIN_REQUIRE_KSIM").as_deref() != Ok("1"), "{why}");
    // Straight to the process's stderr, past the test harness's capture, so
    // the skip shows in a normal `cargo test`.
    use std::io::Write as _;
    let _ = writeln!(std::io::stderr(), "SKIPPED {test}: {why}");
    None
}

fn shipped(dir: &std::path::Path) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "world"))
        .collect();
    v.sort();
    v
}

#[test]
fn every_shipped_world_loads_and_round_trips() {
    let Some(dir) = worlds_dir("every_shipped_world_loads_and_round_trips") else {
        return;
    };
    let files = shipped(&dir);
    assert_eq!(files.len(), 19, "expected the 19 KSim worlds");
    for f in files {
        let w = worldfile::load(&f).unwrap_or_else(|e| panic!("{e}"));
        assert!(w.bitmap.count() > 5_000, "{}: bitmap nearly empty", f.display());
        assert!(
            w.objects.len() > 40,
            "{}: only {} objects",
            f.display(),
            w.objects.len()
        );
        let again = worldfile::parse(&worldfile::write(&w), "round trip").unwrap();
        assert_eq!(again.bitmap, w.bitmap, "{}", f.display());
        assert_eq!(again.objects, w.objects, "{}", f.display());
        assert_eq!(again.kit, w.kit, "{}", f.display());
    }
}

#[test]
fn shipped_worlds_have_what_their_files_say() {
    let Some(dir) = worlds_dir("shipped_worlds_have_what_their_files_say") else {
        return;
    };
    let lamp = worldfile::load(&dir.join("lamp.world")).unwrap();
    assert_eq!(lamp.lamps().len(), 1);
    assert_eq!(
        (lamp.lamps()[0].x, lamp.lamps()[0].y, lamp.lamps()[0].on),
        (500.0, 500.0, true)
    );
    assert_eq!(lamp.objects[0].kind, ObjectKind::LampOn);
    assert_eq!(lamp.objects.last().unwrap().kind, ObjectKind::Cork);
    // The file's bitmap has the wall bricks: x 0..20 mm is solid on the left.
    assert!(lamp.bitmap.get(5, 250) && lamp.bitmap.get(10, 250) && !lamp.bitmap.get(11, 250));
    // Objects on the bitmap's own line (some files do this) are read too.
    let lamps = worldfile::load(&dir.join("lamps.world")).unwrap();
    assert_eq!(
        lamps.objects[0],
        Object {
            kind: ObjectKind::Brick,
            x: 25,
            y: 14,
            alpha_deg: 0
        }
    );
}

#[test]
fn our_rasteriser_agrees_with_ksim_bitmaps() {
    let Some(dir) = worlds_dir("our_rasteriser_agrees_with_ksim_bitmaps") else {
        return;
    };
    // KSim scans its drawing; we draw the same objects ourselves. They agree on
    // all but a thin rim (lamps and brick edges are drawn a little differently).
    // test3.world is the exception: its stored bitmap is solid, every cell an
    // obstacle, whatever its objects say.
    for f in shipped(&dir) {
        let w = worldfile::load(&f).unwrap();
        if f.ends_with("test3.world") {
            assert_eq!(w.bitmap.count(), 500 * 500);
            continue;
        }
        let ours = World::from_objects("ours", w.objects.clone());
        let mut differ = 0;
        for y in 0..500 {
            for x in 0..500 {
                differ += (ours.bitmap.get(x, y) != w.bitmap.get(x, y)) as usize;
            }
        }
        let frac = differ as f64 / w.bitmap.count() as f64;
        assert!(
            frac < 0.12,
            "{}: {differ} cells differ ({:.1} % of obstacle cells)",
            f.display(),
            100.0 * frac
        );
    }
}

fn assert_syntax(text: &str, line: usize, needle: &str) {
    let e = worldfile::parse(text, "bad.world").unwrap_err().to_string();
    assert!(e.starts_with(&format!("bad.world:{line}:")), "wrong place: {e}");
    assert!(e.contains(needle), "{needle:?} not in: {e}");
}

#[test]
fn corrupt_world_files_get_errors_that_say_where() {
    let Some(dir) = worlds_dir("corrupt_world_files_get_errors_that_say_where") else {
        return;
    };
    let good = std::fs::read_to_string(dir.join("lamp.world")).unwrap();
    // Truncated in the middle of the bitmap.
    assert_syntax(&good[..5000], 8, "truncated");
    // Truncated among the objects.
    let cut = good.trim_end().rfind('\n').unwrap();
    assert_syntax(&good[..cut], 87, "truncated");
    // A bad header, a bad heading, a bad hex word, a bad object type.
    assert_syntax("x,1\n", 1, "header");
    assert_syntax("1,1\nbrick\nzero\n", 3, "heading");
    assert_syntax(&good.replacen("7ff", "7fz", 1), 8, "bitmap word");
    let lines: Vec<&str> = good.lines().collect();
    let mut bad: Vec<String> = lines.iter().map(|s| s.to_string()).collect();
    bad[9] = "7,25,14,0,1".into();
    assert_syntax(&bad.join("\n"), 10, "object type");
    bad[9] = "0,25,14,0,5".into();
    assert_syntax(&bad.join("\n"), 10, "hasNext");
    // Junk after the last object.
    assert_syntax(&format!("{good}0,1,2,3,0\n"), 89, "end of the file");
    // A missing file names the file.
    let e = worldfile::load(std::path::Path::new("/nonexistent/x.world"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("/nonexistent/x.world"), "{e}");
    // Empty text.
    assert_syntax("", 1, "header");
}

/// An empty bitmap with obstacle columns from `x0` (cells) to the right.
fn wall_from(x0: i32) -> World {
    let mut b = Bitmap::default();
    for y in 0..500 {
        for x in x0..500 {
            b.set(x, y, true);
        }
    }
    World::new("wall", b, vec![])
}

fn quiet() -> Pcg64Mcg {
    Pcg64Mcg::seed_from_u64(0)
}

#[test]
fn ir_values_match_hand_computed_ksim_values() {
    // Robot at (500, 500) facing +x. Sensor 2 sits at (524, 494) mm, cell
    // (262, 247); its centre ray samples cells x = 268, 272, 278, 284, 291 and
    // its side rays x = 264, 266, 270, 275, 282 (values 1023, 800, 600, 400, 60).
    let robot = Robot::new(Pose::from_degrees(500.0, 500.0, 0.0));
    for (wall, want) in [
        (292, 0),
        (285, 40),
        (283, 160),
        (280, 160 + 60 + 60),
        (276, 650 + 60 + 60),
        (275, 650 + 400 + 400),
    ] {
        let r = robot.sense(&wall_from(wall), &mut quiet(), false);
        assert_eq!(r.ir[2], want.min(1023), "wall at cell {wall}");
        assert_eq!(r.ir[0], 0, "the left sensor sees nothing");
        assert_eq!(r.ir[6], 0, "the rear sensor sees nothing");
    }
    // With noise: +-10 % around the value, and 0..6 where nothing is seen.
    let w = wall_from(280);
    let mut rng = Pcg64Mcg::seed_from_u64(7);
    for _ in 0..200 {
        let r = robot.sense(&w, &mut rng, true);
        assert!((252..308).contains(&r.ir[2]), "{}", r.ir[2]);
        assert!(r.ir[0] < 7);
    }
}

#[test]
fn light_values_match_hand_computed_ksim_values() {
    // A lamp 100 mm ahead of a robot facing +x, worked out with KSim's formula:
    // value = 500 - (int)(cos(1.5 angle) * (250 - r) / 250 * 450) within +-60 deg.
    let lamp = |x, y| Object {
        kind: ObjectKind::LampOn,
        x,
        y,
        alpha_deg: 0,
    };
    let w = World::new("lamp", Bitmap::default(), vec![lamp(600, 500)]);
    let r = Robot::new(Pose::from_degrees(500.0, 500.0, 0.0)).sense(&w, &mut quiet(), false);
    assert_eq!(r.light, [500, 480, 190, 189, 475, 500, 500, 500]);
    // A lamp 140 mm above a robot facing up.
    let w = World::new("lamp", Bitmap::default(), vec![lamp(300, 560)]);
    let r = Robot::new(Pose::from_degrees(300.0, 700.0, 90.0)).sense(&w, &mut quiet(), false);
    assert_eq!(r.light, [500, 461, 259, 258, 459, 500, 500, 500]);
    // A lamp that is off, or beyond 250 mm, gives darkness.
    let off = Object {
        kind: ObjectKind::LampOff,
        ..lamp(600, 500)
    };
    let w = World::new("off", Bitmap::default(), vec![off, lamp(900, 500)]);
    let r = Robot::new(Pose::from_degrees(500.0, 500.0, 0.0)).sense(&w, &mut quiet(), false);
    assert_eq!(r.light, [500; 8]);
    // Two lamps 36 mm straight ahead take 2 * 385 off: the value clamps at 50
    // (then +-5 % noise).
    let w = World::new("lamp", Bitmap::default(), vec![lamp(560, 494), lamp(560, 494)]);
    let r = Robot::new(Pose::from_degrees(500.0, 500.0, 0.0)).sense(&w, &mut quiet(), false);
    assert_eq!(r.light[2], 50);
    let mut rng = Pcg64Mcg::seed_from_u64(3);
    for _ in 0..100 {
        let r = Robot::new(Pose::from_degrees(500.0, 500.0, 0.0)).sense(&w, &mut rng, true);
        assert!((48..=52).contains(&r.light[2]), "{}", r.light[2]);
    }
}

#[test]
fn motors_move_5_mm_per_step_at_full_speed_and_turn_by_the_speed_difference() {
    let w = World::walled("open");
    let mut r = Robot::new(Pose::from_degrees(500.0, 500.0, 90.0));
    for _ in 0..10 {
        assert!(!r.act(&w, 10, 10, &mut quiet(), false));
    }
    assert!(
        (r.pose.x - 500.0).abs() < 1e-9 && (r.pose.y - 450.0).abs() < 1e-9,
        "{:?}",
        r.pose
    );
    // Right wheel 10, left 0: 0.1 rad per step, 2.5 mm per step.
    let mut r = Robot::new(Pose::from_degrees(500.0, 500.0, 0.0));
    r.act(&w, 0, 10, &mut quiet(), false);
    assert!((r.pose.alpha - 0.1).abs() < 1e-12);
    assert!((r.pose.x - (500.0 + 2.5 * (0.05f64).cos())).abs() < 1e-9);
    assert!((r.pose.y - (500.0 - 2.5 * (0.05f64).sin())).abs() < 1e-9);
    // Speeds are clamped to -10..10.
    let mut r = Robot::new(Pose::from_degrees(500.0, 500.0, 0.0));
    r.act(&w, 50, 50, &mut quiet(), false);
    assert!((r.pose.x - 505.0).abs() < 1e-9);
    // Noise: +-10 % on the distance.
    let mut rng = Pcg64Mcg::seed_from_u64(11);
    for _ in 0..100 {
        let mut r = Robot::new(Pose::from_degrees(500.0, 500.0, 0.0));
        r.act(&w, 10, 10, &mut rng, true);
        assert!((4.5..5.5).contains(&(r.pose.x - 500.0)), "{:?}", r.pose);
    }
}

#[test]
fn collisions_restore_the_pose_and_slide_off_side_contacts() {
    // Facing the wall head on: the pose is restored exactly.
    let w = wall_from(280);
    let start = Pose::from_degrees(528.0, 500.0, 0.0);
    let mut r = Robot::new(start);
    assert!(r.act(&w, 10, 10, &mut quiet(), false));
    assert_eq!(r.pose, start);
    assert!(r.bumped);
    // The readings after a blocked move say so; after a free one they do not.
    assert!(!Robot::new(start).sense(&w, &mut quiet(), false).stalled);
    assert!(r.sense(&w, &mut quiet(), false).stalled);
    r.act(&w, -10, -10, &mut quiet(), false);
    assert!(!r.sense(&w, &mut quiet(), false).stalled);
    // A robot crawling towards the wall never passes it.
    let mut r = Robot::new(Pose::from_degrees(400.0, 500.0, 0.0));
    let mut bumps = 0;
    for _ in 0..100 {
        bumps += r.act(&w, 10, 10, &mut quiet(), false) as u32;
    }
    assert!(bumps > 50 && r.pose.x < 560.0 - 27.0, "{:?}", r.pose);
    // A wall touched at a side point (the robot faces up, the wall is to its
    // right, the east point (15, 0) hits): restored and moved 15/11 = 1 mm
    // away from the contact, heading kept.
    let start = Pose::from_degrees(531.0, 500.0, 90.0);
    let mut r = Robot::new(start);
    assert!(r.act(&w, 10, 10, &mut quiet(), false));
    assert_eq!(
        (r.pose.x, r.pose.y, r.pose.alpha),
        (start.x - 1.0, start.y, start.alpha)
    );
}

#[test]
fn readings_without_noise_are_a_pure_function_of_world_and_pose() {
    let Some(dir) = worlds_dir("readings_without_noise_are_a_pure_function_of_world_and_pose") else {
        return;
    };
    let w = worldfile::load(&dir.join("chaos.world")).unwrap();
    let p = Pose::from_degrees(300.0, 300.0, 33.0);
    let a = Robot::new(p).sense(&w, &mut Pcg64Mcg::seed_from_u64(1), false);
    let b = Robot::new(p).sense(&w, &mut Pcg64Mcg::seed_from_u64(2), false);
    assert_eq!(a, b);
}

/// Golden run: a Braitenberg controller for 2000 noisy steps in lamp.world.
#[test]
fn golden_trajectory() {
    let Some(dir) = worlds_dir("golden_trajectory") else {
        return;
    };
    let w = worldfile::load(&dir.join("lamp.world")).unwrap();
    let mut rng = Pcg64Mcg::seed_from_u64(42);
    let mut r = Robot::new(Pose::from_degrees(200.0, 800.0, 45.0));
    let mut h = Sha256::new();
    let mut bumps = 0;
    for _ in 0..2000 {
        let s = r.sense(&w, &mut rng, true);
        let left_push = (s.ir[0] as i32 + s.ir[1] as i32 + s.ir[2] as i32) / 200;
        let right_push = (s.ir[3] as i32 + s.ir[4] as i32 + s.ir[5] as i32) / 200;
        bumps += r.act(
            &w,
            6 + left_push - right_push,
            6 + right_push - left_push,
            &mut rng,
            true,
        ) as u32;
        h.update(r.pose.x.to_le_bytes());
        h.update(r.pose.y.to_le_bytes());
        h.update(r.pose.alpha.to_le_bytes());
        for v in s.ir.iter().chain(&s.light) {
            h.update(v.to_le_bytes());
        }
    }
    let hash: String = h.finalize().iter().map(|b| format!("{b:02x}")).collect();
    assert!(bumps < 2000, "the robot was stuck all along");
    assert_eq!(hash, "613fb17e9fffa5c56b5e6adb0fceeed741e3c5be67f352bac9f3aad282566c15");
}

#[test]
fn walled_world_matches_ksim_default_walls() {
    let w = World::from_objects("walls", wall_bricks());
    let pose = Pose {
        x: 500.0,
        y: 500.0,
        alpha: PI / 2.0,
    };
    let s = Robot::new(pose).sense(&w, &mut quiet(), false);
    assert_eq!(s.ir, [0; 8], "nothing near the centre");
    let s = Robot::new(Pose::from_degrees(500.0, 60.0, 90.0)).sense(&w, &mut quiet(), false);
    assert!(s.ir[2] > 0 && s.ir[3] > 0, "the top wall is seen: {:?}", s.ir);
}
