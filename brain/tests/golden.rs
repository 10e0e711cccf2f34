//! Golden test: a fixed seed grows a fixed structure and gives fixed spikes.
//! A change that alters these hashes changes results; say so in the commit.

use cambrain_brain::io::{grow_for, spike_threshold};
use cambrain_brain::oracle::initial_activations;
use cambrain_brain::{BrainConfig, Chromosome, Controller, FastNet, SignalParams};
use rand::SeedableRng;
use rand_pcg::Pcg64Mcg;
use sha2::{Digest, Sha256};

fn run(cfg: BrainConfig) -> String {
    let mut rng = Pcg64Mcg::seed_from_u64(1);
    let chromo = Chromosome::random(cfg.space().unwrap(), 0.08, &mut rng);
    let grown = grow_for(&cfg, &chromo, 8).unwrap();
    let mut h = Sha256::new();
    for i in 0..grown.types.len() {
        h.update([grown.types[i] as u8, grown.gate(i).unwrap_or(9)]);
    }
    let init = initial_activations(&grown, &cfg.signal, &mut rng);
    let mut c = Controller::new(FastNet::new(&grown, cfg.signal), cfg.io, 8);
    c.reset(&init);
    let thr: Vec<u64> = (0..8).map(|k| spike_threshold(0.3 + k as f64 / 16.0)).collect();
    let mut spikes = 0;
    for _ in 0..200 {
        let (l, r) = c.robot_step(&thr, &mut rng);
        h.update([l as i8 as u8, r as i8 as u8]);
        for &n in c.counts() {
            h.update(n.to_le_bytes());
            spikes += n;
        }
    }
    assert!(
        spikes > 0,
        "the golden network never fired an output: the hash would say little"
    );
    h.finalize().iter().map(|b| format!("{b:02x}")).collect()
}

#[test]
fn golden_paper_2d() {
    assert_eq!(
        run(BrainConfig::default()),
        "9033880feba8ddeb43738222ce0a36f87fc4c963291115e8da76c40e2e648c7f"
    );
}

#[test]
fn golden_codi_3d() {
    let cfg = BrainConfig {
        dims: [12, 12, 12],
        signal: SignalParams::codi(),
        ..BrainConfig::default()
    };
    assert_eq!(
        run(cfg),
        "6865e949df654eb393445d30e03ca21a82d8174306a2a2c7e6c92b211a1286f0"
    );
}
