use super::*;

fn line(module: &str, stage: u32, generation: u32, best: f64, validation: Option<f64>) -> Progress {
    Progress {
        run: "r".into(),
        module: module.into(),
        stage,
        stage_name: format!("s{stage}"),
        generation,
        best,
        mean: best / 2.0,
        worst: Some(0.0),
        std: Some(0.1),
        target: Some(0.5),
        elapsed_s: Some(generation as f64),
        evaluations: 10 * (generation as u64 + 1),
        validation,
        ..Progress::default()
    }
}

#[test]
fn validation_lines_join_their_generation_and_stages_say_how_they_ended() {
    let lines = vec![
        line("a", 0, 0, 0.2, None),
        line("a", 0, 1, 0.6, None),
        line("a", 0, 1, 0.6, Some(0.4)), // the target failed on validation
        line("a", 0, 2, 0.7, None),
        line("a", 0, 2, 0.7, Some(0.55)), // ... and then held
        line("a", 1, 0, 0.3, None),
        line("b", 0, 0, 0.1, None),
        line("b", 0, 0, 0.1, None), // logged twice around a restart
        line("b", 0, 1, 0.2, None),
    ];
    let c = curves(&lines, false);
    assert_eq!(c.len(), 2);
    assert_eq!(c[0].points.len(), 4);
    assert_eq!(c[0].points[1].validation, Some(0.4));
    assert_eq!(c[0].points[2].validation, Some(0.55));
    assert_eq!(c[0].points.iter().map(|p| p.x).collect::<Vec<_>>(), [0, 1, 2, 3]);
    let t = stage_table(&c);
    assert_eq!(t.len(), 3);
    assert_eq!((t[0].generations, t[0].best, t[0].validation), (3, 0.7, Some(0.55)));
    assert_eq!(t[0].ended, Ended::Target);
    assert_eq!(t[0].span, (0, 2));
    assert_eq!(t[1].ended, Ended::Cap, "0.3 < 0.5 and the run went on to module b");
    assert_eq!(c[1].points.len(), 2, "the repeated line replaced the first");
    assert_eq!(t[2].ended, Ended::Running);
    assert_eq!(curves(&lines, true).last().unwrap().stages[0].ended, Ended::Cap);
    let text = table_text(&t);
    assert_eq!(text.lines().count(), 4);
    assert!(text.lines().nth(1).unwrap().contains("0.7000"), "{text}");
}

#[test]
fn older_progress_lines_without_the_new_fields_still_load() {
    let old = r#"{"run":"r","module":"a","stage":0,"stage_name":"x","generation":0,"best":0.5,"mean":0.25,"evaluations":10,"evaluations_per_s":3.0,"workers":1,"spot_check_failures":0,"rejected_messages":0}"#;
    let lines = parse_progress(&format!("{old}\n\n{old}\n"), "f").unwrap();
    assert_eq!(lines.len(), 2);
    assert_eq!(lines[0].worst, None);
    let c = curves(&lines, true);
    assert_eq!(c[0].stages[0].target, None);
    assert_eq!(c[0].stages[0].ended, Ended::Unknown);
    let csv = generations_csv(&lines);
    assert_eq!(csv.lines().count(), 3);
    assert_eq!(csv.lines().nth(1).unwrap(), "a,0,x,0,train,0.5,0.25,,,,,10,3,,1");
    let err = parse_progress("{\"run\":1}\n", "p.jsonl").unwrap_err().to_string();
    assert!(err.contains("p.jsonl, line 1"), "{err}");
}

#[test]
fn the_csv_has_a_row_per_line_and_quotes_names_with_commas() {
    let mut l = line("a", 0, 0, 0.25, Some(0.125));
    l.stage_name = "rooms, corridors".into();
    let csv = generations_csv(&[l]);
    let row = csv.lines().nth(1).unwrap();
    assert!(
        row.starts_with("a,0,\"rooms, corridors\",0,validation,0.25,0.125,0,0.1,0.125,0.5,10,"),
        "{row}"
    );
}

#[test]
fn sparklines_scale_to_their_own_range() {
    assert_eq!(sparkline(&[0.0, 0.5, 1.0], 10), "▁▅█");
    assert_eq!(sparkline(&[1.0, 2.0, 3.0, 4.0], 2), "▁█");
    assert_eq!(sparkline(&[0.3, 0.3], 5), "▄▄");
    assert_eq!(sparkline(&[], 5), "");
    assert_eq!(sparkline(&[0.0, f64::NAN, 1.0], 5), "▁ █");
}

#[test]
fn the_figure_and_page_are_built_from_the_curves() {
    let lines: Vec<Progress> = (0..5).map(|g| line("a", 0, g, g as f64 / 5.0, None)).collect();
    let c = curves(&lines, true);
    let svg = fitness_figure(&c).svg();
    assert!(svg.contains("a: fitness per generation"));
    assert!(svg.matches("<polyline").count() > 3);
    let d = RunData {
        dir: PathBuf::from("/nonexistent"),
        run: "r</script>".into(),
        lines: lines.clone(),
        curves: c,
        artifacts: Vec::new(),
        finished: true,
    };
    let page = html(&d);
    assert!(!page.contains("r</script>"), "the run name cannot close the script");
    assert!(page.contains("\"best\":0.8"));
}

#[test]
fn the_study_figure_puts_each_seed_at_its_figures_against_the_bar() {
    use crate::study::{AvoidFigures, FollowFigures, Row, SurvivalFigures};
    let avoid = |c: f64, v: f64| {
        ["room", "corridor", "maze"]
            .iter()
            .map(|k| {
                (
                    k.to_string(),
                    AvoidFigures {
                        collision_rate: c,
                        mean_speed: v,
                    },
                )
            })
            .collect::<Vec<_>>()
    };
    let survival = |s: f64| SurvivalFigures {
        reached_paper: s,
        median_steps: 5000.0,
        random_reached_paper: 0.5,
        random_median_steps: 4000.0,
        by_arena: Vec::new(),
    };
    let good = Row {
        seed: Some(7),
        avoid: avoid(0.0, 0.7),
        follow: Some(FollowFigures {
            reach_rate: 0.9,
            collision_rate_before_reach: 0.01,
        }),
        survival: Some(survival(0.8)),
        validation: (None, None),
    };
    let poor = Row {
        seed: Some(8),
        avoid: avoid(0.12, 0.4),
        follow: Some(FollowFigures {
            reach_rate: 0.5,
            collision_rate_before_reach: 0.2,
        }),
        survival: Some(survival(0.4)),
        validation: (None, None),
    };
    let base = Row {
        avoid: avoid(0.0, 0.7),
        follow: Some(FollowFigures {
            reach_rate: 0.7,
            collision_rate_before_reach: 0.0,
        }),
        survival: Some(survival(0.75)),
        ..Row::default()
    };
    let svg = study_figure(&[good, poor], &base, &Row::default()).svg();
    for title in [
        "Avoiding Obstacle: collisions (1 of 2 seeds at the bar)",
        "Following Light: lamp reached (1 of 2 seeds at the bar)",
        "Survival: 60.0 % of all runs lived 4690 steps",
    ] {
        assert!(svg.contains(title), "{title}: {svg}");
    }
    assert_eq!(svg.matches(">OK</text>").count(), 2, "the good seed, once a module");
    for seed in [">7</text>", ">8</text>"] {
        assert_eq!(svg.matches(seed).count(), 3, "{seed} labels a column in each panel");
    }
    // Following Light is the second panel: 270 px a panel, the plot 46 px
    // below its top and 160 px high, 0-100 % from the bottom up.
    let y = |pct: f64| 270.0 + 46.0 + 160.0 - pct / 100.0 * 160.0;
    let blue = "#1f5ab4";
    let good_dot = format!(r#"cy="{:.1}" r="4.5" fill="{blue}""#, y(90.0));
    let poor_dot = format!(r#"cy="{:.1}" r="4.5" fill="none" stroke="{blue}""#, y(50.0));
    assert!(svg.contains(&good_dot), "a filled dot at 90 %: {svg}");
    assert!(
        svg.contains(&poor_dot),
        "a hollow dot at 50 %, for its collisions: {svg}"
    );
    // The slow seed's three Avoiding Obstacle dots are hollow, the fast
    // one's filled.
    let hollow = svg.matches(r#"r="4.0" fill="none""#).count();
    let filled = svg.matches(r##"r="4.0" fill="#"##).count();
    assert_eq!((hollow, filled), (3, 3), "{svg}");
}
