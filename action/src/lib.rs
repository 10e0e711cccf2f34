//! Pattie Maes's activation network ("How to do the right thing", 1989), the
//! action-selection mechanism the paper combines its behaviour modules with.
//!
//! A network is data ([`NetworkSpec`], read from TOML): propositions, goals,
//! protected goals and nodes with condition (`pre`), add and delete lists.
//! [`Network::new`] checks every name and derives the links (paper Tables 1
//! and 2):
//! - **predecessor** A→B via X: X ∈ pre(A) and X ∈ add(B) (carries energy
//!   while X is false and A is not executable);
//! - **successor** A→B via X: X ∈ add(A) and X ∈ pre(B) (while X is false and
//!   A is executable);
//! - **conflictor** A→B via X: X ∈ pre(A) and X ∈ del(B) (while X is true; it
//!   takes activation away from B).
//!
//! [`Network::step`] runs Maes's cycle (spec 2.2 and 5.14) until a node is
//! selected or the cycle cap is reached, and returns a [`StepRecord`] with
//! every node's activation, what each link carried, the threshold and the
//! selected node.
//!
//! Choices where Maes's text leaves room, each written down here:
//! - All spreading uses the previous cycle's activations (synchronous).
//! - A term whose list is empty contributes 0; nothing divides by zero
//!   (γ > 0 is checked when the network is built, since φ/γ and δ/γ are
//!   factors of the spreading rules).
//! - Activation is clamped at 0 before normalisation (the conflictor and
//!   protected-goal terms could otherwise make it negative).
//! - Normalisation rescales so the mean is exactly π; when every activation
//!   is 0 there is nothing to rescale and they stay 0.
//! - Ties go to the node listed first.
//! - A goal's input is weighted by its value g ∈ [0, 1] (spec 2.2, continuous
//!   goals), a protected goal's by its value likewise.
//! - A proposition is true when its value is at least 0.5. With
//!   `continuous_propositions` the state input is weighted by the value;
//!   otherwise a true proposition counts 1.

use std::collections::BTreeMap;
use std::fmt;

use serde::{Deserialize, Serialize};
use thiserror::Error;

/// The paper's network (Tables 3 and 4) as shipped in `networks/paper.toml`.
pub const PAPER_NETWORK: &str = include_str!("../networks/paper.toml");

/// The global parameters (spec 5.14; Maes 1989's example values).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Params {
    /// π: the mean activation after normalisation.
    pub pi: f64,
    /// θ: the initial selection threshold.
    pub theta: f64,
    /// φ: energy from a true proposition.
    pub phi: f64,
    /// γ: energy from a goal.
    pub gamma: f64,
    /// δ: energy taken by a protected goal.
    pub delta: f64,
    /// θ is multiplied by this when no node could be selected.
    pub theta_decay: f64,
    /// Cycles per robot step at most.
    pub max_cycles: u32,
    /// Rescale to mean π after each cycle (Maes); `false` keeps raw sums.
    pub normalise: bool,
    /// Weight the state input by the proposition's value in [0, 1].
    pub continuous_propositions: bool,
}

impl Default for Params {
    fn default() -> Self {
        Params {
            pi: 20.0,
            theta: 45.0,
            phi: 20.0,
            gamma: 70.0,
            delta: 50.0,
            theta_decay: 0.9,
            max_cycles: 50,
            normalise: true,
            continuous_propositions: false,
        }
    }
}

/// One node (competence module) as written in a network file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NodeSpec {
    /// Its name, unique in the network.
    pub name: String,
    /// Condition list: propositions that must all hold for it to be executable.
    #[serde(default)]
    pub pre: Vec<String>,
    /// Add list: propositions or goals it makes true.
    #[serde(default)]
    pub add: Vec<String>,
    /// Delete list: propositions or protected goals it makes false.
    #[serde(default)]
    pub del: Vec<String>,
}

/// A network as written in a file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NetworkSpec {
    /// Global parameters.
    #[serde(default)]
    pub params: Params,
    /// The state propositions, in the order the environment supplies them.
    pub propositions: Vec<String>,
    /// Goals (may appear in add lists).
    #[serde(default)]
    pub goals: Vec<String>,
    /// Protected goals (may appear in delete lists).
    #[serde(default)]
    pub protected_goals: Vec<String>,
    /// The nodes.
    #[serde(rename = "node")]
    pub nodes: Vec<NodeSpec>,
}

/// What is wrong with a network file.
#[derive(Debug, Error, PartialEq)]
pub enum NetworkError {
    /// Not valid TOML or not the expected shape.
    #[error("network file: {0}")]
    Parse(String),
    /// A name used twice.
    #[error("network: the name '{0}' is declared twice (propositions, goals, protected goals and nodes share one namespace)")]
    Duplicate(String),
    /// A list names something that is not declared, or of the wrong kind.
    #[error("network: node '{node}', {list} list: '{item}' {why}")]
    BadItem {
        /// The node at fault.
        node: String,
        /// `pre`, `add` or `del`.
        list: &'static str,
        /// The name at fault.
        item: String,
        /// What is wrong with it.
        why: &'static str,
    },
    /// A parameter out of range.
    #[error("network: parameter {0}")]
    Param(String),
    /// No nodes.
    #[error("network: it has no nodes")]
    Empty,
}

/// The kind of a derived link.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LinkKind {
    /// A→B: A needs X, B adds X (backward spreading).
    Predecessor,
    /// A→B: A adds X, B needs X (forward spreading).
    Successor,
    /// A→B: A needs X, B deletes X (inhibition).
    Conflictor,
}

impl fmt::Display for LinkKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            LinkKind::Predecessor => "predecessor",
            LinkKind::Successor => "successor",
            LinkKind::Conflictor => "conflictor",
        })
    }
}

/// A link derived from the lists.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Link {
    /// Its kind.
    pub kind: LinkKind,
    /// Source node index.
    pub from: usize,
    /// Target node index.
    pub to: usize,
    /// The propositions it runs through.
    pub via: Vec<usize>,
}

/// The environment's view at one robot step.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Situation {
    /// One value in [0, 1] per proposition (0 or 1 for binary ones).
    pub propositions: Vec<f64>,
    /// One value in [0, 1] per goal.
    pub goals: Vec<f64>,
    /// One value in [0, 1] per protected goal.
    pub protected: Vec<f64>,
}

/// What happened at one robot step.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct StepRecord {
    /// Cycles run (1 when a node was selected at once).
    pub cycles: u32,
    /// The threshold in the cycle that ended the step.
    pub theta: f64,
    /// The node selected, if any.
    pub selected: Option<usize>,
    /// Each node's activation after the last cycle (before the selected
    /// node's reset).
    pub activation: Vec<f64>,
    /// Which nodes were executable.
    pub executable: Vec<bool>,
    /// What each link (in [`Network::links`] order) carried in the last cycle.
    pub link_flow: Vec<f64>,
    /// Energy each node got from true propositions in the last cycle.
    pub from_state: Vec<f64>,
    /// Energy each node got from goals in the last cycle.
    pub from_goals: Vec<f64>,
    /// Energy each node lost to protected goals in the last cycle.
    pub to_protected: Vec<f64>,
}

struct Node {
    name: String,
    pre: Vec<usize>,
    add_props: Vec<usize>,
    add_goals: Vec<usize>,
    del_props: Vec<usize>,
    del_protected: Vec<usize>,
}

impl Node {
    fn n_add(&self) -> usize {
        self.add_props.len() + self.add_goals.len()
    }
    fn n_del(&self) -> usize {
        self.del_props.len() + self.del_protected.len()
    }
}

/// A checked network with its links and its running state (activations and
/// threshold).
pub struct Network {
    params: Params,
    propositions: Vec<String>,
    goals: Vec<String>,
    protected_goals: Vec<String>,
    nodes: Vec<Node>,
    links: Vec<Link>,
    // #M(j), #A(j), #U(j) for propositions; #A(g) for goals; #U(r) for
    // protected goals.
    m_prop: Vec<usize>,
    a_prop: Vec<usize>,
    u_prop: Vec<usize>,
    a_goal: Vec<usize>,
    u_protected: Vec<usize>,
    alpha: Vec<f64>,
    theta: f64,
}

impl NetworkSpec {
    /// Parses a network file's text.
    pub fn from_toml(text: &str) -> Result<Self, NetworkError> {
        toml::from_str(text).map_err(|e| NetworkError::Parse(e.to_string()))
    }
}

fn inv(n: usize) -> f64 {
    if n == 0 {
        0.0
    } else {
        1.0 / n as f64
    }
}

impl Network {
    /// Parses and checks a network file's text.
    pub fn from_toml(text: &str) -> Result<Self, NetworkError> {
        Network::new(NetworkSpec::from_toml(text)?)
    }

    /// The paper's network.
    pub fn paper() -> Self {
        Network::from_toml(PAPER_NETWORK).expect("the shipped network is valid")
    }

    /// Checks a spec and derives its links.
    pub fn new(spec: NetworkSpec) -> Result<Self, NetworkError> {
        let p = &spec.params;
        for (name, v, ok) in [
            ("pi", p.pi, p.pi >= 0.0),
            ("theta", p.theta, p.theta >= 0.0),
            ("phi", p.phi, p.phi >= 0.0),
            ("gamma", p.gamma, p.gamma > 0.0),
            ("delta", p.delta, p.delta >= 0.0),
            ("theta_decay", p.theta_decay, p.theta_decay > 0.0 && p.theta_decay < 1.0),
        ] {
            if !v.is_finite() || !ok {
                let need = match name {
                    "gamma" => "> 0 (forward and conflictor spreading use phi/gamma and delta/gamma)",
                    "theta_decay" => "in (0, 1)",
                    _ => ">= 0",
                };
                return Err(NetworkError::Param(format!("{name} = {v}: must be finite and {need}")));
            }
        }
        if p.max_cycles == 0 {
            return Err(NetworkError::Param("max_cycles = 0: must be at least 1".into()));
        }
        if spec.nodes.is_empty() {
            return Err(NetworkError::Empty);
        }
        #[derive(Clone, Copy)]
        enum Kind {
            Prop(usize),
            Goal(usize),
            Protected(usize),
            Node,
        }
        let mut names: BTreeMap<&str, Kind> = BTreeMap::new();
        let declared = (spec
            .propositions
            .iter()
            .enumerate()
            .map(|(i, s)| (Kind::Prop(i), s.as_str())))
        .chain(spec.goals.iter().enumerate().map(|(i, s)| (Kind::Goal(i), s.as_str())))
        .chain(
            spec.protected_goals
                .iter()
                .enumerate()
                .map(|(i, s)| (Kind::Protected(i), s.as_str())),
        )
        .chain(spec.nodes.iter().map(|n| (Kind::Node, n.name.as_str())));
        for (kind, name) in declared {
            if names.insert(name, kind).is_some() {
                return Err(NetworkError::Duplicate(name.to_string()));
            }
        }
        let bad = |node: &NodeSpec, list: &'static str, item: &str, why: &'static str| NetworkError::BadItem {
            node: node.name.clone(),
            list,
            item: item.to_string(),
            why,
        };
        let mut nodes = Vec::new();
        for ns in &spec.nodes {
            let mut node = Node {
                name: ns.name.clone(),
                pre: vec![],
                add_props: vec![],
                add_goals: vec![],
                del_props: vec![],
                del_protected: vec![],
            };
            let mut seen = std::collections::BTreeSet::new();
            for item in &ns.pre {
                if !seen.insert(("pre", item)) {
                    return Err(bad(ns, "pre", item, "is listed twice"));
                }
                match names.get(item.as_str()) {
                    Some(Kind::Prop(j)) => node.pre.push(*j),
                    None => return Err(bad(ns, "pre", item, "is not a declared proposition")),
                    Some(_) => return Err(bad(ns, "pre", item, "is not a proposition (a condition must be one)")),
                }
            }
            for item in &ns.add {
                if !seen.insert(("add", item)) {
                    return Err(bad(ns, "add", item, "is listed twice"));
                }
                match names.get(item.as_str()) {
                    Some(Kind::Prop(j)) => node.add_props.push(*j),
                    Some(Kind::Goal(g)) => node.add_goals.push(*g),
                    None => return Err(bad(ns, "add", item, "is not a declared proposition or goal")),
                    Some(_) => return Err(bad(ns, "add", item, "is not a proposition or goal")),
                }
            }
            for item in &ns.del {
                if !seen.insert(("del", item)) {
                    return Err(bad(ns, "del", item, "is listed twice"));
                }
                match names.get(item.as_str()) {
                    Some(Kind::Prop(j)) => node.del_props.push(*j),
                    Some(Kind::Protected(r)) => node.del_protected.push(*r),
                    None => return Err(bad(ns, "del", item, "is not a declared proposition or protected goal")),
                    Some(_) => return Err(bad(ns, "del", item, "is not a proposition or protected goal")),
                }
            }
            nodes.push(node);
        }
        let np = spec.propositions.len();
        let mut m_prop = vec![0; np];
        let mut a_prop = vec![0; np];
        let mut u_prop = vec![0; np];
        let mut a_goal = vec![0; spec.goals.len()];
        let mut u_protected = vec![0; spec.protected_goals.len()];
        for n in &nodes {
            n.pre.iter().for_each(|&j| m_prop[j] += 1);
            n.add_props.iter().for_each(|&j| a_prop[j] += 1);
            n.del_props.iter().for_each(|&j| u_prop[j] += 1);
            n.add_goals.iter().for_each(|&g| a_goal[g] += 1);
            n.del_protected.iter().for_each(|&r| u_protected[r] += 1);
        }
        let mut links = Vec::new();
        for kind in [LinkKind::Predecessor, LinkKind::Successor, LinkKind::Conflictor] {
            for (a, na) in nodes.iter().enumerate() {
                for (b, nb) in nodes.iter().enumerate() {
                    if a == b {
                        continue;
                    }
                    let (xs, ys) = match kind {
                        LinkKind::Predecessor => (&na.pre, &nb.add_props),
                        LinkKind::Successor => (&na.add_props, &nb.pre),
                        LinkKind::Conflictor => (&na.pre, &nb.del_props),
                    };
                    let via: Vec<usize> = xs.iter().copied().filter(|j| ys.contains(j)).collect();
                    if !via.is_empty() {
                        links.push(Link {
                            kind,
                            from: a,
                            to: b,
                            via,
                        });
                    }
                }
            }
        }
        let n = nodes.len();
        Ok(Network {
            theta: spec.params.theta,
            params: spec.params,
            propositions: spec.propositions,
            goals: spec.goals,
            protected_goals: spec.protected_goals,
            nodes,
            links,
            m_prop,
            a_prop,
            u_prop,
            a_goal,
            u_protected,
            alpha: vec![0.0; n],
        })
    }

    /// The parameters.
    pub fn params(&self) -> &Params {
        &self.params
    }
    /// Node names, in file order.
    pub fn node_names(&self) -> Vec<&str> {
        self.nodes.iter().map(|n| n.name.as_str()).collect()
    }
    /// Proposition names, in file order.
    pub fn proposition_names(&self) -> &[String] {
        &self.propositions
    }
    /// Goal names, in file order.
    pub fn goal_names(&self) -> &[String] {
        &self.goals
    }
    /// Protected-goal names, in file order.
    pub fn protected_goal_names(&self) -> &[String] {
        &self.protected_goals
    }
    /// The index of a node by name.
    pub fn node_index(&self, name: &str) -> Option<usize> {
        self.nodes.iter().position(|n| n.name == name)
    }
    /// The derived links: predecessors, then successors, then conflictors,
    /// each ordered by (from, to).
    pub fn links(&self) -> &[Link] {
        &self.links
    }
    /// Current activations.
    pub fn activation(&self) -> &[f64] {
        &self.alpha
    }
    /// Current threshold.
    pub fn theta(&self) -> f64 {
        self.theta
    }
    /// Sets every activation (for experiments and tests).
    pub fn set_activation(&mut self, alpha: &[f64]) {
        assert_eq!(alpha.len(), self.nodes.len(), "one activation per node");
        self.alpha = alpha.to_vec();
    }
    /// Back to the initial state: activations 0, threshold θ.
    pub fn reset(&mut self) {
        self.alpha.iter_mut().for_each(|a| *a = 0.0);
        self.theta = self.params.theta;
    }

    /// Whether each node is executable in this situation.
    pub fn executable(&self, s: &Situation) -> Vec<bool> {
        self.nodes
            .iter()
            .map(|n| n.pre.iter().all(|&j| s.propositions[j] >= 0.5))
            .collect()
    }

    fn check(&self, s: &Situation) {
        assert_eq!(
            s.propositions.len(),
            self.propositions.len(),
            "one value per proposition"
        );
        assert_eq!(s.goals.len(), self.goals.len(), "one value per goal");
        assert_eq!(
            s.protected.len(),
            self.protected_goals.len(),
            "one value per protected goal"
        );
    }

    /// One Maes cycle from the current activations: external input,
    /// spreading, clamping, normalisation. Does not select.
    pub fn cycle(&mut self, s: &Situation) -> StepRecord {
        self.check(s);
        let p = &self.params;
        let n = self.nodes.len();
        let truth: Vec<bool> = s.propositions.iter().map(|&v| v >= 0.5).collect();
        let exec = self.executable(s);
        let prev = self.alpha.clone();
        let mut from_state = vec![0.0; n];
        let mut from_goals = vec![0.0; n];
        let mut to_protected = vec![0.0; n];
        for (x, node) in self.nodes.iter().enumerate() {
            for &j in &node.pre {
                if truth[j] {
                    let w = if p.continuous_propositions {
                        s.propositions[j]
                    } else {
                        1.0
                    };
                    from_state[x] += p.phi * w * inv(self.m_prop[j]) * inv(node.pre.len());
                }
            }
            for &g in &node.add_goals {
                let v = s.goals[g];
                if v > 0.0 {
                    from_goals[x] += p.gamma * v * inv(self.a_goal[g]) * inv(node.n_add());
                }
            }
            for &r in &node.del_protected {
                let v = s.protected[r];
                if v > 0.0 {
                    to_protected[x] += p.delta * v * inv(self.u_protected[r]) * inv(node.n_del());
                }
            }
        }
        let mut next: Vec<f64> = (0..n)
            .map(|x| prev[x] + from_state[x] + from_goals[x] - to_protected[x])
            .collect();
        let mut link_flow = vec![0.0; self.links.len()];
        for (k, link) in self.links.iter().enumerate() {
            let (a, b) = (link.from, link.to);
            let (na, nb) = (&self.nodes[a], &self.nodes[b]);
            let flow = match link.kind {
                LinkKind::Predecessor if !exec[a] => link
                    .via
                    .iter()
                    .filter(|&&j| !truth[j])
                    .map(|&j| prev[a] * inv(self.a_prop[j]) * inv(nb.n_add()))
                    .sum(),
                LinkKind::Successor if exec[a] => link
                    .via
                    .iter()
                    .filter(|&&j| !truth[j])
                    .map(|&j| prev[a] * (p.phi / p.gamma) * inv(self.m_prop[j]) * inv(nb.pre.len()))
                    .sum(),
                LinkKind::Conflictor => {
                    // The weaker of two mutual conflictors does not inhibit.
                    let mutual = nb.pre.iter().any(|&i| truth[i] && na.del_props.contains(&i));
                    if prev[a] < prev[b] && mutual {
                        0.0
                    } else {
                        let t: f64 = link
                            .via
                            .iter()
                            .filter(|&&j| truth[j])
                            .map(|&j| prev[a] * (p.delta / p.gamma) * inv(self.u_prop[j]) * inv(nb.n_del()))
                            .sum();
                        t.min(prev[b])
                    }
                }
                _ => 0.0,
            };
            link_flow[k] = flow;
            if link.kind == LinkKind::Conflictor {
                next[b] -= flow;
            } else {
                next[b] += flow;
            }
        }
        for a in next.iter_mut() {
            if *a < 0.0 || !a.is_finite() {
                *a = 0.0;
            }
        }
        if p.normalise {
            let sum: f64 = next.iter().sum();
            if sum > 0.0 {
                let k = n as f64 * p.pi / sum;
                next.iter_mut().for_each(|a| *a *= k);
            }
        }
        self.alpha = next;
        StepRecord {
            cycles: 1,
            theta: self.theta,
            selected: None,
            activation: self.alpha.clone(),
            executable: exec,
            link_flow,
            from_state,
            from_goals,
            to_protected,
        }
    }

    /// One robot step: cycles until an executable node at or above the
    /// threshold is found (lowering θ after each cycle without one), at most
    /// `max_cycles`. The selected node's activation is reset to 0 and θ to
    /// its initial value.
    pub fn step(&mut self, s: &Situation) -> StepRecord {
        let mut cycles = 0;
        loop {
            cycles += 1;
            let mut rec = self.cycle(s);
            rec.cycles = cycles;
            let mut best: Option<usize> = None;
            for x in 0..self.nodes.len() {
                if rec.executable[x]
                    && self.alpha[x] >= self.theta
                    && best.map_or(true, |b| self.alpha[x] > self.alpha[b])
                {
                    best = Some(x);
                }
            }
            if let Some(x) = best {
                rec.selected = Some(x);
                self.alpha[x] = 0.0;
                self.theta = self.params.theta;
                return rec;
            }
            self.theta *= self.params.theta_decay;
            if cycles >= self.params.max_cycles {
                return rec;
            }
        }
    }
}

#[cfg(test)]
mod tests;
