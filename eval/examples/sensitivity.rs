//! How often a random genome's IR inputs reach its wheels at all.
//!
//! For each setting, grows random genomes and drives each with the IR
//! readings all 0 and then all 1023 (no robot, 40 robot steps each, the same
//! brain seed); a genome is *sensitive* when the mean wheel commands differ.
//! It also counts genomes that *move* (a wheel command other than 0 with IR
//! at 0, under the paired coding with its bias cell).
//!
//! `cargo run --release -p cambrain-eval --example sensitivity -- [N]`

use cambrain_brain::{BrainConfig, Chromosome, Dims};
use cambrain_eval::{BrainDriver, Driver, ModuleInputs};
use cambrain_khepera::SensorReadings;
use rand::SeedableRng;
use rand_pcg::Pcg64Mcg;

fn mean_wheels(d: &mut BrainDriver, ir: u16, seed: u64) -> (f64, f64) {
    let mut rng = cambrain_brain::Pcg64Fast::seed_from_u64(seed);
    d.start_trial(&mut rng);
    let s = SensorReadings {
        ir: [ir; 8],
        light: [500; 8],
        ..SensorReadings::default()
    };
    let (mut l, mut r) = (0.0, 0.0);
    for _ in 0..40 {
        let (a, b) = d.drive(&s, &mut rng);
        l += a as f64;
        r += b as f64;
    }
    (l / 40.0, r / 40.0)
}

fn main() {
    let n: u64 = std::env::args().nth(1).and_then(|s| s.parse().ok()).unwrap_or(300);
    println!("{:<40} {:>10} {:>10}", "setting", "moving", "sensitive");
    for side in [24u32, 12] {
        for density in [0.02, 0.05, 0.08, 0.15, 0.3] {
            for out_thr in [None, Some(0)] {
                let mut cfg = BrainConfig {
                    dims: [side, side, 1],
                    ..BrainConfig::default()
                };
                cfg.signal.output_threshold = out_thr;
                let dims = Dims::new(side, side, 1).expect("valid dims");
                let mut rng = Pcg64Mcg::seed_from_u64(7);
                let (mut moving, mut sensitive) = (0, 0);
                for g in 0..n {
                    let c = Chromosome::random(dims, density, &mut rng);
                    let mut d = BrainDriver::new(&cfg, &c, ModuleInputs::Ir, true).expect("grows");
                    let quiet = mean_wheels(&mut d, 0, g);
                    let loud = mean_wheels(&mut d, 1023, g);
                    moving += (quiet != (0.0, 0.0)) as u32;
                    sensitive += (quiet != loud) as u32;
                }
                let name = format!("{side}x{side} density {density} out_thr {out_thr:?}");
                println!(
                    "{name:<40} {:>9.1}% {:>9.1}%",
                    100.0 * moving as f64 / n as f64,
                    100.0 * sensitive as f64 / n as f64
                );
            }
        }
    }
}
