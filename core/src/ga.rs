//! The genetic algorithm (spec 5.9): generational, tournament selection
//! (or epsilon-lexicase selection over a round's trials, or crowded
//! tournaments on fitness and behavioural diversity), elitism, two-point
//! crossover, bit-flip mutation.
//!
//! A genome is a [`Chromosome`]: one segment per cell. Crossover cuts between
//! segments; mutation flips each *used* bit of a segment with probability
//! `mutation` (the NS bit and the direction bits the space can use: E, W, N,
//! S in 2-D, also T, B in 3-D).

use cambrain_brain::chromosome::{DIR_MASK, NS_BIT};
use cambrain_brain::{Chromosome, Dims};
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64Mcg;
use serde::{Deserialize, Serialize};

/// GA parameters.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct GaParams {
    /// Genomes per generation. Default 100.
    pub population: usize,
    /// Tournament size. Default 2.
    pub tournament: usize,
    /// Best genomes copied unchanged into the next generation. Default 2.
    pub elitism: usize,
    /// Probability that a child comes from two-point crossover (else a copy
    /// of one parent). Default 0.8.
    pub crossover: f64,
    /// Probability of flipping each used bit. Default 0.005.
    pub mutation: f64,
    /// Probability that a cell of a random genome is a neuron seed. Default 0.08.
    pub seed_density: f64,
    /// Fraction of a stage's final population carried into the next stage
    /// (the rest are mutated copies of them). Default 0.2.
    pub carry: f64,
    /// Sub-populations evolved side by side (the population is split into
    /// this many equal islands, each bred on its own). Default 1.
    pub islands: usize,
    /// Generations between migrations: every this many, the best `migrants`
    /// of each island replace the last children of the next island (a ring).
    /// Default 10; 0 never migrates.
    pub migration_interval: u32,
    /// Genomes each island sends at a migration. Default 1.
    pub migrants: usize,
    /// Candidates re-evaluated on the validation trials: the best of every
    /// island and the best overall, this many in all at least. Default 5.
    pub validate_top: usize,
    /// How parents are chosen. Default `tournament`. Left out of the
    /// settings when it is the default, so experiments from before it keep
    /// their settings hash (and their checkpoints resume).
    #[serde(skip_serializing_if = "Selection::is_tournament")]
    pub selection: Selection,
}

/// How parents are chosen (`selection` in `[ga]` or `[module.ga]`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Selection {
    /// The fittest of `tournament` genomes drawn at random, by mean fitness.
    #[default]
    Tournament,
    /// Epsilon-lexicase selection over the round's trials (La Cava, Spector
    /// and McPhee 2016; spec/evolution.md, item 6): the trials in a random
    /// order, keeping at each the genomes within epsilon of the best of
    /// those left, epsilon the median absolute deviation of that trial's
    /// scores over the island. Every genome of a round meets the same trials
    /// (common random numbers), so trial `t` is the same case for all. A
    /// genome that does well from a few start poses nobody else manages
    /// stays a parent even when its mean is middling; elites, migrants, the
    /// carried share and validation still go by the mean.
    Lexicase,
    /// Fitness and behavioural diversity as two objectives (Mouret and
    /// Doncieux 2012; spec/evolution.md, item 6). A genome's behaviour is
    /// its vector of trial scores (every genome of a round meets the same
    /// trials, so score `t` is how it did from the same start pose in the
    /// same arena); its diversity is the mean Euclidean distance from that
    /// vector to those of the rest of its island. Parents are chosen by
    /// NSGA-II's crowded tournaments (Deb et al. 2002): of `tournament`
    /// genomes drawn at random, the one on the better non-dominated front of
    /// (mean fitness, diversity), then the one less crowded on it. A genome
    /// that reaches lamps from start poses the others miss stays a parent
    /// though its mean is lower; elites, migrants, the carried share and
    /// validation still go by the mean.
    Diversity,
}

impl Selection {
    /// Whether this is the default, tournament selection.
    pub fn is_tournament(&self) -> bool {
        *self == Selection::Tournament
    }

    /// Whether parents are chosen by the trial scores, so that a training
    /// round must keep every genome's.
    pub fn needs_trials(&self) -> bool {
        matches!(self, Selection::Lexicase | Selection::Diversity)
    }
}

impl Default for GaParams {
    fn default() -> Self {
        Self {
            population: 100,
            tournament: 2,
            elitism: 2,
            crossover: 0.8,
            mutation: 0.005,
            seed_density: 0.08,
            carry: 0.2,
            islands: 1,
            migration_interval: 10,
            migrants: 1,
            validate_top: 5,
            selection: Selection::Tournament,
        }
    }
}

/// A module's own breeding settings (`[module.ga]`), each over the
/// experiment's `[ga]` when given. A module may have a population and
/// islands of its own, unless it starts from the one before
/// (`start_from`): that one takes over its population as it is, so the
/// experiment refuses sizes that differ there.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct GaOverrides {
    /// Genomes in the module's population.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub population: Option<usize>,
    /// Islands the population is split into.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub islands: Option<usize>,
    /// Tournament size.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub tournament: Option<usize>,
    /// Best genomes copied unchanged.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub elitism: Option<usize>,
    /// Probability of two-point crossover.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub crossover: Option<f64>,
    /// Probability of flipping each used bit.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub mutation: Option<f64>,
    /// Neuron-seed probability of a random genome's cell.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub seed_density: Option<f64>,
    /// Fraction carried into the next stage.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub carry: Option<f64>,
    /// Generations between migrations.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub migration_interval: Option<u32>,
    /// Genomes each island sends at a migration.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub migrants: Option<usize>,
    /// Candidates re-evaluated on the validation trials.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub validate_top: Option<usize>,
    /// How parents are chosen.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub selection: Option<Selection>,
}

impl GaOverrides {
    /// `base` with these settings put over it.
    pub fn over(&self, base: &GaParams) -> GaParams {
        GaParams {
            population: self.population.unwrap_or(base.population),
            islands: self.islands.unwrap_or(base.islands),
            tournament: self.tournament.unwrap_or(base.tournament),
            elitism: self.elitism.unwrap_or(base.elitism),
            crossover: self.crossover.unwrap_or(base.crossover),
            mutation: self.mutation.unwrap_or(base.mutation),
            seed_density: self.seed_density.unwrap_or(base.seed_density),
            carry: self.carry.unwrap_or(base.carry),
            migration_interval: self.migration_interval.unwrap_or(base.migration_interval),
            migrants: self.migrants.unwrap_or(base.migrants),
            validate_top: self.validate_top.unwrap_or(base.validate_top),
            selection: self.selection.unwrap_or(base.selection),
        }
    }
}

/// Purposes of the GA's random streams.
#[derive(Clone, Copy, Debug)]
enum Purpose {
    Init = 1,
    Breed = 2,
    Carry = 3,
    Eval = 4,
    Arena = 5,
}

fn mix(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9e37_79b9_7f4a_7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

fn stream_seed(seed: u64, stage: u32, generation: u32, purpose: Purpose, index: u64) -> u64 {
    [stage as u64, generation as u64, purpose as u64, index]
        .iter()
        .fold(mix(seed), |z, &v| mix(z ^ mix(v)))
}

fn rng(seed: u64, stage: u32, generation: u32, purpose: Purpose) -> Pcg64Mcg {
    Pcg64Mcg::seed_from_u64(stream_seed(seed, stage, generation, purpose, 0))
}

/// The evaluation seed of genome `index` of a generation.
pub fn eval_seed(seed: u64, stage: u32, generation: u32, index: usize) -> u64 {
    stream_seed(seed, stage, generation, Purpose::Eval, index as u64)
}

/// The seed of arena `index` of a stage's generated family in `epoch`.
pub fn arena_seed(seed: u64, stage: u32, epoch: u32, index: u32) -> u64 {
    stream_seed(seed, stage, epoch, Purpose::Arena, index as u64)
}

/// The index ranges of the islands of a population of `n`.
pub fn islands(n: usize, params: &GaParams) -> Vec<std::ops::Range<usize>> {
    let k = params.islands.clamp(1, n.max(1));
    (0..k).map(|i| i * n / k..(i + 1) * n / k).collect()
}

/// The genomes to re-evaluate on validation: the best of each island, then
/// the best overall, until there are `validate_top` (each once, best first).
pub fn candidates(fitness: &[f64], params: &GaParams) -> Vec<usize> {
    let rank = ranking(fitness);
    let mut out: Vec<usize> = Vec::new();
    for r in islands(fitness.len(), params) {
        if let Some(&best) = rank.iter().find(|&&i| r.contains(&i)) {
            out.push(best);
        }
    }
    for &i in &rank {
        if out.len() >= params.validate_top.max(1) {
            break;
        }
        if !out.contains(&i) {
            out.push(i);
        }
    }
    out.sort_by_key(|i| rank.iter().position(|r| r == i));
    out
}

/// The bits of a segment that mean something in `dims`.
pub fn used_bits(dims: Dims) -> u8 {
    let planar = 0b1111; // E, W, N, S
    NS_BIT | if dims.is_2d() { planar } else { DIR_MASK }
}

/// The first generation of a run.
pub fn initial(dims: Dims, params: &GaParams, seed: u64) -> Vec<Chromosome> {
    let mut r = rng(seed, 0, 0, Purpose::Init);
    let used = used_bits(dims);
    (0..params.population)
        .map(|_| {
            let c = Chromosome::random(dims, params.seed_density, &mut r);
            let segs = c.segments().iter().map(|s| s & used).collect();
            Chromosome::from_segments(dims, segs).expect("same dims, bits 0-6 only")
        })
        .collect()
}

/// Indices of `fitness` from best to worst (ties: lower index first).
pub fn ranking(fitness: &[f64]) -> Vec<usize> {
    let mut idx: Vec<usize> = (0..fitness.len()).collect();
    idx.sort_by(|&a, &b| fitness[b].total_cmp(&fitness[a]).then(a.cmp(&b)));
    idx
}

/// Flips each used bit with probability `p`. Rather than one draw per bit,
/// it draws the gap to the next flipped bit from the geometric distribution
/// (one draw per flip): the same distribution, about 200 times fewer draws
/// at p = 0.005. `libm`'s log keeps it identical on every machine.
fn mutate(c: Chromosome, p: f64, r: &mut Pcg64Mcg) -> Chromosome {
    let used = used_bits(c.dims());
    // The used bits' positions, lowest first (on the stack: this runs once
    // a child).
    let mut at = [0u8; 7];
    let mut k = 0;
    for b in (0..7).filter(|b| used >> b & 1 == 1) {
        at[k] = b;
        k += 1;
    }
    let lanes = &at[..k];
    let dims = c.dims();
    let mut segs = c.into_segments();
    let n = segs.len() * lanes.len();
    let mut flip = |pos: usize| segs[pos / lanes.len()] ^= 1 << lanes[pos % lanes.len()];
    if p >= 1.0 {
        (0..n).for_each(&mut flip);
    } else if p > 0.0 {
        let log_q = libm::log(1.0 - p);
        let mut pos = 0usize;
        loop {
            // U in (0, 1]: the gap is floor(ln U / ln(1 - p)) >= 0.
            let u = 1.0 - r.random::<f64>();
            let gap = libm::floor(libm::log(u) / log_q);
            if gap >= (n - pos) as f64 {
                break;
            }
            pos += gap as usize;
            flip(pos);
            pos += 1;
        }
    }
    Chromosome::from_segments(dims, segs).expect("mutation keeps bits 0-6")
}

fn crossover(a: &Chromosome, b: &Chromosome, r: &mut Pcg64Mcg) -> Chromosome {
    let n = a.segments().len();
    let (mut x, mut y) = (r.random_range(0..=n), r.random_range(0..=n));
    if x > y {
        std::mem::swap(&mut x, &mut y);
    }
    // `a` with `b`'s segments x..y: two copies, not a test per segment.
    let mut segs = a.segments().to_vec();
    segs[x..y].copy_from_slice(&b.segments()[x..y]);
    Chromosome::from_segments(a.dims(), segs).expect("same dims")
}

/// The next generation from `pop` and its `fitness`: each island bred on its
/// own (one island: the whole population), then migration between them.
/// Tournament selection only; see [`next_generation_by`].
pub fn next_generation(
    pop: &[Chromosome],
    fitness: &[f64],
    params: &GaParams,
    seed: u64,
    stage: u32,
    generation: u32,
) -> Vec<Chromosome> {
    next_generation_by(pop, fitness, &[], params, seed, stage, generation)
}

/// [`next_generation`] with each genome's trial scores (`trials[i]`, the
/// same number for every genome), which [`Selection::Lexicase`] chooses
/// parents by. Without them (empty), parents are chosen by tournament
/// whatever `params.selection` says.
pub fn next_generation_by(
    pop: &[Chromosome],
    fitness: &[f64],
    trials: &[Vec<f64>],
    params: &GaParams,
    seed: u64,
    stage: u32,
    generation: u32,
) -> Vec<Chromosome> {
    assert_eq!(pop.len(), fitness.len(), "one fitness per genome");
    assert!(
        trials.is_empty() || trials.len() == pop.len(),
        "trial scores for every genome or none"
    );
    let trials_of = |r: std::ops::Range<usize>| if trials.is_empty() { &trials[..0] } else { &trials[r] };
    let ranges = islands(pop.len(), params);
    if ranges.len() == 1 {
        return breed(
            pop,
            fitness,
            trials,
            params,
            &mut rng(seed, stage, generation, Purpose::Breed),
        );
    }
    let mut next = Vec::with_capacity(pop.len());
    for (k, r) in ranges.iter().enumerate() {
        let p = GaParams {
            population: r.len(),
            elitism: params.elitism.min(r.len().saturating_sub(1)),
            ..*params
        };
        let mut rg = Pcg64Mcg::seed_from_u64(stream_seed(seed, stage, generation, Purpose::Breed, 1 + k as u64));
        next.extend(breed(
            &pop[r.clone()],
            &fitness[r.clone()],
            trials_of(r.clone()),
            &p,
            &mut rg,
        ));
    }
    let interval = params.migration_interval;
    if interval > 0 && (generation + 1) % interval == 0 {
        for (k, from) in ranges.iter().enumerate() {
            let to = &ranges[(k + 1) % ranges.len()];
            let rank = ranking(&fitness[from.clone()]);
            let n = params
                .migrants
                .min(to.len().saturating_sub(params.elitism))
                .min(from.len());
            for (j, &best) in rank.iter().take(n).enumerate() {
                next[to.end - 1 - j] = pop[from.start + best].clone();
            }
        }
    }
    next
}

/// One population bred into the next: elites, then children of parents
/// chosen by tournament or, with trial scores, by lexicase.
fn breed(
    pop: &[Chromosome],
    fitness: &[f64],
    trials: &[Vec<f64>],
    params: &GaParams,
    r: &mut Pcg64Mcg,
) -> Vec<Chromosome> {
    let rank = ranking(fitness);
    let mut next: Vec<Chromosome> = rank
        .iter()
        .take(params.elitism.min(pop.len()))
        .map(|&i| pop[i].clone())
        .collect();
    let lexicase = (params.selection == Selection::Lexicase && !trials.is_empty()).then(|| Lexicase::new(trials));
    let diversity =
        (params.selection == Selection::Diversity && !trials.is_empty()).then(|| Crowding::new(fitness, trials));
    let pick = |r: &mut Pcg64Mcg| -> usize {
        if let Some(l) = &lexicase {
            return l.pick(r);
        }
        (0..params.tournament.max(1))
            .map(|_| r.random_range(0..pop.len()))
            .reduce(|a, b| {
                let b_wins = match &diversity {
                    Some(c) => c.better(b, a),
                    None => fitter(fitness, b, a),
                };
                if b_wins {
                    b
                } else {
                    a
                }
            })
            .expect("at least one contestant")
    };
    while next.len() < params.population {
        let a = pick(r);
        let child = if r.random_bool(params.crossover) {
            let b = pick(r);
            crossover(&pop[a], &pop[b], r)
        } else {
            pop[a].clone()
        };
        next.push(mutate(child, params.mutation, r));
    }
    next
}

/// Epsilon-lexicase selection over one island's trial scores.
struct Lexicase<'a> {
    trials: &'a [Vec<f64>],
    /// Per trial, the median absolute deviation of its scores.
    epsilon: Vec<f64>,
}

impl<'a> Lexicase<'a> {
    fn new(trials: &'a [Vec<f64>]) -> Self {
        let cases = trials[0].len();
        assert!(
            trials.iter().all(|t| t.len() == cases),
            "every genome has the same number of trial scores"
        );
        let epsilon = (0..cases)
            .map(|t| {
                let column: Vec<f64> = trials.iter().map(|g| g[t]).collect();
                let m = median(column.clone());
                median(column.into_iter().map(|v| (v - m).abs()).collect())
            })
            .collect();
        Self { trials, epsilon }
    }

    /// One parent: the trials in a random order, each keeping the genomes
    /// within epsilon of the best still in; then one of those left at random.
    fn pick(&self, r: &mut Pcg64Mcg) -> usize {
        let mut order: Vec<usize> = (0..self.epsilon.len()).collect();
        // Fisher-Yates, drawn here so that the stream is ours to pin.
        for i in (1..order.len()).rev() {
            order.swap(i, r.random_range(0..=i));
        }
        let mut pool: Vec<usize> = (0..self.trials.len()).collect();
        for &t in &order {
            if pool.len() == 1 {
                break;
            }
            let best = pool
                .iter()
                .map(|&g| self.trials[g][t])
                .fold(f64::NEG_INFINITY, f64::max);
            pool.retain(|&g| self.trials[g][t] >= best - self.epsilon[t]);
        }
        pool[r.random_range(0..pool.len())]
    }
}

/// Whether genome `a` wins a tournament by the mean against `b`: the
/// higher fitness, then the lower index.
fn fitter(fitness: &[f64], a: usize, b: usize) -> bool {
    fitness[a] > fitness[b] || (fitness[a] == fitness[b] && a < b)
}

/// One island's genomes placed for [`Selection::Diversity`]: each one's
/// non-dominated front of (mean fitness, behavioural diversity), 0 the
/// best, and its crowding distance on that front.
struct Crowding {
    front: Vec<usize>,
    crowding: Vec<f64>,
}

impl Crowding {
    fn new(fitness: &[f64], trials: &[Vec<f64>]) -> Self {
        let n = fitness.len();
        assert_eq!(trials.len(), n, "trial scores for every genome");
        let distance = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum::<f64>().sqrt();
        let diversity: Vec<f64> = (0..n)
            .map(|i| {
                let sum: f64 = (0..n)
                    .filter(|&j| j != i)
                    .map(|j| distance(&trials[i], &trials[j]))
                    .sum();
                sum / (n.max(2) - 1) as f64
            })
            .collect();
        let objectives: Vec<[f64; 2]> = (0..n).map(|i| [fitness[i], diversity[i]]).collect();
        let dominates = |a: usize, b: usize| {
            let (x, y) = (objectives[a], objectives[b]);
            x[0] >= y[0] && x[1] >= y[1] && (x[0] > y[0] || x[1] > y[1])
        };
        // Fronts peeled one at a time: an island is a few dozen genomes.
        let mut front = vec![usize::MAX; n];
        let mut crowding = vec![0.0; n];
        let mut left: Vec<usize> = (0..n).collect();
        let mut k = 0;
        while !left.is_empty() {
            let (this, rest): (Vec<usize>, Vec<usize>) = left
                .iter()
                .copied()
                .partition(|&i| !left.iter().any(|&j| dominates(j, i)));
            for m in [0, 1] {
                let mut by: Vec<usize> = this.clone();
                by.sort_by(|&a, &b| objectives[a][m].total_cmp(&objectives[b][m]).then(a.cmp(&b)));
                let (lo, hi) = (objectives[by[0]][m], objectives[by[by.len() - 1]][m]);
                crowding[by[0]] = f64::INFINITY;
                crowding[by[by.len() - 1]] = f64::INFINITY;
                if hi > lo {
                    for w in by.windows(3) {
                        crowding[w[1]] += (objectives[w[2]][m] - objectives[w[0]][m]) / (hi - lo);
                    }
                }
            }
            for &i in &this {
                front[i] = k;
            }
            left = rest;
            k += 1;
        }
        Self { front, crowding }
    }

    /// Whether `a` wins a crowded tournament against `b`: a better front,
    /// then a larger crowding distance, then the lower index.
    fn better(&self, a: usize, b: usize) -> bool {
        use std::cmp::Ordering::*;
        match self.front[a].cmp(&self.front[b]) {
            Less => true,
            Greater => false,
            Equal => match self.crowding[a].total_cmp(&self.crowding[b]) {
                Greater => true,
                Less => false,
                Equal => a < b,
            },
        }
    }
}

/// The median of `v` (the mean of the middle two for an even length).
fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        (v[n / 2 - 1] + v[n / 2]) / 2.0
    }
}

/// The first population of stage `stage` from the final population of the
/// previous stage: its best `carry` fraction, then mutated copies of them
/// (island by island, so each island carries its own).
pub fn carry_over(pop: &[Chromosome], fitness: &[f64], params: &GaParams, seed: u64, stage: u32) -> Vec<Chromosome> {
    let ranges = islands(pop.len(), params);
    if ranges.len() == 1 {
        return carry(pop, fitness, params, &mut rng(seed, stage, 0, Purpose::Carry));
    }
    let mut next = Vec::with_capacity(pop.len());
    for (k, r) in ranges.iter().enumerate() {
        let p = GaParams {
            population: r.len(),
            ..*params
        };
        let mut rg = Pcg64Mcg::seed_from_u64(stream_seed(seed, stage, 0, Purpose::Carry, 1 + k as u64));
        next.extend(carry(&pop[r.clone()], &fitness[r.clone()], &p, &mut rg));
    }
    next
}

fn carry(pop: &[Chromosome], fitness: &[f64], params: &GaParams, r: &mut Pcg64Mcg) -> Vec<Chromosome> {
    let rank = ranking(fitness);
    let keep = ((pop.len() as f64 * params.carry).ceil() as usize).clamp(1, pop.len());
    let best: Vec<&Chromosome> = rank.iter().take(keep).map(|&i| &pop[i]).collect();
    let mut next: Vec<Chromosome> = best.iter().map(|c| (*c).clone()).collect();
    let mut k = 0;
    while next.len() < params.population {
        next.push(mutate(best[k % best.len()].clone(), params.mutation, r));
        k += 1;
    }
    next
}

#[cfg(test)]
mod tests {
    use super::*;

    fn dims() -> Dims {
        Dims::new(8, 8, 1).unwrap()
    }

    #[test]
    fn same_seed_same_generations() {
        let p = GaParams {
            population: 20,
            ..GaParams::default()
        };
        let a = initial(dims(), &p, 5);
        assert_eq!(a, initial(dims(), &p, 5));
        assert_ne!(a, initial(dims(), &p, 6));
        let fit: Vec<f64> = (0..20).map(|i| (i * 7 % 13) as f64).collect();
        let n1 = next_generation(&a, &fit, &p, 5, 0, 0);
        assert_eq!(n1, next_generation(&a, &fit, &p, 5, 0, 0));
        assert_eq!(n1.len(), 20);
    }

    /// Breeding's output is pinned: a change that is meant to be only faster
    /// (the crossover's copies, mutation's bit table) must breed the same
    /// children from the same draws, 2-D and 3-D, one island and several,
    /// or every recorded run would change.
    #[test]
    fn breeding_is_pinned() {
        use sha2::{Digest, Sha256};
        let mut h = Sha256::new();
        for (d, islands) in [(Dims::new(12, 12, 1).unwrap(), 1), (Dims::new(5, 4, 3).unwrap(), 3)] {
            let p = GaParams {
                population: 60,
                mutation: 0.02,
                islands,
                migration_interval: 2,
                ..GaParams::default()
            };
            let mut pop = initial(d, &p, 9);
            for g in 0..6 {
                let fit: Vec<f64> = (0..pop.len()).map(|i| ((i * 31 + g * 7) % 17) as f64).collect();
                pop = next_generation(&pop, &fit, &p, 9, 1, g as u32);
                if g == 3 {
                    pop = carry_over(&pop, &fit, &p, 9, 2);
                }
            }
            for c in &pop {
                h.update(c.segments());
            }
        }
        assert_eq!(
            cambrain_protocol::hex_bytes(&h.finalize()),
            "c5f8ca9650ae4e4c82c2c33988f3798033f5fbad67c14393ff837f9e251c9987"
        );
    }

    #[test]
    fn elites_survive_and_only_used_bits_change() {
        let p = GaParams {
            population: 30,
            mutation: 0.2,
            ..GaParams::default()
        };
        let pop = initial(dims(), &p, 1);
        let fit: Vec<f64> = (0..30).map(|i| i as f64).collect();
        let next = next_generation(&pop, &fit, &p, 1, 0, 3);
        assert_eq!(next[0], pop[29]);
        assert_eq!(next[1], pop[28]);
        for c in &next {
            assert!(
                c.segments().iter().all(|s| s & !used_bits(dims()) == 0),
                "T/B bits set in a 2-D genome"
            );
        }
    }

    #[test]
    fn selection_prefers_the_fitter() {
        // Fitness = index; with plain copies, the mean index of the chosen
        // parents of a 2-tournament is about 2/3 of the population.
        let p = GaParams {
            population: 300,
            mutation: 0.0,
            crossover: 0.0,
            elitism: 0,
            ..GaParams::default()
        };
        let pop = initial(dims(), &p, 2);
        let fit: Vec<f64> = (0..300).map(|i| i as f64).collect();
        let next = next_generation(&pop, &fit, &p, 2, 0, 0);
        let parents: Vec<usize> = next
            .iter()
            .map(|c| pop.iter().position(|x| x == c).expect("a copy"))
            .collect();
        let mean = parents.iter().sum::<usize>() as f64 / parents.len() as f64 / 300.0;
        assert!((0.6..0.73).contains(&mean), "mean parent rank {mean}");
    }

    #[test]
    fn islands_breed_apart_and_migrate_on_schedule() {
        let p = GaParams {
            population: 40,
            islands: 4,
            migration_interval: 5,
            migrants: 1,
            mutation: 0.0,
            crossover: 0.0,
            ..GaParams::default()
        };
        let pop = initial(dims(), &p, 4);
        let fit: Vec<f64> = (0..40).map(|i| ((i * 17) % 40) as f64).collect();
        let ranges = islands(40, &p);
        assert_eq!(ranges, vec![0..10, 10..20, 20..30, 30..40]);
        // Without migration (generation 0 -> 1) every child of an island is
        // a copy of a genome of that island, its elites first.
        let next = next_generation(&pop, &fit, &p, 4, 0, 0);
        assert_eq!(next, next_generation(&pop, &fit, &p, 4, 0, 0), "deterministic");
        for r in &ranges {
            let best = r.clone().max_by(|&a, &b| fit[a].total_cmp(&fit[b])).unwrap();
            assert_eq!(next[r.start], pop[best]);
            for c in &next[r.clone()] {
                assert!(pop[r.clone()].contains(c), "a child from another island");
            }
        }
        // At generation 4 (-> 5) each island's best lands last in the next island.
        let next = next_generation(&pop, &fit, &p, 4, 0, 4);
        for (k, r) in ranges.iter().enumerate() {
            let to = &ranges[(k + 1) % 4];
            let best = r.clone().max_by(|&a, &b| fit[a].total_cmp(&fit[b])).unwrap();
            assert_eq!(next[to.end - 1], pop[best], "island {k}");
        }
        // One island is the classic GA, draw for draw.
        let one = GaParams { islands: 1, ..p };
        assert_eq!(
            next_generation(&pop, &fit, &one, 4, 0, 0),
            breed(&pop, &fit, &[], &one, &mut rng(4, 0, 0, Purpose::Breed))
        );
    }

    #[test]
    fn candidates_hold_every_islands_best_and_the_best_overall() {
        let p = GaParams {
            population: 12,
            islands: 3,
            validate_top: 5,
            ..GaParams::default()
        };
        // Islands 0..4, 4..8, 8..12; the best overall are 11, 10, 9 (island 2).
        let fit: Vec<f64> = (0..12).map(|i| i as f64).collect();
        assert_eq!(candidates(&fit, &p), vec![11, 10, 9, 7, 3]);
        let p1 = GaParams {
            islands: 1,
            validate_top: 2,
            ..p
        };
        assert_eq!(candidates(&fit, &p1), vec![11, 10]);
    }

    #[test]
    fn carry_over_keeps_the_best_fifth() {
        let p = GaParams {
            population: 10,
            ..GaParams::default()
        };
        let pop = initial(dims(), &p, 3);
        let fit: Vec<f64> = (0..10).map(|i| -(i as f64)).collect();
        let next = carry_over(&pop, &fit, &p, 3, 1);
        assert_eq!(next.len(), 10);
        assert_eq!(&next[..2], &pop[..2]);
    }

    #[test]
    fn mutation_flips_each_used_bit_with_its_probability() {
        let dims = Dims::new(24, 24, 1).unwrap();
        let c = Chromosome::from_segments(dims, vec![0; dims.cells()]).unwrap();
        let mut r = Pcg64Mcg::seed_from_u64(3);
        let used = used_bits(dims);
        let bits = dims.cells() as f64 * used.count_ones() as f64;
        let (mut flips, rounds) = (0u32, 400);
        for _ in 0..rounds {
            let m = mutate(c.clone(), 0.005, &mut r);
            assert!(m.segments().iter().all(|s| s & !used == 0), "only used bits");
            flips += m.segments().iter().map(|s| s.count_ones()).sum::<u32>();
        }
        let rate = flips as f64 / (bits * rounds as f64);
        // 400 x 2880 bits at p = 0.005: mean 5760 flips, sd about 76.
        assert!((rate - 0.005).abs() < 0.0004, "rate {rate}");
        assert_eq!(mutate(c.clone(), 0.0, &mut r).segments(), c.segments());
        assert!(mutate(c.clone(), 1.0, &mut r).segments().iter().all(|&s| s == used));
    }

    /// Four identical generalists (mean 0.5), a specialist that alone
    /// scores on the first trial (mean 0.25) and a weak copy of the
    /// generalists (0.2). The specialist's behaviour is far from the rest,
    /// so it shares the first front with the generalists; the weak copy,
    /// dominated by it, is on the second. In crowded tournaments of two the
    /// specialist wins over twice as often as by the mean.
    #[test]
    fn diversity_keeps_a_distinct_behaviour_that_the_mean_would_drop() {
        let mut trials = vec![vec![0.5; 4]; 4];
        trials.push(vec![1.0, 0.0, 0.0, 0.0]);
        trials.push(vec![0.2; 4]);
        let fit: Vec<f64> = trials.iter().map(|t| t.iter().sum::<f64>() / 4.0).collect();
        let c = Crowding::new(&fit, &trials);
        assert_eq!(c.front, vec![0, 0, 0, 0, 0, 1]);
        // The ends of a front are kept (infinitely uncrowded); the twins in
        // its middle are not.
        assert_eq!(c.crowding[4], f64::INFINITY);
        assert_eq!((c.crowding[1], c.crowding[2]), (0.0, 0.0));
        assert!(c.better(4, 5) && c.better(4, 1) && !c.better(5, 4));
        assert!(c.better(0, 1) && !c.better(1, 1), "then the lower index, never itself");
        let mut r = Pcg64Mcg::seed_from_u64(11);
        let (mut crowded, mut by_mean) = (0u32, 0u32);
        for _ in 0..6000 {
            let (a, b) = (r.random_range(0..6), r.random_range(0..6));
            crowded += (if c.better(b, a) { b } else { a } == 4) as u32;
            by_mean += (if fitter(&fit, b, a) { b } else { a } == 4) as u32;
        }
        // Exactly: 7 of 36 pairs against 3 of 36 (about 1170 and 500).
        assert!((1050..1300).contains(&crowded), "{crowded}");
        assert!((400..600).contains(&by_mean), "{by_mean}");
        // Breeding with it is deterministic, and differs from tournaments;
        // without trial scores it is the tournament GA.
        let p = GaParams {
            population: 6,
            selection: Selection::Diversity,
            ..GaParams::default()
        };
        let pop = initial(dims(), &p, 5);
        let a = next_generation_by(&pop, &fit, &trials, &p, 5, 0, 1);
        assert_eq!(a, next_generation_by(&pop, &fit, &trials, &p, 5, 0, 1));
        assert_ne!(a, next_generation(&pop, &fit, &p, 5, 0, 1));
        assert_eq!(
            next_generation_by(&pop, &fit, &[], &p, 5, 0, 1),
            next_generation(&pop, &fit, &p, 5, 0, 1)
        );
    }

    /// Four specialists, each the only one to score on one trial, and four
    /// generalists with a better mean: lexicase chooses only specialists
    /// (each first on about a quarter of the draws), where tournaments by
    /// the mean prefer the generalists.
    #[test]
    fn lexicase_keeps_the_specialists_that_the_mean_would_drop() {
        let trials: Vec<Vec<f64>> = (0..8)
            .map(|g| {
                (0..4)
                    .map(|t| if g < 4 { (g == t) as u8 as f64 } else { 0.3 })
                    .collect()
            })
            .collect();
        let l = Lexicase::new(&trials);
        assert_eq!(l.epsilon, vec![0.15; 4], "the median absolute deviation of each trial");
        let mut r = Pcg64Mcg::seed_from_u64(7);
        let mut picked = [0u32; 8];
        for _ in 0..4000 {
            picked[l.pick(&mut r)] += 1;
        }
        assert_eq!(&picked[4..], &[0; 4], "{picked:?}");
        for n in &picked[..4] {
            assert!((800..1200).contains(n), "{picked:?}");
        }
        // Within epsilon of the best all stay in: one trial alone ties all.
        let flat = vec![vec![0.5], vec![0.5], vec![0.4]];
        let l = Lexicase::new(&flat);
        let mut seen = [0u32; 3];
        for _ in 0..300 {
            seen[l.pick(&mut r)] += 1;
        }
        assert!(seen[0] > 100 && seen[1] > 100 && seen[2] == 0, "{seen:?}");
        // Breeding with it is deterministic, and differs from tournaments.
        let p = GaParams {
            population: 8,
            selection: Selection::Lexicase,
            ..GaParams::default()
        };
        let pop = initial(dims(), &p, 4);
        let fit: Vec<f64> = trials.iter().map(|t| t.iter().sum::<f64>() / 4.0).collect();
        let a = next_generation_by(&pop, &fit, &trials, &p, 4, 0, 1);
        assert_eq!(a, next_generation_by(&pop, &fit, &trials, &p, 4, 0, 1));
        assert_ne!(a, next_generation(&pop, &fit, &p, 4, 0, 1));
        // Without trial scores, or with tournaments, it is the tournament GA.
        assert_eq!(
            next_generation_by(&pop, &fit, &[], &p, 4, 0, 1),
            next_generation(&pop, &fit, &p, 4, 0, 1)
        );
        let t = GaParams {
            selection: Selection::Tournament,
            ..p
        };
        assert_eq!(
            next_generation_by(&pop, &fit, &trials, &t, 4, 0, 1),
            next_generation(&pop, &fit, &t, 4, 0, 1)
        );
    }
}
