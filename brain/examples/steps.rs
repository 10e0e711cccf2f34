//! Runs a fixed number of fast signalling steps on the default 24x24 network
//! (for instruction counts under callgrind: `valgrind --tool=callgrind`).

use cambrain_brain::oracle::initial_activations;
use cambrain_brain::{grow, Chromosome, Dims, FastNet, IoLayout, Network, SignalParams};
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64Mcg;

fn main() {
    let steps: usize = std::env::args().nth(1).and_then(|s| s.parse().ok()).unwrap_or(20_000);
    let dims = Dims::new(24, 24, 1).expect("valid");
    let mut rng = Pcg64Mcg::seed_from_u64(7);
    let chromo = Chromosome::random(dims, 0.08, &mut rng);
    let grown = grow(&chromo, &IoLayout::border(dims, 9, 4).expect("fits")).expect("grows");
    let params = SignalParams::default();
    let mut net = FastNet::new(&grown, params);
    net.reset(&initial_activations(&grown, &params, &mut rng));
    let inputs: Vec<u32> = (0..1024).map(|_| rng.random::<u32>() & 0x1ff).collect();
    let mut total = 0;
    for k in 0..steps {
        total += net.step(inputs[k & 1023]).count_ones();
    }
    println!("{total}");
}
