//! How a module answers one-sided stimuli: the mean wheel commands over 200
//! robot steps with IR or light on one side only (and IR dead ahead, which a
//! reflex for each side can cancel), for each artifact given,
//! and then how many of them turn each way, and how many turn both ways (away
//! from IR on either side, towards light on either side).
//!
//! `cargo run --release -p cambrain-eval --example probe -- ARTIFACT.json ...`

use cambrain_eval::artifact::Artifact;
use cambrain_eval::Driver;
use cambrain_khepera::SensorReadings;
use rand::SeedableRng;

#[derive(Clone, Copy, PartialEq)]
enum Turn {
    Left,
    Right,
    Neither,
}

const CASES: [(&str, [u16; 8], [u16; 8]); 8] = [
    ("dark, free", [0; 8], [500; 8]),
    ("IR left (0,1)", [800, 800, 0, 0, 0, 0, 0, 0], [500; 8]),
    ("IR front-left (1,2)", [0, 800, 800, 0, 0, 0, 0, 0], [500; 8]),
    ("IR front-right (3,4)", [0, 0, 0, 800, 800, 0, 0, 0], [500; 8]),
    ("IR right (4,5)", [0, 0, 0, 0, 800, 800, 0, 0], [500; 8]),
    ("IR ahead (2,3)", [0, 0, 800, 800, 0, 0, 0, 0], [500; 8]),
    ("light left (0,1)", [0; 8], [250, 250, 500, 500, 500, 500, 500, 500]),
    ("light right (4,5)", [0; 8], [500, 500, 500, 500, 250, 250, 500, 500]),
];

fn main() {
    let paths: Vec<String> = std::env::args().skip(1).collect();
    let mut turns = Vec::new();
    for path in &paths {
        let a = Artifact::load(std::path::Path::new(path)).expect("loads");
        let mut d = a.driver().expect("grows");
        println!("{path}");
        let mut row = Vec::new();
        for (name, ir, light) in CASES {
            let mut rng = cambrain_brain::Pcg64Fast::seed_from_u64(1);
            d.start_trial(&mut rng);
            let s = SensorReadings {
                ir,
                light,
                ..SensorReadings::default()
            };
            let (mut l, mut r) = (0.0, 0.0);
            for _ in 0..200 {
                let (a, b) = d.drive(&s, &mut rng);
                l += a as f64;
                r += b as f64;
            }
            let (l, r) = (l / 200.0, r / 200.0);
            let turn = if (l - r).abs() < 1.0 {
                Turn::Neither
            } else if l < r {
                Turn::Left
            } else {
                Turn::Right
            };
            let word = ["turns LEFT", "turns RIGHT", "straight"][turn as usize];
            println!("  {name:<22} L {l:>6.2} R {r:>6.2}  {word}");
            row.push(turn);
        }
        turns.push(row);
    }
    if paths.len() < 2 {
        return;
    }
    println!("\nof {} modules:", paths.len());
    for (k, (name, _, _)) in CASES.iter().enumerate() {
        let n = |t: Turn| turns.iter().filter(|row| row[k] == t).count();
        println!(
            "  {name:<22} left {:>3}  right {:>3}  neither {:>3}",
            n(Turn::Left),
            n(Turn::Right),
            n(Turn::Neither)
        );
    }
    // Cases 1 and 4: IR on the left and on the right; 6 and 7: light.
    let both = |a: usize, ta: Turn, b: usize, tb: Turn| turns.iter().filter(|row| row[a] == ta && row[b] == tb).count();
    println!(
        "  turn both ways: away from IR {}, towards light {}",
        both(1, Turn::Right, 4, Turn::Left),
        both(6, Turn::Left, 7, Turn::Right)
    );
}
