//! `mpao generate`: a procedural dataset of kitchens and bathrooms.

use mpao::Result;
use std::path::PathBuf;

/// The command's flags; they need no check beyond clap's, so they are its config.
#[derive(clap::Args, Debug)]
pub struct Config {
    #[arg(long)]
    pub out: PathBuf,
    #[arg(long, default_value_t = 4, value_parser = clap::builder::RangedU64ValueParser::<usize>::new().range(1..))]
    pub scenes: usize,
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// How much the scenes vary beyond their layout: classic (as always; the embedded
    /// dataset), varied (wider sizes, heights, handles, clutter, colours: training data),
    /// shifted (outside varied's ranges: evaluation on settings a model was not trained on).
    #[arg(long, value_enum, default_value_t = mpao::generate::Variety::Classic)]
    pub variety: mpao::generate::Variety,
}

pub fn run(c: &Config) -> Result<i32> {
    let (out, scenes, seed, variety) = (&c.out, c.scenes, c.seed, c.variety);
    let (generated, how) = mpao::generate::generate_dataset(scenes, seed, variety);
    let m = mpao::io::dataset::write_dataset(out, &generated, &how)?;
    let mut counts = std::collections::BTreeMap::new();
    for s in &generated {
        for o in &s.objects {
            *counts.entry(o.articulation.family()).or_insert(0usize) += 1;
        }
    }
    let total: usize = counts.values().sum();
    println!(
        "wrote {} scenes ({} objects) to {} (seed {seed}, {} variety)",
        m.scenes.len(),
        total,
        out.display(),
        variety.name()
    );
    for (k, v) in counts {
        println!("  {k:<16} {v}");
    }
    Ok(0)
}
