//! Contract: the bit-plane network gives the same spikes and activations as the
//! cell-by-cell oracle, step for step, on random chromosomes, 2-D and 3-D,
//! both presets and both gatings; its pruned form (only the cells that can
//! reach an output) gives the same output spikes, and so do its AVX2 and
//! portable kernels and its many-step `run`.

use cambrain_brain::oracle::initial_activations;
use cambrain_brain::{grow, Chromosome, Dims, FastNet, Gating, IoLayout, Network, OracleNet, Preset, SignalParams};
use proptest::prelude::*;
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64Mcg;

/// With `sparse`, most steps have no input spike at all, so the networks go
/// quiet and the fast net's skip of quiet steps is exercised.
fn check(
    dims: Dims,
    density: f64,
    params: SignalParams,
    seed: u64,
    steps: usize,
    sparse: bool,
) -> Result<(), TestCaseError> {
    let mut rng = Pcg64Mcg::seed_from_u64(seed);
    let chromo = Chromosome::random(dims, density, &mut rng);
    let io = IoLayout::border(dims, dims.y().min(9), dims.y().min(4)).unwrap();
    let grown = grow(&chromo, &io).unwrap();
    let init = initial_activations(&grown, &params, &mut rng);
    let mut oracle = OracleNet::new(&grown, params);
    let mut fast = FastNet::new(&grown, params);
    let mut pruned = FastNet::for_outputs(&grown, params);
    // The kernel without AVX2 (where the CPU has it, the others use it).
    let mut portable = FastNet::new(&grown, params).portable();
    oracle.reset(&init);
    fast.reset(&init);
    pruned.reset(&init);
    portable.reset(&init);
    let mut total = 0u32;
    for t in 0..steps {
        let inputs: u32 = if sparse && rng.random_bool(0.9) {
            0
        } else {
            rng.random::<u32>() & ((1 << io.inputs.len()) - 1)
        };
        let a = oracle.step(inputs);
        let b = fast.step(inputs);
        prop_assert_eq!(a, b, "output spikes differ at step {}", t);
        prop_assert_eq!(a, pruned.step(inputs), "pruned output spikes differ at step {}", t);
        prop_assert_eq!(a, portable.step(inputs), "portable output spikes differ at step {}", t);
        prop_assert_eq!(
            oracle.activations(),
            fast.activations(),
            "activations differ at step {}",
            t
        );
        prop_assert_eq!(
            fast.activations(),
            portable.activations(),
            "portable activations, step {}",
            t
        );
        total += a.count_ones();
    }
    // Reset must clear every signal in both.
    oracle.reset(&init);
    fast.reset(&init);
    for t in 0..20 {
        prop_assert_eq!(oracle.step(1), fast.step(1), "after reset, step {}", t);
    }
    // `run` takes a robot step's CA steps in one call: the same spike counts
    // as the oracle's steps one by one, window after window.
    oracle.reset(&init);
    pruned.reset(&init);
    for (w, len) in [1usize, 32, 7, 32, 64].into_iter().enumerate() {
        let inputs: Vec<u32> = (0..len)
            .map(|_| rng.random::<u32>() & ((1 << io.inputs.len()) - 1) & if sparse { 1 } else { !0 })
            .collect();
        let mut want = vec![0u32; io.outputs.len()];
        oracle.run(&inputs, &mut want);
        let mut got = vec![0u32; io.outputs.len()];
        pruned.run(&inputs, &mut got);
        prop_assert_eq!(&want, &got, "spike counts differ in window {}", w);
        prop_assert!(w > 0 || want.iter().all(|&c| c <= 1));
    }
    let _ = total;
    Ok(())
}

fn params(codi: bool, signal_gating: bool, threshold: u32) -> SignalParams {
    SignalParams {
        preset: if codi { Preset::Codi } else { Preset::Paper },
        threshold,
        // Odd thresholds also give the output neurons a threshold of their own.
        output_threshold: (threshold % 2 == 1).then_some(threshold / 2),
        gating: if signal_gating { Gating::Signal } else { Gating::Growth },
        random_init: true,
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]

    #[test]
    fn fast_equals_oracle_2d(x in 3u32..30, y in 4u32..30, density in 0.02f64..0.3,
                             codi in any::<bool>(), sg in any::<bool>(), thr in 0u32..4, seed in any::<u64>(), sparse in any::<bool>()) {
        check(Dims::new(x, y, 1).unwrap(), density, params(codi, sg, thr), seed, 150, sparse)?;
    }

    #[test]
    fn fast_equals_oracle_3d(x in 3u32..12, y in 4u32..12, z in 2u32..10, density in 0.02f64..0.3,
                             codi in any::<bool>(), sg in any::<bool>(), thr in 0u32..4, seed in any::<u64>(), sparse in any::<bool>()) {
        check(Dims::new(x, y, z).unwrap(), density, params(codi, sg, thr), seed, 120, sparse)?;
    }
}

#[test]
fn fast_equals_oracle_on_the_default_cbm_and_largest_required_spaces() {
    for (dims, steps) in [
        (Dims::new(24, 24, 1).unwrap(), 600),
        (Dims::new(24, 24, 24).unwrap(), 60),
    ] {
        for codi in [false, true] {
            for seed in 0..3 {
                check(dims, 0.08, params(codi, false, 2), seed, steps, seed == 1).unwrap();
            }
        }
    }
}

/// Outputs must actually fire in these runs, or the comparison above says little.
#[test]
fn random_networks_do_fire_their_outputs() {
    let dims = Dims::new(24, 24, 1).unwrap();
    let mut fired = 0;
    for seed in 0..10u64 {
        let mut rng = Pcg64Mcg::seed_from_u64(seed);
        let chromo = Chromosome::random(dims, 0.08, &mut rng);
        let io = IoLayout::border(dims, 9, 4).unwrap();
        let grown = grow(&chromo, &io).unwrap();
        let mut net = FastNet::new(&grown, SignalParams::default());
        net.reset(&vec![0; dims.cells()]);
        for _ in 0..500 {
            fired += net.step(0x1ff).count_ones();
        }
    }
    assert!(fired > 0, "no output spike in 10 random networks");
}
