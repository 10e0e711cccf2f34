//! The `cambrain` binary as a user runs it: `world show`, `brain grow`, `bench`.

use std::path::Path;
use std::process::{Command, Output};

use cambrain_khepera::{worldfile, Bitmap, World};
use cambrain_tests::{cambrain_bin, dump_dom, ksim_worlds, scratch};
use serde_json::Value;

fn run(args: &[&str]) -> Output {
    Command::new(cambrain_bin())
        .args(args)
        .output()
        .expect("running cambrain")
}

fn ok_json(args: &[&str]) -> Value {
    let out = run(args);
    assert!(
        out.status.success(),
        "cambrain {args:?} failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap_or_else(|e| panic!("{e}: {}", String::from_utf8_lossy(&out.stdout)))
}

fn fails_with(args: &[&str], needle: &str) {
    let out = run(args);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "cambrain {args:?} should fail");
    assert!(err.contains(needle), "{needle:?} not in stderr of {args:?}: {err}");
    assert!(!err.contains("panicked"), "cambrain {args:?} panicked: {err}");
}

fn ints(v: &Value, key: &str) -> Vec<i64> {
    v[key]
        .as_array()
        .unwrap_or_else(|| panic!("no {key} in {v}"))
        .iter()
        .map(|x| x.as_i64().expect("integer"))
        .collect()
}

/// A world file with an obstacle from cell column `x0` to the right edge.
fn wall_world(dir: &Path, x0: i32) -> String {
    let mut b = Bitmap::default();
    for y in 0..500 {
        for x in x0..500 {
            b.set(x, y, true);
        }
    }
    let path = dir.join(format!("wall{x0}.world"));
    worldfile::save(&World::new("wall", b, vec![]), &path).unwrap();
    path.display().to_string()
}

#[test]
fn world_show_prints_ksim_readings_as_json() {
    let Some(ksim) = ksim_worlds("world_show_prints_ksim_readings_as_json") else {
        return;
    };
    let dir = scratch("show");
    // Worked out by hand from KSim's IR rule (see the khepera tests): a wall
    // from cell 280 gives sensor 2 the centre value 160 and 60 from each side ray.
    let v = ok_json(&[
        "world",
        "show",
        &wall_world(&dir, 280),
        "--pose",
        "500,500,0",
        "--no-noise",
        "--json",
    ]);
    assert_eq!(ints(&v, "ir"), vec![0, 0, 280, 280, 0, 0, 0, 0]);
    assert_eq!(ints(&v, "light"), vec![500; 8]);
    // In a shipped world, with noise: 8 integers each, in range.
    let lamp = ksim.join("lamp.world");
    let v = ok_json(&["world", "show", lamp.to_str().unwrap(), "--pose", "430,500,0", "--json"]);
    let (ir, light) = (ints(&v, "ir"), ints(&v, "light"));
    assert_eq!((ir.len(), light.len()), (8, 8));
    assert!(ir.iter().all(|&x| (0..=1023).contains(&x)), "{ir:?}");
    assert!(light.iter().all(|&x| (40..=525).contains(&x)), "{light:?}");
    assert!(light[2] < 400, "the lamp 70 mm ahead is bright: {light:?}");
    // Same seed, same noisy reading.
    assert_eq!(
        v,
        ok_json(&["world", "show", lamp.to_str().unwrap(), "--pose", "430,500,0", "--json"])
    );
}

#[test]
fn world_show_renders_png_and_svg() {
    let Some(ksim) = ksim_worlds("world_show_renders_png_and_svg") else {
        return;
    };
    let dir = scratch("render");
    let (png, svg) = (dir.join("w.png"), dir.join("w.svg"));
    let lamp = ksim.join("lamp.world");
    let out = run(&[
        "world",
        "show",
        lamp.to_str().unwrap(),
        "--png",
        png.to_str().unwrap(),
        "--svg",
        svg.to_str().unwrap(),
        "--scale",
        "2",
    ]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let table = String::from_utf8_lossy(&out.stdout);
    assert!(
        table.contains("ir") && table.contains("light") && table.contains("1 lamps on"),
        "{table}"
    );
    let decoder = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(&png).unwrap()));
    let reader = decoder.read_info().unwrap();
    assert_eq!((reader.info().width, reader.info().height), (1000, 1000));
    let svg = std::fs::read_to_string(&svg).unwrap();
    assert!(svg.starts_with("<svg") && svg.contains("<circle") && svg.trim_end().ends_with("</svg>"));
}

#[test]
fn world_show_reports_bad_files_and_flags() {
    let Some(ksim) = ksim_worlds("world_show_reports_bad_files_and_flags") else {
        return;
    };
    let dir = scratch("bad");
    fails_with(&["world", "show", "/nonexistent/none.world"], "/nonexistent/none.world");
    let good = std::fs::read_to_string(ksim.join("lamp.world")).unwrap();
    let cut = dir.join("cut.world");
    std::fs::write(&cut, &good[..3000]).unwrap();
    fails_with(
        &["world", "show", cut.to_str().unwrap()],
        "cut.world:8: expected bitmap word",
    );
    let lamp = ksim.join("lamp.world");
    fails_with(
        &["world", "show", lamp.to_str().unwrap(), "--pose", "1,2"],
        "expected X,Y,DEG",
    );
}

#[test]
fn brain_grow_prints_codica_cells() {
    let dir = scratch("grow");
    // A lone neuron seed (byte 0x40: seed, gate 0 = E-W axis) in the centre of
    // a 3x3 space: axons east and west, dendrites north and south.
    let f = dir.join("seed.bin");
    let mut bytes = vec![0u8; 9];
    bytes[4] = 0x40;
    std::fs::write(&f, &bytes).unwrap();
    let v = ok_json(&[
        "brain",
        "grow",
        "--dims",
        "3,3,1",
        "--codi-bytes",
        f.to_str().unwrap(),
        "--json",
    ]);
    assert_eq!(v["dims"], serde_json::json!([3, 3, 1]));
    let cells = v["cells"].as_array().unwrap();
    let at = |i: usize| {
        (
            cells[i]["type"].as_str().unwrap().to_string(),
            cells[i]["gate"].as_i64(),
        )
    };
    assert_eq!(at(4), ("neuron".into(), Some(0)));
    assert_eq!(at(3), ("axon".into(), Some(0)), "west axon: its input is its east side");
    assert_eq!(at(5), ("axon".into(), Some(1)));
    assert_eq!(
        at(7),
        ("dendrite".into(), Some(2)),
        "north dendrite writes slot N, which travels south"
    );
    assert_eq!(at(1), ("dendrite".into(), Some(3)));
    assert_eq!(at(0), ("blank".into(), None));
    // The picture form.
    let out = run(&["brain", "grow", "--dims", "3,3,1", "--codi-bytes", f.to_str().unwrap()]);
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains(".d.\naNa\n.d."), "{text}");
}

#[test]
fn brain_grow_rejects_bad_input() {
    let dir = scratch("grow-bad");
    let f = dir.join("short.bin");
    std::fs::write(&f, [0u8; 8]).unwrap();
    fails_with(
        &["brain", "grow", "--dims", "3,3,1", "--codi-bytes", f.to_str().unwrap()],
        "8 segments",
    );
    fails_with(
        &["brain", "grow", "--dims", "0,3,1", "--codi-bytes", f.to_str().unwrap()],
        "every side must be between 1 and 64",
    );
    fails_with(
        &["brain", "grow", "--dims", "3,3", "--codi-bytes", f.to_str().unwrap()],
        "expected X,Y,Z",
    );
    fails_with(
        &["brain", "grow", "--dims", "3,3,1", "--codi-bytes", "/nonexistent/c.bin"],
        "/nonexistent/c.bin",
    );
}

#[test]
fn bench_reports_every_key() {
    let v = ok_json(&["bench", "--json", "--seconds", "0.05"]);
    for key in [
        "ca_fast_cells_per_s_2d",
        "ca_oracle_cells_per_s_2d",
        "ca_fast_cells_per_s_3d",
        "ca_oracle_cells_per_s_3d",
        "robot_steps_per_s",
        "evaluations_per_s",
        "dispatch_overhead_us_per_genome",
        "speedup_2_workers",
        "machine_speedup_2_threads",
        "null_evals_per_s_64_workers",
    ] {
        let x = v[key].as_f64().unwrap_or_else(|| panic!("no {key} in {v}"));
        assert!(x.is_finite() && x > 0.0, "{key} = {x}");
    }
    // With two CPUs to pin to, the same figures with each worker process
    // (and each ceiling thread) pinned to one.
    if cfg!(target_os = "linux") && std::thread::available_parallelism().map_or(0, |n| n.get()) >= 2 {
        for key in ["speedup_2_workers_pinned", "machine_speedup_2_threads_pinned"] {
            let x = v[key].as_f64().unwrap_or_else(|| panic!("no {key} in {v}"));
            assert!(x.is_finite() && x > 0.0, "{key} = {x}");
        }
    }
}

#[test]
fn module_test_reports_the_metrics_of_a_baseline_and_of_an_artifact() {
    let Some(ksim) = ksim_worlds("module_test_reports_the_metrics_of_a_baseline_and_of_an_artifact") else {
        return;
    };
    let lamp = ksim.join("lamp.world");
    let lamp = lamp.to_str().unwrap();
    let args = [
        "module",
        "test",
        "--controller",
        "braitenberg",
        "--module",
        "follow-light",
        "--world",
        lamp,
    ];
    let v = ok_json(&[&args[..], &["--trials", "6", "--steps", "400", "--json"]].concat());
    for key in [
        "collision_rate",
        "collision_rate_before_reach",
        "mean_speed",
        "reach_rate",
    ] {
        let x = v[key].as_f64().unwrap_or_else(|| panic!("no {key} in {v}"));
        assert!((0.0..=1.0).contains(&x), "{key} = {x}");
    }
    assert!(v["mean_speed"].as_f64().unwrap() > 0.3, "the baseline drives: {v}");
    // Same seed, same report.
    assert_eq!(
        v,
        ok_json(&[&args[..], &["--trials", "6", "--steps", "400", "--json"]].concat())
    );

    // An artifact whose network is silent stands still: speed 0, no lamp reached
    // unless it started next to one, never a collision.
    let dir = scratch("module");
    let cfg = cambrain_brain::BrainConfig::default();
    let dims = cfg.space().unwrap();
    let silent = cambrain_brain::Chromosome::from_segments(dims, vec![0; dims.cells()]).unwrap();
    let a = cambrain_eval::artifact::Artifact::new(
        "avoid_obstacle",
        "test",
        1,
        0,
        cfg,
        cambrain_eval::ModuleInputs::Ir,
        cambrain_eval::Fitness::AvoidObstacle,
        vec![],
        &silent,
    );
    let path = a.save(&dir).unwrap();
    let v = ok_json(&[
        "module",
        "test",
        path.to_str().unwrap(),
        "--world",
        lamp,
        "--trials",
        "3",
        "--steps",
        "50",
        "--json",
    ]);
    assert_eq!(v["mean_speed"].as_f64(), Some(0.0), "{v}");
    assert_eq!(v["collision_rate"].as_f64(), Some(0.0), "{v}");
    // A broken artifact is named in the error.
    let bad = dir.join("broken.json");
    std::fs::write(&bad, "{\"format\": 3}").unwrap();
    fails_with(
        &["module", "test", bad.to_str().unwrap(), "--world", lamp],
        "broken.json",
    );
    fails_with(&["module", "test", "--world", lamp], "give the ARTIFACT");
}

fn silent_artifact(dir: &Path, module: &str, inputs: cambrain_eval::ModuleInputs, fitness: cambrain_eval::Fitness) {
    let cfg = cambrain_brain::BrainConfig::default();
    let dims = cfg.space().unwrap();
    let silent = cambrain_brain::Chromosome::from_segments(dims, vec![0; dims.cells()]).unwrap();
    cambrain_eval::artifact::Artifact::new(module, "test", 1, 0, cfg, inputs, fitness, vec![], &silent)
        .save(dir)
        .unwrap();
}

/// The attribute `name` of the element with id `id` in a dumped DOM.
fn attr(dom: &str, id: &str, name: &str) -> String {
    let at = dom
        .find(&format!("id=\"{id}\""))
        .unwrap_or_else(|| panic!("no #{id} in the page"));
    let rest = &dom[at..];
    let key = format!("{name}=\"");
    let start = rest.find(&key).unwrap_or_else(|| panic!("no {name} on #{id}")) + key.len();
    rest[start..start + rest[start..].find('"').unwrap()].to_string()
}

#[test]
fn survive_writes_every_file_from_artifacts_and_names_what_is_wrong() {
    let dir = scratch("survive");
    let modules = dir.join("artifacts");
    silent_artifact(
        &modules,
        "avoid_obstacle",
        cambrain_eval::ModuleInputs::Ir,
        cambrain_eval::Fitness::AvoidObstacle,
    );
    fails_with(
        &["survive", "--modules", modules.to_str().unwrap()],
        "no follow_light artifact",
    );
    silent_artifact(
        &modules,
        "follow_light",
        cambrain_eval::ModuleInputs::Light,
        cambrain_eval::Fitness::FollowLight,
    );
    let out = dir.join("out");
    let v = ok_json(&[
        "survive",
        "--modules",
        modules.to_str().unwrap(),
        "--steps",
        "3000",
        "--seed",
        "4",
        "--out",
        out.to_str().unwrap(),
        "--json",
    ]);
    for f in cambrain_survival::OUTPUT_FILES {
        assert!(out.join(f).is_file(), "{f} missing");
    }
    let summary: Value = serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary, v);
    let steps = v["steps_survived"].as_u64().unwrap();
    assert!(v["recharges"].is_u64(), "{v}");
    let total: u64 = [
        "recharging_battery",
        "following_light",
        "avoiding_obstacle",
        "going_straight",
    ]
    .iter()
    .map(|k| {
        v["selections"][k]
            .as_u64()
            .unwrap_or_else(|| panic!("no selections.{k} in {v}"))
    })
    .sum();
    assert_eq!(total + v["idle_steps"].as_u64().unwrap(), steps);
    let csv = std::fs::read_to_string(out.join("trace.csv")).unwrap();
    assert_eq!(csv.lines().count() as u64, steps + 1, "a header and one row per step");
    // Silent modules never move the robot away from its corner, so it never
    // recharges and the battery lasts exactly 2500 steps.
    assert_eq!(steps, 2500, "{v}");
    // A PNG is a PNG.
    let png = std::fs::read(out.join("actions.png")).unwrap();
    assert_eq!(&png[1..4], b"PNG");

    // Errors name what is wrong.
    let net = dir.join("bad.toml");
    std::fs::write(
        &net,
        "propositions = [\"p\"]\n[[node]]\nname = \"walker\"\npre = [\"q\"]\n",
    )
    .unwrap();
    fails_with(
        &[
            "survive",
            "--controllers",
            "braitenberg",
            "--network",
            net.to_str().unwrap(),
        ],
        "'walker'",
    );
    let lampless = dir.join("lampless.world");
    worldfile::save(&cambrain_eval::arenas::obstacle_arena(), &lampless).unwrap();
    fails_with(
        &[
            "survive",
            "--controllers",
            "braitenberg",
            "--world",
            lampless.to_str().unwrap(),
        ],
        "no lit lamp",
    );
}

#[test]
fn the_replay_page_renders_and_steps_through_the_trace_in_headless_chromium() {
    let dir = scratch("replay");
    let out = dir.join("out");
    ok_json(&[
        "survive",
        "--controllers",
        "braitenberg",
        "--steps",
        "1500",
        "--out",
        out.to_str().unwrap(),
        "--json",
    ]);
    let csv = std::fs::read_to_string(out.join("trace.csv")).unwrap();
    let header: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let row = |step: usize| -> Vec<String> {
        csv.lines()
            .nth(step + 1)
            .unwrap()
            .split(',')
            .map(str::to_string)
            .collect()
    };
    let page = out.join("replay.html");
    let url = format!("file://{}", page.display());
    // Opened at step 0: the arena is drawn and the status matches the trace.
    let Some(dom) = dump_dom(&url) else {
        return;
    };
    assert_eq!(attr(&dom, "status", "data-step"), "0");
    let drawn: u64 = attr(&dom, "status", "data-drawn").parse().unwrap();
    assert!(drawn > 10_000, "the arena canvas is drawn ({drawn} pixels)");
    // Opened at step 700 and stepped forward 37 times with the step button.
    let dom = dump_dom(&format!("{url}#step=700&clicks=37")).expect("chromium ran a moment ago");
    assert_eq!(attr(&dom, "status", "data-step"), "737");
    let r = row(737);
    assert_eq!(attr(&dom, "status", "data-selected"), r[col("selected")]);
    assert_eq!(attr(&dom, "status", "data-battery"), r[col("battery")]);
    assert!(dom.contains("id=\"slider\""), "the time slider is there");
}

#[test]
fn a_bad_zenoh_configuration_file_is_named_in_the_error() {
    let dir = scratch("zenoh-config");
    let bad = dir.join("bad.json5");
    std::fs::write(&bad, "{ mode: ").unwrap();
    let bad = bad.to_str().unwrap();
    fails_with(&["worker", "--config", bad], "bad.json5");
    fails_with(
        &[
            "coordinator",
            "--config",
            bad,
            "--preset",
            "quick",
            "--out",
            dir.join("o").to_str().unwrap(),
        ],
        "bad.json5",
    );
    fails_with(&["worker"], "--connect");
    fails_with(
        &["worker", "--connect", "tcp/127.0.0.1:1", "--cfg", "lease"],
        "write KEY:VALUE",
    );
    fails_with(
        &["status", "--connect", "tcp/127.0.0.1:1", "--cfg", "no/such/key:1"],
        "--cfg: no/such/key",
    );
    fails_with(&["watch", "--mode", "boss"], "router, peer or client");
}

#[test]
fn world_generate_writes_the_same_loadable_file_for_the_same_seed() {
    let dir = scratch("generate");
    let path = |n: &str| dir.join(n).to_str().unwrap().to_string();
    for kind in ["room", "corridor", "maze", "lamp", "survival"] {
        let (a, b) = (path(&format!("{kind}-a.world")), path(&format!("{kind}-b.world")));
        for out in [&a, &b] {
            let o = run(&["world", "generate", "--kind", kind, "--seed", "5", "--out", out]);
            assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        }
        assert!(
            std::fs::read(&a).unwrap() == std::fs::read(&b).unwrap(),
            "{kind}: not the same file"
        );
        let w = worldfile::load(Path::new(&a)).expect("the file loads");
        assert_eq!(
            w.lamps().len(),
            usize::from(kind == "lamp" || kind == "survival"),
            "{kind}"
        );
        // `world show` reads it like any KSim file.
        ok_json(&["world", "show", &a, "--json"]);
    }
    let png = path("maze.png");
    let o = run(&[
        "world",
        "generate",
        "--kind",
        "maze",
        "--seed",
        "6",
        "--out",
        &path("m.world"),
        "--png",
        &png,
    ]);
    assert!(o.status.success());
    assert!(std::fs::read(&png).unwrap().starts_with(b"\x89PNG"));
    fails_with(
        &[
            "world",
            "generate",
            "--kind",
            "cave",
            "--seed",
            "1",
            "--out",
            &path("x.world"),
        ],
        "room, corridor",
    );
}

/// `cambrain study` with the quick preset and a tiny test budget into `out`.
fn study(extra: &[&str], out: &Path) -> Output {
    let mut args = vec![
        "study", "--preset", "quick", "--arenas", "1", "--trials", "2", "--steps", "60",
    ];
    args.extend([
        "--survival-seeds",
        "1",
        "--survival-steps",
        "300",
        "--out",
        out.to_str().unwrap(),
    ]);
    args.extend(extra);
    run(&args)
}

#[test]
fn study_evolves_each_seed_tests_its_champions_and_writes_the_tables() {
    let dir = scratch("study");
    let out = dir.join("study");
    let o = study(&["--seeds", "3,4"], &out);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let md = std::fs::read_to_string(out.join("study.md")).unwrap();
    for needle in [
        "| 3 |",
        "| 4 |",
        "| Braitenberg |",
        "| Braitenberg, searching straight ahead |",
        "## Survival",
        "| Braitenberg modules, searching straight ahead |",
    ] {
        assert!(md.contains(needle), "{needle:?} not in {md}");
    }
    let csv = std::fs::read_to_string(out.join("study.csv")).unwrap();
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(lines.len(), 5, "a header, two seeds and the two baselines: {csv}");
    assert!(lines[1].starts_with("3,") && lines[3].starts_with("braitenberg,"));
    assert!(lines[4].starts_with("braitenberg_straight,"));
    assert!(lines.iter().all(|l| l.split(',').count() == 17), "{csv}");
    // And a figure of the same: a panel a measure, a column a seed.
    let svg = std::fs::read_to_string(out.join("study.svg")).unwrap();
    for needle in [
        "Avoiding Obstacle: collisions (",
        "Following Light: lamp reached (",
        "Survival: ",
        ">3</text>",
        ">4</text>",
    ] {
        assert!(svg.contains(needle), "{needle:?} not in study.svg");
    }
    let png = std::fs::read(out.join("study.png")).unwrap();
    assert!(png.starts_with(b"\x89PNG"), "study.png is a PNG");
    // The study's run of a seed is `cambrain run --seed S`'s, to the byte.
    let run_out = dir.join("run");
    let r = run(&[
        "run",
        "--preset",
        "quick",
        "--seed",
        "3",
        "--no-survive",
        "--workers",
        "1",
        "--out",
        run_out.to_str().unwrap(),
    ]);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    assert_eq!(
        std::fs::read(out.join("seed-3/summary.json")).unwrap(),
        std::fs::read(run_out.join("summary.json")).unwrap()
    );
    // Each champion records how validation chose it.
    for e in std::fs::read_dir(out.join("seed-3/artifacts")).unwrap() {
        let a = cambrain_eval::artifact::Artifact::load(&e.unwrap().path()).unwrap();
        let v = a.validation.expect("validation figures");
        assert_eq!(v.trials, 2);
        assert!(!v.candidates.is_empty());
    }
    // An experiment of one module, measured on the tuning arenas: only that
    // module's section, and no survival runs.
    let fl_only = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../experiments/variants/fl-default.toml");
    let tune = dir.join("tune");
    let fl_tuning = || {
        study(
            &[
                "--seeds",
                "5",
                "--experiment",
                fl_only.to_str().unwrap(),
                "--material",
                "tuning",
            ],
            &tune,
        )
    };
    let o = fl_tuning();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let md = std::fs::read_to_string(tune.join("study.md")).unwrap();
    assert!(
        md.contains("tuning arenas") && md.contains("from seeds 2^63 + 801..804"),
        "{md}"
    );
    assert!(md.contains("## Following Light") && md.contains("| 5 |"), "{md}");
    assert!(!md.contains("## Avoiding Obstacle"), "{md}");
    assert!(md.contains("No run has both modules"), "{md}");
    let csv = std::fs::read_to_string(tune.join("study.csv")).unwrap();
    let seed5 = csv.lines().find(|l| l.starts_with("5,")).expect("seed 5's row");
    let fields: Vec<&str> = seed5.split(',').collect();
    assert_eq!(fields.len(), 17, "{seed5}");
    assert!(
        fields[1..8].iter().all(|f| f.is_empty()),
        "no Avoiding Obstacle figures: {seed5}"
    );
    assert!(
        !fields[8].is_empty() && fields[11].is_empty(),
        "reach, and no survival: {seed5}"
    );
    // A finished seed is measured again, not evolved again, but only for
    // the experiment that evolved it: the built-in one is refused there.
    let o = fl_tuning();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let said = String::from_utf8_lossy(&o.stderr);
    assert!(said.contains("holds a finished run of this experiment"), "{said}");
    let o = study(&["--seeds", "5", "--material", "tuning"], &tune);
    assert!(!o.status.success());
    let said = String::from_utf8_lossy(&o.stderr);
    assert!(
        said.contains("seed-5 holds a run of experiment \"fl-default\", not \"paper\""),
        "{said}"
    );
    // Kept champions are measured as they are, whatever run made them and
    // whatever --experiment says: the same rows as the study that evolved
    // them, and nothing written where they are kept.
    let again = dir.join("again");
    let kept_csv = std::fs::read(out.join("study.csv")).unwrap();
    let o = study(
        &[
            "--seeds",
            "3,4",
            "--champions",
            out.to_str().unwrap(),
            "--experiment",
            fl_only.to_str().unwrap(),
        ],
        &again,
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(String::from_utf8_lossy(&o.stderr).contains("seed 3: measuring the champions in "));
    assert_eq!(std::fs::read(again.join("study.csv")).unwrap(), kept_csv);
    assert!(!again.join("seed-3").exists(), "nothing evolved into --out");
    assert_eq!(std::fs::read(out.join("study.csv")).unwrap(), kept_csv);
    let md = std::fs::read_to_string(again.join("study.md")).unwrap();
    assert!(md.contains("seed-N/artifacts, measured; nothing evolved"), "{md}");
    // A seed with none says where it looked.
    fails_with(
        &[
            "study",
            "--seeds",
            "9",
            "--champions",
            out.to_str().unwrap(),
            "--out",
            again.to_str().unwrap(),
        ],
        "seed 9: no champions to measure",
    );
}

#[test]
fn module_names_are_accepted_with_dashes_or_underscores() {
    let world = cambrain_tests::workspace().join("worlds/lamp-centre.world");
    let world = world.to_str().unwrap();
    let mut seen = Vec::new();
    for name in ["follow-light", "follow_light"] {
        let v = ok_json(&[
            "module",
            "test",
            "--controller",
            "braitenberg",
            "--module",
            name,
            "--world",
            world,
            "--trials",
            "2",
            "--steps",
            "40",
            "--json",
        ]);
        seen.push(v["fitness"].as_f64().unwrap());
    }
    assert_eq!(seen[0].to_bits(), seen[1].to_bits());
    let dir = scratch("names");
    for name in ["avoid-obstacle", "avoid_obstacle"] {
        fails_with(
            &["artifacts", "get", name, "--out", dir.to_str().unwrap()],
            "no artifact of module \"avoid_obstacle\"",
        );
    }
}

#[test]
fn experiment_check_prints_the_schedule_or_names_what_is_wrong() {
    let shipped = cambrain_tests::workspace().join("experiments/paper.toml");
    let out = run(&["experiment", "check", shipped.to_str().unwrap()]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let text = String::from_utf8_lossy(&out.stdout);
    for needle in [
        "module avoid_obstacle ([12, 12, 1] space; inputs ir_by_side, fitness avoid_obstacle)",
        "module follow_light ([12, 17, 1] space; inputs light_and_ir_by_side_stall, fitness reach_light)",
        "its own GA: population 800 in 8 island(s)",
        "its own GA: population 400 in 4 island(s)",
        "(validated over 384 trials), at most 100 generations",
        // 110 generations of Avoiding Obstacle's 800, 160 of Following Light's 400.
        "at most 152000 training evaluations",
        "(validated over 384 trials), at most 60 generations",
        "rooms, corridors and mazes",
        "at most 60 generations; fitness avoid_obstacle_cautious",
        "generated (lamp)",
        "the file is valid",
    ] {
        assert!(text.contains(needle), "{needle:?} not in {text}");
    }
    let dir = scratch("check");
    let bad = dir.join("bad.toml");
    let good = std::fs::read_to_string(&shipped).unwrap();
    std::fs::write(&bad, good.replace("count = 8, every = 5", "count = 0, every = 5")).unwrap();
    fails_with(
        &["experiment", "check", bad.to_str().unwrap()],
        "module[1].stage[2].generate",
    );
}

/// Per stage of each module, from `progress.jsonl` alone: generations run,
/// the last training line's best and mean, the last validation figure.
fn stages_of(progress: &str) -> Vec<(String, u64, u64, f64, f64, Option<f64>)> {
    let mut rows: Vec<(String, u64, u64, f64, f64, Option<f64>)> = Vec::new();
    let mut seen = std::collections::BTreeSet::new();
    for l in progress.lines() {
        let v: Value = serde_json::from_str(l).unwrap();
        let (m, s, g) = (
            v["module"].as_str().unwrap().to_string(),
            v["stage"].as_u64().unwrap(),
            v["generation"].as_u64().unwrap(),
        );
        if rows.last().map_or(true, |r| (r.0.as_str(), r.1) != (m.as_str(), s)) {
            rows.push((m.clone(), s, 0, 0.0, 0.0, None));
        }
        let r = rows.last_mut().unwrap();
        match v["validation"].as_f64() {
            Some(x) => r.5 = Some(x),
            None => {
                if seen.insert((m, s, g)) {
                    r.2 += 1;
                }
                r.3 = v["best"].as_f64().unwrap();
                r.4 = v["mean"].as_f64().unwrap();
            }
        }
    }
    rows
}

#[test]
fn a_run_writes_its_report_and_the_page_draws_the_runs_own_numbers() {
    let dir = scratch("report");
    let out = dir.join("out");
    let o = run(&[
        "run",
        "--preset",
        "quick",
        "--workers",
        "1",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let progress = std::fs::read_to_string(out.join("progress.jsonl")).unwrap();
    let lines: Vec<Value> = progress.lines().map(|l| serde_json::from_str(l).unwrap()).collect();
    // Progress lines carry worst, spread and time.
    let mut t = 0.0;
    for v in &lines {
        let (best, mean, worst) = (
            v["best"].as_f64().unwrap(),
            v["mean"].as_f64().unwrap(),
            v["worst"].as_f64().unwrap(),
        );
        assert!(worst <= mean && mean <= best, "{v}");
        assert!(v["std"].as_f64().unwrap() >= 0.0, "{v}");
        assert!(v["target"].as_f64().is_some(), "{v}");
        let e = v["elapsed_s"].as_f64().unwrap();
        assert!(e >= t, "time goes forward: {v}");
        t = e;
    }
    // The files.
    let csv = std::fs::read_to_string(out.join("generations.csv")).unwrap();
    assert_eq!(csv.lines().count(), lines.len() + 1, "a row per progress line");
    assert!(csv.starts_with("module,stage,stage_name,generation,round,best,mean,worst,std,"));
    let png = png::Decoder::new(std::io::BufReader::new(
        std::fs::File::open(out.join("fitness.png")).unwrap(),
    ));
    assert!(png.read_info().unwrap().info().width >= 600);
    let svg = std::fs::read_to_string(out.join("fitness.svg")).unwrap();
    assert!(svg.contains("avoid_obstacle: fitness per generation") && svg.contains("follow_light"));
    let page = std::fs::read_to_string(out.join("report.html")).unwrap();
    assert!(
        page.contains("survival/replay.html"),
        "the report links to the survival replay"
    );
    // `cambrain report` rebuilds them and prints the same per-stage numbers
    // as progress.jsonl.
    std::fs::remove_file(out.join("report.html")).unwrap();
    let want = stages_of(&progress);
    assert_eq!(want.len(), 6, "three stages per module");
    let r = run(&["report", out.to_str().unwrap(), "--json"]);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    assert!(out.join("report.html").is_file(), "report.html rebuilt");
    let got: Vec<Value> = String::from_utf8_lossy(&r.stdout)
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(got.len(), want.len());
    for (g, w) in got.iter().zip(&want) {
        assert_eq!(g["module"], w.0.as_str());
        assert_eq!(g["stage"].as_u64(), Some(w.1));
        assert_eq!(g["generations"].as_u64(), Some(w.2), "{g}");
        assert_eq!(g["best"].as_f64(), Some(w.3), "{g}");
        assert_eq!(g["mean"].as_f64(), Some(w.4), "{g}");
        assert_eq!(g["validation"].as_f64(), w.5, "{g}");
    }
    let text = run(&["report", out.to_str().unwrap()]);
    let text = String::from_utf8_lossy(&text.stdout).into_owned();
    let rows: Vec<&str> = text.lines().skip(1).collect();
    assert_eq!(rows.len(), want.len(), "{text}");
    for (row, w) in rows.iter().zip(&want) {
        let cells: Vec<&str> = row.split_whitespace().collect();
        assert_eq!(cells[0], w.0, "{row}");
        assert_eq!(cells[1], w.1.to_string(), "{row}");
        assert!(row.contains(&format!(" {}  ", w.2)), "generations {} in {row}", w.2);
        assert!(row.contains(&format!("{:.4}", w.3)), "best {} in {row}", w.3);
        if let Some(v) = w.5 {
            assert!(row.contains(&format!("{v:.4}")), "validation {v} in {row}");
        }
    }
    // The page in a real browser: curves drawn from the run's numbers.
    let Some(dom) = dump_dom(&format!("file://{}", out.join("report.html").display())) else {
        return;
    };
    let modules: Vec<String> = want.iter().map(|w| w.0.clone()).fold(Vec::new(), |mut v, m| {
        if !v.contains(&m) {
            v.push(m);
        }
        v
    });
    assert_eq!(attr(&dom, "status", "data-modules"), modules.join(","));
    let points: Vec<u64> = modules
        .iter()
        .map(|m| want.iter().filter(|w| &w.0 == m).map(|w| w.2).sum())
        .collect();
    let joined = |v: &[u64]| v.iter().map(u64::to_string).collect::<Vec<_>>().join(",");
    assert_eq!(attr(&dom, "status", "data-points"), joined(&points));
    assert_eq!(
        attr(&dom, "status", "data-hit"),
        joined(&points),
        "every best point lies on the drawn best line"
    );
    let best: Vec<f64> = attr(&dom, "status", "data-best")
        .split(',')
        .map(|s| s.parse().unwrap())
        .collect();
    for (m, b) in modules.iter().zip(&best) {
        let max = lines
            .iter()
            .filter(|v| v["module"] == m.as_str() && v["validation"].is_null())
            .map(|v| v["best"].as_f64().unwrap())
            .fold(f64::NEG_INFINITY, f64::max);
        assert_eq!(*b, max, "{m}");
    }
    let drawn: u64 = attr(&dom, "status", "data-drawn").parse().unwrap();
    assert!(drawn > 20_000, "the fitness canvases are drawn ({drawn} pixels)");
    // Each champion's network as grown from its artifact.
    let mut neurons = Vec::new();
    for m in &modules {
        let f = std::fs::read_dir(out.join("artifacts"))
            .unwrap()
            .map(|e| e.unwrap().path())
            .find(|p| p.file_name().unwrap().to_string_lossy().starts_with(m.as_str()))
            .unwrap();
        let a = cambrain_eval::artifact::Artifact::load(&f).unwrap();
        let g = cambrain_brain::io::grow_for(&a.brain, &a.chromosome().unwrap(), a.inputs.count()).unwrap();
        neurons.push(g.counts()[1] as u64);
    }
    assert_eq!(attr(&dom, "status", "data-neurons"), joined(&neurons));
}

#[test]
fn zenoh_errors_name_the_endpoint_and_what_to_try() {
    let dir = scratch("zenoh-errors");
    let taken = std::net::TcpListener::bind("127.0.0.1:0").unwrap();
    let busy = format!("tcp/127.0.0.1:{}", taken.local_addr().unwrap().port());
    let out = dir.join("o");
    let args = [
        "coordinator",
        "--listen",
        &busy,
        "--preset",
        "quick",
        "--out",
        out.to_str().unwrap(),
    ];
    fails_with(&args, &format!("cannot listen on {busy}"));
    let err = String::from_utf8_lossy(&run(&args).stderr).into_owned();
    assert!(err.contains("try: another process listens there"), "{err}");
    assert!(!err.contains(".rs:"), "no source locations in what users read: {err}");
    // Nothing listens here: the observer gives up and says so.
    let closed = {
        let l = std::net::TcpListener::bind("127.0.0.1:0").unwrap();
        format!("tcp/127.0.0.1:{}", l.local_addr().unwrap().port())
    };
    fails_with(
        &["status", "--connect", &closed],
        &format!("nothing answered at {closed}"),
    );
    fails_with(
        &["worker", "--connect", "10.0.0.5:7447"],
        "not a zenoh endpoint: write PROTOCOL/ADDRESS",
    );
    drop(taken);
}

#[test]
fn a_reader_that_stops_early_gets_no_panic() {
    // `cambrain brain grow ... | head -c 10`: the pipe closes early.
    let dir = scratch("broken-pipe");
    let bytes: Vec<u8> = (0..64 * 64 * 32u32)
        .map(|i| (i.wrapping_mul(2_654_435_761) >> 13) as u8)
        .collect();
    let file = dir.join("c.bin");
    std::fs::write(&file, bytes).unwrap();
    let mut child = Command::new(cambrain_bin())
        .args([
            "brain",
            "grow",
            "--dims",
            "64,64,32",
            "--codi-bytes",
            file.to_str().unwrap(),
        ])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let mut first = [0u8; 10];
    std::io::Read::read_exact(child.stdout.as_mut().unwrap(), &mut first).unwrap();
    drop(child.stdout.take());
    let out = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!err.contains("panicked"), "{err}");
    assert_eq!(out.status.code(), Some(141), "the exit status of a broken pipe");
}

/// The CPUs `pid`'s threads may each run on, as `/proc` lists them
/// (`Cpus_allowed_list`), one entry a thread.
#[cfg(target_os = "linux")]
fn threads_cpus(pid: u32) -> Vec<String> {
    let Ok(tasks) = std::fs::read_dir(format!("/proc/{pid}/task")) else {
        return Vec::new();
    };
    tasks
        .filter_map(|t| std::fs::read_to_string(t.ok()?.path().join("status")).ok())
        .filter_map(|s| {
            s.lines()
                .find_map(|l| l.strip_prefix("Cpus_allowed_list:"))
                .map(|v| v.trim().to_string())
        })
        .collect()
}

#[cfg(target_os = "linux")]
#[test]
fn a_worker_given_cpus_keeps_every_thread_on_them() {
    // This test process's own CPUs; the worker takes the last.
    let mine = threads_cpus(std::process::id());
    let last = mine[0]
        .rsplit([',', '-'])
        .next()
        .and_then(|c| c.parse::<usize>().ok())
        .expect("a CPU list");
    // Nothing listens on loopback's port 9: the worker keeps trying to
    // connect, with its threads (main, the runtime's, zenoh's) started.
    let mut child = Command::new(cambrain_bin())
        .args(["worker", "--connect", "tcp/127.0.0.1:9", "--run", "pin-test", "--cpus"])
        .arg(last.to_string())
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .expect("starting a worker");
    let deadline = std::time::Instant::now() + std::time::Duration::from_secs(20);
    let mut seen = Vec::new();
    while std::time::Instant::now() < deadline {
        seen = threads_cpus(child.id());
        if seen.len() >= 4 {
            break;
        }
        std::thread::sleep(std::time::Duration::from_millis(100));
    }
    let _ = child.kill();
    let _ = child.wait();
    assert!(seen.len() >= 4, "the worker started only {} threads", seen.len());
    assert!(
        seen.iter().all(|c| *c == last.to_string()),
        "threads on {seen:?}, not all on CPU {last}"
    );
    for (cpus, why) in [
        ("4095", "CPU 4095 is not one this process may run on"),
        ("2-1", "runs backwards"),
    ] {
        fails_with(&["worker", "--connect", "tcp/127.0.0.1:9", "--cpus", cpus], why);
    }
}

/// A validation round of many trials can take more per genome than a
/// worker's default budget, which guards workers against tasks from
/// anyone. `cambrain run`'s own workers serve its own experiment, so they
/// take it: the run finishes, where they would refuse every validation
/// batch and it would never end. A coordinator says what its remote
/// workers need.
#[test]
fn a_run_whose_validation_round_is_over_a_workers_default_budget_finishes() {
    let dir = cambrain_tests::scratch("big-validation");
    // 144 cells x 32 CA steps x 1000 steps x 660 trials = 3,041,280,000
    // CA cell updates a genome, over the default 3,000,000,000.
    let exp = dir.join("big-validation.toml");
    std::fs::write(
        &exp,
        r#"
name = "big-validation"
seed = 1
[brain]
dims = [12, 12, 1]
[ga]
population = 4
islands = 1
validate_top = 1
[[module]]
name = "avoid_obstacle"
inputs = "ir"
fitness = "avoid_obstacle"
[[module.stage]]
name = "straight"
world = "corridor-straight.world"
start = { kind = "fixed", poses = [[500, 860, 90]], jitter_mm = 10, jitter_deg = 15 }
steps = 1000
trials = 1
target = 0.99
max_generations = 1
validation_trials = 660
"#,
    )
    .unwrap();
    let out = dir.join("out");
    let mut child = Command::new(cambrain_bin())
        .args([
            "run",
            "--experiment",
            exp.to_str().unwrap(),
            "--no-survive",
            "--workers",
            "1",
            "--out",
        ])
        .arg(&out)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("starting a run");
    // Seconds of work; a run whose workers refuse its batches never ends.
    let deadline = std::time::Instant::now() + std::time::Duration::from_secs(300);
    let status = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break Some(s);
        }
        if std::time::Instant::now() > deadline {
            let _ = child.kill();
            let _ = child.wait();
            break None;
        }
        std::thread::sleep(std::time::Duration::from_millis(100));
    };
    let mut err = String::new();
    std::io::Read::read_to_string(child.stderr.as_mut().unwrap(), &mut err).unwrap();
    assert!(status.is_some(), "the run did not finish in 300 s: {err}");
    assert!(status.unwrap().success(), "{err}");
    let artifact = cambrain_eval::artifact::find_module(&out.join("artifacts"), "avoid_obstacle")
        .unwrap()
        .expect("the module's artifact");
    assert_eq!(artifact.validation.expect("validation figures").trials, 660);
    // A coordinator alone says what its workers need (it is stopped once it
    // has said so).
    let mut coordinator = Command::new(cambrain_bin())
        .args([
            "coordinator",
            "--experiment",
            exp.to_str().unwrap(),
            "--listen",
            "tcp/127.0.0.1:0",
            "--out",
        ])
        .arg(dir.join("coordinator"))
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("starting a coordinator");
    let mut lines = std::io::BufRead::lines(std::io::BufReader::new(coordinator.stderr.take().unwrap()));
    let said = lines
        .by_ref()
        .take(5)
        .map_while(Result::ok)
        .find(|l| l.contains("--max-work"));
    let _ = coordinator.kill();
    let _ = coordinator.wait();
    let said = said.expect("the coordinator names the budget its workers need");
    assert!(said.contains("start its workers with --max-work 3041280000"), "{said}");
}
