//! `mpao arm-configs`: the arm configurations as in the paper — sample random joint vectors,
//! keep those with the most SeqIK successes over a split.

use super::label::label_with;
use super::{Decode, SceneCache, object_progress, split_objects};
use mpao::candidates::{ARM_CONFIGS_FORMAT, ARM_CONFIGS_VERSION, ArmConfigs};
use mpao::feasibility::CheckOptions;
use mpao::io::dataset::load_manifest;
use mpao::io::object::load_object;
use mpao::io::robot::CollisionGeometry;
use mpao::io::scene_mesh::Up;
use mpao::io::{create_parent, write_atomic};
use mpao::{Error, Result};
use rand::SeedableRng;
use std::path::PathBuf;

pub struct Config {
    pub dataset: PathBuf,
    pub split: String,
    pub seed: u64,
    pub samples: usize,
    pub keep: usize,
    pub up: Up,
    /// The decoder whose successes rank the configurations, and its name for the provenance.
    pub opts: CheckOptions,
    pub collision: CollisionGeometry,
    /// A toilet lid's first grid row (the decoder's).
    pub lid_grid_offset: Option<f64>,
    pub decoder: String,
    pub out: PathBuf,
}

pub fn run(c: &Config) -> Result<i32> {
    if c.keep == 0 || c.keep > c.samples {
        return Err(Error::usage("--keep must be between 1 and --samples"));
    }
    let (m, root) = load_manifest(&c.dataset)?;
    let robot = mpao::io::robot::RobotSource { collision: c.collision, ..Default::default() };
    let mut d = Decode {
        up: c.up,
        arms: Vec::new(),
        opts: c.opts.clone(),
        grid: mpao::candidates::GridSpec { lid_offset: c.lid_grid_offset, ..Default::default() },
        collision: c.collision,
        robot,
        obstacles: super::ObstacleSource::Full,
    };
    let robots = d.robots()?;
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(c.seed);
    d.arms = (0..c.samples).map(|_| mpao::robot::ik::random_configuration(&robots[0].robot.kin, &mut rng)).collect();
    let mut wins = vec![0usize; c.samples];
    let work = split_objects(&m, &c.split, &c.dataset)?;
    let bar = object_progress(work.len());
    let mut scenes = SceneCache::default();
    for (s, o) in work {
        let mesh = root.join(&s.mesh);
        let scene = scenes.get(&s.name, &mesh, c.up)?;
        let obj = load_object(&root.join(o))?;
        let stat = scene.without_part(&obj).map_err(|e| e.in_file(&mesh))?;
        let l = label_with(&obj, scene, &stat, &robots, &d)?;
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
    Ok(0)
}
