//! Writes the arenas of `cambrain_eval::arenas` as KSim world files and PNGs:
//! `cargo run -p cambrain-eval --example arenas -- OUT_DIR`.

use cambrain_khepera::render::{write_png, Scene};
use cambrain_khepera::worldfile;

fn main() {
    let out = std::path::PathBuf::from(std::env::args().nth(1).unwrap_or_else(|| "worlds".into()));
    std::fs::create_dir_all(&out).expect("creating the output folder");
    for (name, w) in cambrain_eval::arenas::all() {
        worldfile::save(&w, &out.join(name)).expect("writing a world file");
        let png = out.join(name.replace(".world", ".png"));
        write_png(&w, &Scene::default(), 1, &png).expect("writing a png");
        println!("{}", out.join(name).display());
    }
}
