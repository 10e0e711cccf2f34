//! `cambrain brain ...`

use std::path::PathBuf;

use anyhow::{Context, Result};
use cambrain_brain::{grow, CellType, Chromosome, Dims, Grown, IoLayout};
use clap::Subcommand;
use serde_json::json;

#[derive(Subcommand, Debug)]
pub enum Command {
    /// Grow a chromosome given as CodiCA bytes (one byte per cell, index
    /// x + X*(y + Y*z)) with no input or output cells, and print every cell.
    #[command(
        after_help = "Examples:\n  cambrain brain grow --dims 12,12,1 --codi-bytes chromosome.bin\n  cambrain brain grow --dims 8,8,4 --codi-bytes chromosome.bin --json"
    )]
    Grow {
        /// Space size X,Y,Z in cells (Z = 1 for 2-D).
        #[arg(long, value_parser = parse_dims)]
        dims: Dims,
        /// File of raw CodiCA bytes, X*Y*Z of them.
        #[arg(long, value_name = "FILE")]
        codi_bytes: PathBuf,
        /// Print `{"dims":[X,Y,Z],"cells":[{"type":...,"gate":...}, ...]}`.
        #[arg(long)]
        json: bool,
    },
}

fn parse_dims(s: &str) -> Result<Dims, String> {
    let v: Vec<u32> = crate::comma_list(s, 3, "X,Y,Z (three whole numbers of cells)")?;
    Dims::new(v[0], v[1], v[2]).map_err(|e| e.to_string())
}

pub fn run(cmd: Command) -> Result<()> {
    let Command::Grow { dims, codi_bytes, json } = cmd;
    let bytes = std::fs::read(&codi_bytes).with_context(|| format!("reading {}", codi_bytes.display()))?;
    let chromo =
        Chromosome::from_codi_bytes(dims, &bytes).with_context(|| format!("chromosome {}", codi_bytes.display()))?;
    let g = grow(&chromo, &IoLayout::none())?;
    if json {
        let cells: Vec<_> = (0..g.types.len())
            .map(|i| json!({ "type": g.types[i].name(), "gate": g.gate(i) }))
            .collect();
        println!("{}", json!({ "dims": [dims.x(), dims.y(), dims.z()], "cells": cells }));
    } else {
        print_layers(&g);
    }
    Ok(())
}

fn print_layers(g: &Grown) {
    let [blank, neuron, axon, dend] = g.counts();
    println!("space {}: {} growth steps", g.dims, g.growth_steps);
    println!("cells {neuron} neurons (N), {axon} axons (a), {dend} dendrites (d), {blank} blank (.)");
    let d = g.dims;
    for z in 0..d.z() {
        if d.z() > 1 {
            println!("z = {z}");
        }
        // North (+y) at the top.
        for y in (0..d.y()).rev() {
            let row: String = (0..d.x())
                .map(|x| match g.types[d.index(x, y, z)] {
                    CellType::Blank => '.',
                    CellType::Neuron => 'N',
                    CellType::Axon => 'a',
                    CellType::Dendrite => 'd',
                })
                .collect();
            println!("{row}");
        }
    }
}
