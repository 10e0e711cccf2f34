use super::*;

const RB: usize = 0;
const FL: usize = 1;
const AO: usize = 2;
const GS: usize = 3;

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() < 1e-9 * (1.0 + a.abs().max(b.abs()))
}

fn assert_all_close(got: &[f64], want: &[f64]) {
    assert_eq!(got.len(), want.len());
    for (i, (g, w)) in got.iter().zip(want).enumerate() {
        assert!(close(*g, *w), "index {i}: got {g}, want {w} (all: {got:?} vs {want:?})");
    }
}

fn links_of(net: &Network, kind: LinkKind) -> Vec<(String, String)> {
    let names = net.node_names();
    net.links()
        .iter()
        .filter(|l| l.kind == kind)
        .map(|l| (names[l.from].to_string(), names[l.to].to_string()))
        .collect()
}

fn pairs(v: &[(&str, &str)]) -> Vec<(String, String)> {
    let mut v: Vec<(String, String)> = v.iter().map(|(a, b)| (a.to_string(), b.to_string())).collect();
    v.sort();
    v
}

#[test]
fn the_paper_network_derives_table_5_link_by_link() {
    let net = Network::paper();
    assert_eq!(
        net.node_names(),
        [
            "recharging_battery",
            "following_light",
            "avoiding_obstacle",
            "going_straight"
        ]
    );
    let mut pred = links_of(&net, LinkKind::Predecessor);
    pred.sort();
    let mut succ = links_of(&net, LinkKind::Successor);
    succ.sort();
    // Table 5, predecessor links: RB->FL, RB->GS, FL->GS, GS->AO, AO->GS.
    assert_eq!(
        pred,
        pairs(&[
            ("recharging_battery", "following_light"),
            ("recharging_battery", "going_straight"),
            ("following_light", "going_straight"),
            ("going_straight", "avoiding_obstacle"),
            ("avoiding_obstacle", "going_straight"),
        ])
    );
    // Table 5, successor links: FL->RB, GS->FL, GS->RB, GS->AO, AO->GS.
    assert_eq!(
        succ,
        pairs(&[
            ("following_light", "recharging_battery"),
            ("going_straight", "following_light"),
            ("going_straight", "recharging_battery"),
            ("going_straight", "avoiding_obstacle"),
            ("avoiding_obstacle", "going_straight"),
        ])
    );
    assert!(
        links_of(&net, LinkKind::Conflictor).is_empty(),
        "no delete lists, no conflictors"
    );
    // And each runs through the proposition the tables imply.
    let props = net.proposition_names();
    let via = |kind, a, b| -> Vec<&str> {
        let l = net
            .links()
            .iter()
            .find(|l| l.kind == kind && l.from == a && l.to == b)
            .unwrap();
        l.via.iter().map(|&j| props[j].as_str()).collect()
    };
    assert_eq!(via(LinkKind::Predecessor, RB, FL), ["in_recharge_area"]);
    assert_eq!(via(LinkKind::Predecessor, FL, GS), ["near_recharge_area"]);
    assert_eq!(via(LinkKind::Predecessor, GS, AO), ["nothing_around"]);
    assert_eq!(via(LinkKind::Predecessor, AO, GS), ["obstacles_close"]);
    assert_eq!(via(LinkKind::Successor, GS, FL), ["near_recharge_area"]);
    assert_eq!(via(LinkKind::Successor, GS, AO), ["obstacles_close"]);
    assert_eq!(via(LinkKind::Successor, AO, GS), ["nothing_around"]);
}

// Propositions: in_recharge_area, obstacles_close, near_recharge_area,
// light_low, nothing_around. Goals: full_battery, not_zero_battery.
fn situation(props: [f64; 5], goals: [f64; 2]) -> Situation {
    Situation {
        propositions: props.to_vec(),
        goals: goals.to_vec(),
        protected: vec![],
    }
}

#[test]
fn first_cycle_of_the_paper_network_matches_hand_computation() {
    let mut net = Network::paper();
    // Dark, near the area, nothing around; battery three quarters full.
    let s = situation([0.0, 0.0, 1.0, 1.0, 1.0], [0.25, 0.0]);
    let rec = net.cycle(&s);
    // State: FL gets phi/#M/#c = 20/1/2 for each of LL and NRA; GS gets 20.
    assert_all_close(&rec.from_state, &[0.0, 20.0, 0.0, 20.0]);
    // Goal: RB gets gamma*g/#A(FB)/#a_RB = 70*0.25/1/2; NZ is 0.
    assert_all_close(&rec.from_goals, &[8.75, 0.0, 0.0, 0.0]);
    assert!(rec.link_flow.iter().all(|&f| f == 0.0), "nothing to spread from zero");
    // Sum 48.75, rescaled to 4*pi = 80.
    let k = 80.0 / 48.75;
    assert_all_close(&rec.activation, &[8.75 * k, 20.0 * k, 0.0, 20.0 * k]);
    assert_eq!(rec.executable, [false, true, false, true]);
}

#[test]
fn second_cycle_spreads_along_the_links_as_maes_equations_say() {
    let mut net = Network::paper();
    let s = situation([0.0, 0.0, 1.0, 1.0, 1.0], [0.25, 0.0]);
    let (rb, fl, ao, gs) = (10.0, 30.0, 4.0, 36.0);
    net.set_activation(&[rb, fl, ao, gs]);
    let rec = net.cycle(&s);
    let ratio = 20.0 / 70.0;
    // Links that carry (the others are blocked: source executable for a
    // predecessor link, not executable for a successor, or X true):
    // RB (not executable) -> FL backward via IRA (false): rb / #A(IRA)=2 / #a_FL=1.
    // RB -> GS backward via IRA: rb / 2 / #a_GS=3.
    // AO (not executable) -> GS backward via OC (false): ao / 1 / 3.
    // FL (executable) -> RB forward via IRA: fl * phi/gamma / #M(IRA)=1 / #c_RB=1.
    // GS (executable) -> RB forward via IRA, -> AO forward via OC; GS -> FL
    // via NRA carries nothing since NRA is true.
    let mut want_in = [0.0; 4];
    want_in[FL] += rb / 2.0;
    want_in[GS] += rb / 6.0;
    want_in[GS] += ao / 3.0;
    want_in[RB] += fl * ratio;
    want_in[RB] += gs * ratio;
    want_in[AO] += gs * ratio;
    let raw = [
        rb + 8.75 + want_in[RB],
        fl + 20.0 + want_in[FL],
        ao + want_in[AO],
        gs + 20.0 + want_in[GS],
    ];
    let k = 80.0 / raw.iter().sum::<f64>();
    let want: Vec<f64> = raw.iter().map(|a| a * k).collect();
    assert_all_close(&rec.activation, &want);
    // The recorded flows name the same numbers.
    let flow = |kind, a, b| {
        let i = net
            .links()
            .iter()
            .position(|l| l.kind == kind && l.from == a && l.to == b)
            .unwrap();
        rec.link_flow[i]
    };
    assert!(close(flow(LinkKind::Predecessor, RB, FL), rb / 2.0));
    assert!(close(flow(LinkKind::Predecessor, RB, GS), rb / 6.0));
    assert!(close(flow(LinkKind::Predecessor, AO, GS), ao / 3.0));
    assert_eq!(flow(LinkKind::Predecessor, FL, GS), 0.0, "FL is executable");
    assert_eq!(flow(LinkKind::Predecessor, GS, AO), 0.0, "GS is executable");
    assert!(close(flow(LinkKind::Successor, FL, RB), fl * ratio));
    assert!(close(flow(LinkKind::Successor, GS, RB), gs * ratio));
    assert!(close(flow(LinkKind::Successor, GS, AO), gs * ratio));
    assert_eq!(flow(LinkKind::Successor, GS, FL), 0.0, "NRA is already true");
    assert_eq!(flow(LinkKind::Successor, AO, GS), 0.0, "AO is not executable");
}

#[test]
fn the_mean_activation_is_pi_after_every_cycle() {
    let mut net = Network::paper();
    let s = situation([0.0, 1.0, 1.0, 0.0, 0.0], [0.6, 1.0]);
    for _ in 0..20 {
        let rec = net.step(&s);
        let mean_before_reset = rec.activation.iter().sum::<f64>() / 4.0;
        assert!(close(mean_before_reset, 20.0), "mean {mean_before_reset}");
    }
}

#[test]
fn the_threshold_drops_ten_percent_per_empty_cycle_and_resets_after_a_selection() {
    let mut net = Network::paper();
    let theta0 = net.theta();
    // FL and GS are executable; the goal's energy goes to RB first, so the
    // first cycle leaves both below theta (80 * 20/75 each).
    let s = situation([0.0, 0.0, 1.0, 1.0, 1.0], [1.0, 0.0]);
    let first = Network::paper().cycle(&s);
    assert!(
        first.activation[FL] < theta0 && first.activation[GS] < theta0,
        "{first:?}"
    );
    let rec = net.step(&s);
    let sel = rec.selected.expect("selected within 50 cycles");
    assert!(sel == FL || sel == GS, "{rec:?}");
    assert!(rec.cycles > 1, "{rec:?}");
    let want_theta = theta0 * 0.9f64.powi(rec.cycles as i32 - 1);
    assert!(close(rec.theta, want_theta), "{} vs {want_theta}", rec.theta);
    assert!(rec.activation[sel] >= rec.theta);
    assert_eq!(net.activation()[sel], 0.0, "the executed node's activation resets");
    assert_eq!(net.theta(), theta0, "theta resets after a selection");
}

#[test]
fn with_nothing_executable_no_node_is_selected_and_nothing_breaks() {
    let mut net = Network::paper();
    let theta0 = net.theta();
    // Exactly 700 on the IR: neither obstacles_close nor nothing_around.
    let s = situation([0.0, 0.0, 0.0, 0.0, 0.0], [1.0, 1.0]);
    let rec = net.step(&s);
    assert_eq!(rec.selected, None);
    assert_eq!(rec.cycles, 50);
    assert!(rec.activation.iter().all(|a| a.is_finite()));
    assert!(net.theta() < theta0 * 0.9f64.powi(49) + 1e-9);
}

fn two_conflicting() -> Network {
    Network::from_toml(
        r#"
        propositions = ["p", "q"]
        [params]
        normalise = false
        [[node]]
        name = "a"
        pre = ["p"]
        del = ["q"]
        [[node]]
        name = "b"
        pre = ["q"]
        del = ["p"]
        "#,
    )
    .unwrap()
}

#[test]
fn conflictor_links_inhibit_and_the_weaker_of_two_mutual_conflictors_does_not() {
    let mut net = two_conflicting();
    let kinds: Vec<_> = net.links().iter().map(|l| (l.kind, l.from, l.to)).collect();
    assert_eq!(kinds, [(LinkKind::Conflictor, 0, 1), (LinkKind::Conflictor, 1, 0)]);
    net.set_activation(&[30.0, 10.0]);
    let rec = net.cycle(&Situation {
        propositions: vec![1.0, 1.0],
        goals: vec![],
        protected: vec![],
    });
    // a -> b: min(alpha_b, alpha_a * delta/gamma / #U(p) / #d_b) = min(10, 21.43) = 10.
    assert!(close(rec.link_flow[0], 10.0));
    // b -> a: b is weaker and they conflict both ways: nothing.
    assert_eq!(rec.link_flow[1], 0.0);
    // State input phi / #M / #c = 20 each; no normalisation in this network.
    assert_all_close(&rec.activation, &[30.0 + 20.0, 10.0 + 20.0 - 10.0]);

    // One-sided conflict: b deletes p but a does not delete q.
    let mut net = Network::from_toml(
        r#"
        propositions = ["p", "q"]
        [params]
        normalise = false
        [[node]]
        name = "a"
        pre = ["p"]
        [[node]]
        name = "b"
        pre = ["q"]
        del = ["p", "q"]
        "#,
    )
    .unwrap();
    net.set_activation(&[7.0, 30.0]);
    let rec = net.cycle(&Situation {
        propositions: vec![1.0, 1.0],
        goals: vec![],
        protected: vec![],
    });
    // a -> b via p: a is weaker but not mutual, so it inhibits:
    // 7 * 50/70 / #U(p)=1 / #d_b=2 = 2.5.
    assert!(close(rec.link_flow[0], 2.5), "{:?}", rec.link_flow);
    // b's own delete of q does not link b to itself.
    assert_eq!(net.links().len(), 1);
}

#[test]
fn protected_goals_take_activation_from_nodes_that_would_undo_them() {
    let mut net = Network::from_toml(
        r#"
        propositions = ["p"]
        goals = ["g"]
        protected_goals = ["r"]
        [params]
        normalise = false
        [[node]]
        name = "keeper"
        pre = ["p"]
        add = ["g"]
        [[node]]
        name = "spoiler"
        pre = ["p"]
        del = ["r"]
        "#,
    )
    .unwrap();
    net.set_activation(&[5.0, 40.0]);
    let rec = net.cycle(&Situation {
        propositions: vec![1.0],
        goals: vec![0.5],
        protected: vec![1.0],
    });
    // State: phi / #M(p)=2 / #c=1 = 10 each. Goal to keeper: 70*0.5/1/1 = 35.
    // Protected to spoiler: delta * 1 / #U(r)=1 / #d=1 = 50, then clamped at 0.
    assert_all_close(&rec.from_state, &[10.0, 10.0]);
    assert_all_close(&rec.from_goals, &[35.0, 0.0]);
    assert_all_close(&rec.to_protected, &[0.0, 50.0]);
    assert_all_close(&rec.activation, &[50.0, 0.0]);
}

#[test]
fn empty_lists_never_divide_by_zero() {
    let mut net = Network::from_toml(
        r#"
        propositions = ["p"]
        goals = ["g"]
        [[node]]
        name = "always"
        [[node]]
        name = "other"
        add = ["p", "g"]
        "#,
    )
    .unwrap();
    for _ in 0..5 {
        let rec = net.step(&Situation {
            propositions: vec![0.0],
            goals: vec![1.0],
            protected: vec![],
        });
        assert!(rec.activation.iter().all(|a| a.is_finite()), "{rec:?}");
        assert!(rec.selected.is_some(), "both are executable with empty conditions");
    }
}

#[test]
fn continuous_propositions_weight_the_state_input() {
    let text = PAPER_NETWORK.replace("delta = 50.0", "delta = 50.0\ncontinuous_propositions = true");
    let mut net = Network::from_toml(&text).unwrap();
    let rec = net.cycle(&situation([0.0, 0.0, 0.75, 1.0, 0.5], [0.0, 0.0]));
    assert_all_close(&rec.from_state, &[0.0, 10.0 * 0.75 + 10.0, 0.0, 20.0 * 0.5]);
}

#[test]
fn malformed_network_files_name_the_node_and_the_item_at_fault() {
    let err = |t: &str| Network::from_toml(t).err().expect("should fail").to_string();
    let e = err("propositions = [\"p\"]\n[[node]]\nname = \"walker\"\npre = [\"q\"]\n");
    assert!(e.contains("'walker'") && e.contains("pre") && e.contains("'q'"), "{e}");
    let e = err("propositions = [\"p\"]\ngoals = [\"g\"]\n[[node]]\nname = \"n\"\npre = [\"g\"]\n");
    assert!(
        e.contains("'n'") && e.contains("'g'") && e.contains("not a proposition"),
        "{e}"
    );
    let e = err("propositions = [\"p\"]\n[[node]]\nname = \"n\"\nadd = [\"zz\"]\n");
    assert!(e.contains("add") && e.contains("'zz'"), "{e}");
    let e = err("propositions = [\"p\"]\n[[node]]\nname = \"n\"\ndel = [\"g\"]\n");
    assert!(e.contains("del") && e.contains("'g'"), "{e}");
    let e = err("propositions = [\"p\", \"p\"]\n[[node]]\nname = \"n\"\n");
    assert!(e.contains("'p'") && e.contains("twice"), "{e}");
    let e = err("propositions = [\"p\"]\n[[node]]\nname = \"p\"\n");
    assert!(e.contains("'p'") && e.contains("twice"), "{e}");
    let e = err("propositions = [\"p\"]\n[params]\ngamma = 0.0\n[[node]]\nname = \"n\"\n");
    assert!(e.contains("gamma"), "{e}");
    let e = err("propositions = [\"p\"]\n[[node]]\nname = \"n\"\npre = \"p\"\n");
    assert!(e.contains("network file"), "{e}");
    let e = err("propositions = [\"p\"]\nnode = []\n");
    assert!(e.contains("no nodes"), "{e}");
    let e = err("propositions = [\"p\"]\n[[node]]\nname = \"n\"\nprecondition = [\"p\"]\n");
    assert!(e.contains("precondition"), "unknown keys are refused: {e}");
}
