//! Golden test: a fixed seed grows a fixed structure and gives fixed spikes.
//! A change that alters these hashes changes results; say so in the commit.

use cambrain_brain::io::{grow_for, spike_threshold};
use cambrain_brain::oracle::initial_activations;
use cambrain_brain::{BrainConfig, Chromosome, Controller, FastNet, SignalParams};
use rand::SeedableRng;
use rand_pcg::Pcg64Mcg;
use sha2::{Digest, Sha256};

fn run(cfg: BrainConfig) -> String {
    let mut rng = Pcg64Mcg::seed_from_u64(20011);
    let chromo = Chromosome::random(cfg.space().unwrap(), 0.08, &mut rng);
    let grown = grow_for(&cfg, &chromo, 8).unwrap();
    let mut h = Sha256::new();
    for i in 0..grown.types.len() {
        h.update([grown.types[i] as u8, grown.gate(i).unwrap_or(9)]);
    }
    let init = initial_activations(&grown, &cfg.signal, &mut rng);
    let mut c = Controller::new(FastNet::new(&grown, cfg.signal), cfg.io, 8);
    c.reset(&init);
    let thr: Vec<u64> = (0..8).map(|k| spike_threshold(k as f64 / 8.0)).collect();
    let mut spikes = 0;
    for _ in 0..200 {
        let (l, r) = c.robot_step(&thr, &mut rng);
        h.update([l as i8 as u8, r as i8 as u8]);
        for &n in c.counts() {
            h.update(n.to_le_bytes());
            spikes += n;
        }
    }
    assert!(spikes > 0, "the golden network never fired an output: the hash would say little");
    h.finalize().iter().map(|b| format!("{b:02x}")).collect()
}

#[test]
fn golden_paper_2d() {
    assert_eq!(run(BrainConfig::default()), "3ea7528347da3251ba162be6481c4bd9579adbdf879369ee32ed46fd0de02bd5");
}

#[test]
fn golden_codi_3d() {
    let cfg = BrainConfig {
        dims: [12, 12, 12],
        signal: SignalParams::codi(),
        ..BrainConfig::default()
    };
    assert_eq!(run(cfg), "e40fecd37eda73f0356b0f4b72c9e034d61182320633703a7bf50c3d1bd7a296");
}
