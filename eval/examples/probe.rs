//! How a Following Light champion answers one-sided stimuli: the mean wheel
//! commands over 200 robot steps with IR or light on one side only.
//!
//! `cargo run --release -p cambrain-eval --example probe -- ARTIFACT.json ...`

use cambrain_eval::artifact::Artifact;
use cambrain_eval::Driver;
use cambrain_khepera::SensorReadings;
use rand::SeedableRng;

fn main() {
    let cases: [(&str, [u16; 8], [u16; 8]); 7] = [
        ("dark, free", [0; 8], [500; 8]),
        ("IR left (0,1)", [800, 800, 0, 0, 0, 0, 0, 0], [500; 8]),
        ("IR front-left (1,2)", [0, 800, 800, 0, 0, 0, 0, 0], [500; 8]),
        ("IR front-right (3,4)", [0, 0, 0, 800, 800, 0, 0, 0], [500; 8]),
        ("IR right (4,5)", [0, 0, 0, 0, 800, 800, 0, 0], [500; 8]),
        ("light left (0,1)", [0; 8], [250, 250, 500, 500, 500, 500, 500, 500]),
        ("light right (4,5)", [0; 8], [500, 500, 500, 500, 250, 250, 500, 500]),
    ];
    for path in std::env::args().skip(1) {
        let a = Artifact::load(std::path::Path::new(&path)).expect("loads");
        println!("{path}");
        for (name, ir, light) in cases {
            let mut d = a.driver().expect("grows");
            let mut rng = cambrain_brain::Pcg64Fast::seed_from_u64(1);
            d.start_trial(&mut rng);
            let s = SensorReadings { ir, light };
            let (mut l, mut r) = (0.0, 0.0);
            for _ in 0..200 {
                let (a, b) = d.drive(&s, &mut rng);
                l += a as f64;
                r += b as f64;
            }
            let (l, r) = (l / 200.0, r / 200.0);
            let turn = if (l - r).abs() < 1.0 {
                "straight"
            } else if l < r {
                "turns LEFT"
            } else {
                "turns RIGHT"
            };
            println!("  {name:<22} L {l:>6.2} R {r:>6.2}  {turn}");
        }
    }
}
