//! `mpao arm-configs`: the arm configurations as in the paper — sample random joint vectors,
//! keep those with the most SeqIK successes over a split.

use super::object_progress;
use mpao::Exit;
use mpao::candidates::{ARM_CONFIGS_FORMAT, ARM_CONFIGS_VERSION, ArmConfigs};
use mpao::io::scene_mesh::Up;
use mpao::io::{create_parent, write_atomic};
use mpao::pipeline::{Dataset, Decode, Decoder, SceneCache};
use mpao::split::Splits;
use mpao::{Error, Result};
use rand::SeedableRng;
use std::path::PathBuf;

#[derive(clap::Args, Debug)]
pub struct Args {
    /// Dataset folder (or its dataset.json).
    #[arg(long)]
    dataset: PathBuf,
    /// Split whose objects rank the configurations.
    #[arg(long, default_value = "train")]
    split: Splits,
    /// Seed of the sampled arm configurations.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Arm configurations sampled (each decoded on every object of the split).
    #[arg(long, default_value_t = 20, value_parser = clap::builder::RangedU64ValueParser::<usize>::new().range(1..))]
    samples: usize,
    /// How many of the best-ranked configurations are kept (the method uses 10).
    #[arg(long, default_value_t = 10, value_parser = clap::builder::RangedU64ValueParser::<usize>::new().range(1..))]
    keep: usize,
    /// Up axis of the scene files (y for HM3D / Habitat / glTF sources).
    #[arg(long, default_value = "z")]
    up: Up,
    /// The decoder whose successes rank the sampled configurations (as `label --decoder`).
    #[arg(long, value_enum, default_value_t = Decoder::default())]
    decoder: Decoder,
    /// The arm configurations file to write (`mpao.arm_configs`, for --arm-configs).
    #[arg(long)]
    out: PathBuf,
}

impl Args {
    pub fn config(self) -> Result<Config> {
        if self.keep > self.samples {
            return Err(Error::flag("--keep must be between 1 and --samples"));
        }
        let Args { dataset, split, seed, samples, keep, up, decoder, out } = self;
        Ok(Config { dataset, split, seed, samples, keep, up, decoder, out })
    }
}

pub struct Config {
    pub dataset: PathBuf,
    pub split: Splits,
    pub seed: u64,
    pub samples: usize,
    pub keep: usize,
    pub up: Up,
    /// The decoder whose successes rank the configurations.
    pub decoder: Decoder,
    pub out: PathBuf,
}

pub fn run(c: &Config) -> Result<Exit> {
    let ds = Dataset::open(&c.dataset)?;
    let mut d = Decode { up: c.up, ..Decode::preset(c.decoder) };
    let robots = d.robots()?;
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(c.seed);
    d.arms = (0..c.samples).map(|_| mpao::robot::ik::random_configuration(&robots[0].robot.kin, &mut rng)).collect();
    let mut wins = vec![0usize; c.samples];
    let work = ds.objects(c.split)?;
    let bar = object_progress(work.len());
    let mut scenes = SceneCache::new(c.up);
    for item in work {
        let (obj, scene, stat) = scenes.prepare(&ds, item)?;
        let l = d.label(&obj, scene, &stat, &robots)?;
        for cand in &l.candidates {
            wins[cand.index.arm] += cand.outcome.success as usize;
        }
        bar.inc(1);
    }
    bar.finish_and_clear();
    let mut order: Vec<usize> = (0..c.samples).collect();
    order.sort_by_key(|&i| (std::cmp::Reverse(wins[i]), i));
    let kept = &order[..c.keep];
    let a = ArmConfigs {
        format: ARM_CONFIGS_FORMAT.into(),
        version: ARM_CONFIGS_VERSION,
        provenance: format!(
            "mpao arm-configs --dataset {} --split {} --seed {} --samples {} --keep {} --decoder {}; successes of the kept: {:?}",
            c.dataset.display(),
            c.split,
            c.seed,
            c.samples,
            c.keep,
            c.decoder,
            kept.iter().map(|&i| wins[i]).collect::<Vec<_>>()
        ),
        configs: kept.iter().map(|&i| d.arms[i].clone()).collect(),
    };
    let text = serde_json::to_string_pretty(&a).expect("json") + "\n";
    create_parent(&c.out)?;
    write_atomic(&c.out, text.as_bytes())?;
    println!("successes per sampled configuration: {wins:?}");
    println!("kept {} -> {}", c.keep, c.out.display());
    Ok(Exit::Ok)
}
