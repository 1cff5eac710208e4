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
}

pub fn run(c: &Config) -> Result<i32> {
    let (out, scenes, seed) = (&c.out, c.scenes, c.seed);
    let generated: Vec<_> = (0..scenes).map(|i| mpao::generate::generate_scene(seed, i)).collect();
    let m =
        mpao::io::dataset::write_dataset(out, &generated, &format!("mpao generate --scenes {scenes} --seed {seed}"))?;
    let mut counts = std::collections::BTreeMap::new();
    for s in &generated {
        for o in &s.objects {
            *counts.entry(o.articulation.family()).or_insert(0usize) += 1;
        }
    }
    let total: usize = counts.values().sum();
    println!("wrote {} scenes ({} objects) to {} (seed {seed})", m.scenes.len(), total, out.display());
    for (k, v) in counts {
        println!("  {k:<16} {v}");
    }
    Ok(0)
}
