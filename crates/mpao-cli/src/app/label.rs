//! `mpao label`: ground-truth labels of one object, or of a dataset split with a progress bar,
//! resumable (finished objects are skipped; files are written atomically so a partial one never
//! counts), shardable, recording bad objects and going on.

use super::object_progress;
use mpao::Exit;
use mpao::args::{DecodeArgs, GraspArgs};
use mpao::io::labels::{LabelFormat, is_done, labels_path, read_summary, write_labels};
use mpao::io::write_json;
use mpao::labels::LabelFile;
use mpao::pipeline::{Dataset, Decode, SceneCache, prepare};
use mpao::split::Splits;
use mpao::{Error, Result};
use std::path::{Path, PathBuf};

#[derive(clap::Args, Debug)]
pub struct Args {
    /// Scene mesh (OBJ, STL, GLB/glTF) of the one object to label.
    #[arg(long, required_unless_present = "dataset")]
    scene: Option<PathBuf>,
    /// Object file (`mpao.object`) to label.
    #[arg(long, required_unless_present = "dataset")]
    object: Option<PathBuf>,
    /// Dataset folder (or its dataset.json): label every object of --split into --out DIR.
    #[arg(long, conflicts_with_all = ["scene", "object"])]
    dataset: Option<PathBuf>,
    /// Split labelled (with --dataset).
    #[arg(long, default_value = "all")]
    split: Splits,
    /// Work on part i of n (1-based), for cluster job arrays.
    #[arg(long, requires = "dataset")]
    shard: Option<Shard>,
    /// Labels file (one object) or folder (dataset).
    #[arg(long)]
    out: PathBuf,
    /// Worker threads (default: one per core).
    #[arg(long, value_parser = clap::builder::RangedU64ValueParser::<usize>::new().range(1..=1024))]
    threads: Option<usize>,
    /// Storage of the labels written into a dataset folder: parquet (one row per
    /// candidate) or json. One object's file takes the format its name ends with
    /// (.labels.parquet or .labels.json).
    #[arg(long, value_enum, default_value = "parquet")]
    format: LabelFormat,
    /// Seconds one object of a dataset may take: one past it is recorded in failures.json and
    /// the batch goes on (a procedural object takes ~0.2 s, a real-mesh one a few seconds).
    #[arg(long, default_value_t = 300.0, value_parser = super::positive_seconds)]
    item_timeout: f64,
    #[command(flatten)]
    grasps: GraspArgs,
    #[command(flatten)]
    decode: DecodeArgs,
}

impl Args {
    pub fn config(self) -> Result<Config> {
        let target = match (self.dataset, self.scene, self.object) {
            (Some(dataset), _, _) => {
                Target::Dataset { dataset, split: self.split, shard: self.shard.unwrap_or(Shard::ALL) }
            }
            (None, Some(scene), Some(object)) => Target::Object { scene, object },
            _ => return Err(Error::flag("give --scene and --object, or --dataset")),
        };
        let decode = Decode { grasps: self.grasps.grasps, ..self.decode.config()? };
        // One object's file: its name picks the format, so it must name one.
        let ext = self.out.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase);
        if matches!(target, Target::Object { .. }) && !matches!(ext.as_deref(), Some("json" | "parquet")) {
            return Err(Error::flag(format!(
                "--out {}: one object's labels file ends with .json or .parquet (.labels.json or \
                 .labels.parquet for one that dataset commands find in a folder)",
                self.out.display()
            )));
        }
        Ok(Config {
            target,
            out: self.out,
            format: self.format,
            threads: self.threads,
            item_timeout: std::time::Duration::from_secs_f64(self.item_timeout),
            decode,
        })
    }
}

/// What to label.
pub enum Target {
    Object { scene: PathBuf, object: PathBuf },
    Dataset { dataset: PathBuf, split: Splits, shard: Shard },
}

/// Part `index` (0-based) of `count`, for cluster job arrays.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    pub index: usize,
    pub count: usize,
}

impl Shard {
    pub const ALL: Shard = Shard { index: 0, count: 1 };
}

impl std::str::FromStr for Shard {
    type Err = String;
    /// "i/n" with 1 <= i <= n.
    fn from_str(s: &str) -> std::result::Result<Shard, String> {
        let bad = || format!("'{s}': expected i/n with 1 <= i <= n");
        let (i, n) = s.split_once('/').ok_or_else(bad)?;
        let (i, n): (usize, usize) = (i.trim().parse().map_err(|_| bad())?, n.trim().parse().map_err(|_| bad())?);
        if i == 0 || i > n {
            return Err(bad());
        }
        Ok(Shard { index: i - 1, count: n })
    }
}

pub struct Config {
    pub target: Target,
    /// Labels file (one object) or folder (dataset).
    pub out: PathBuf,
    /// Storage of the files written into a dataset folder (one object: by `out`'s name).
    pub format: LabelFormat,
    /// Worker threads (default: one per core).
    pub threads: Option<usize>,
    /// Time one object of a dataset may take.
    pub item_timeout: std::time::Duration,
    pub decode: Decode,
}

pub fn run(c: &Config) -> Result<Exit> {
    if let Some(n) = c.threads {
        rayon::ThreadPoolBuilder::new().num_threads(n).build_global().map_err(|e| Error::internal(e.to_string()))?;
    }
    match &c.target {
        Target::Object { scene, object } => label_one(c, scene, object),
        Target::Dataset { dataset, split, shard } => label_dataset(c, dataset, *split, *shard),
    }
}

fn print_counts(l: &LabelFile) {
    let total = l.candidates.len();
    println!("{:<20} {:>6} {:>7}", "result", "count", "share");
    for (k, v) in &l.counts {
        println!("{:<20} {:>6} {:>6.1}%", k, v, 100.0 * *v as f64 / total as f64);
    }
    println!(
        "{} candidates in {:.2} s ({:.0} us per candidate, {} threads)",
        total,
        l.seconds,
        l.seconds * 1e6 / total as f64,
        rayon::current_num_threads()
    );
}

fn label_one(c: &Config, scene: &Path, object: &Path) -> Result<Exit> {
    let p = prepare(scene, object, c.decode.up)?;
    let robots = c.decode.robots()?;
    let l = c.decode.label(&p.obj, &p.scene, &p.stat, &robots)?;
    write_labels(&c.out, &l)?;
    println!(
        "{} ({}): {} of {} candidates feasible -> {}",
        l.object,
        l.articulation,
        l.successes,
        l.candidates.len(),
        c.out.display()
    );
    print_counts(&l);
    if l.grasps > 1 {
        let n = l.candidates.len() / l.grasps;
        for (g, chunk) in l.candidates.chunks(n).enumerate() {
            let ok = chunk.iter().filter(|c| c.outcome.success).count();
            println!("grasp {g} ({}): {ok} of {n} feasible", mpao::object::grasp::GRASP_NAMES[g]);
        }
        let any = (0..n).filter(|&i| (0..l.grasps).any(|g| l.candidates[g * n + i].outcome.success)).count();
        println!("any grasp: {any} of {n} candidates of Θ feasible");
    }
    Ok(Exit::Ok)
}

fn label_dataset(c: &Config, dataset: &Path, split: Splits, shard: Shard) -> Result<Exit> {
    let ds = Dataset::open(dataset)?;
    let work = ds.objects(split)?;
    let mine: Vec<_> =
        work.into_iter().enumerate().filter(|(i, _)| i % shard.count == shard.index).map(|(_, w)| w).collect();
    let robots = c.decode.robots()?;
    let bar = object_progress(mine.len());
    let mut scenes = SceneCache::new(c.decode.up);
    let (mut done, mut skipped, mut failed) = (0, 0, Vec::new());
    for item in mine {
        let (s, o) = (item.scene, item.object);
        let target = labels_path(&c.out, &s.name, o, c.format);
        bar.set_message(o.to_string());
        // Done before with as many grasps: skipped; with another count: said, not overwritten.
        let before = is_done(&target).then(|| read_summary(&target).map(|s| s.grasps).unwrap_or(0));
        if before == Some(c.decode.grasps) {
            skipped += 1;
            bar.inc(1);
            continue;
        }
        let result = (|| -> Result<()> {
            if let Some(k) = before {
                return Err(Error::invalid(
                    &target,
                    "grasps",
                    format!(
                        "labelled with {k} grasps per handle, not {} (--grasps): label into another --out",
                        c.decode.grasps
                    ),
                ));
            }
            let (obj, scene, stat) = scenes.prepare(&ds, item)?;
            let l = c.decode.label_within(&obj, scene, &stat, &robots, Some(c.item_timeout))?;
            write_labels(&target, &l)
        })();
        match result {
            Ok(()) => done += 1,
            Err(e) => {
                bar.println(format!("error: {e}"));
                failed.push(mpao::io::reports::ObjectError {
                    object: o.to_string(),
                    scene: s.name.clone(),
                    error: e.to_string(),
                });
            }
        }
        bar.inc(1);
    }
    bar.finish_and_clear();
    if !failed.is_empty() {
        let name = if shard == Shard::ALL {
            "failures.json".to_string()
        } else {
            format!("failures.shard{}of{}.json", shard.index + 1, shard.count)
        };
        write_json(&c.out.join(name), &failed)?;
    }
    println!("labeled {done}, already done {skipped}, failed {} -> {}", failed.len(), c.out.display());
    Ok(if failed.is_empty() { Exit::Ok } else { Exit::BadInput })
}
