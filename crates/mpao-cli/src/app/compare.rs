//! `mpao compare`: two label folders of the same split compared candidate by candidate — e.g.
//! labels checked against depth obstacles (`--labels`) against full-scene labels
//! (`--reference`) — per articulation type: false feasible and false infeasible candidates,
//! objects solved, and for each scorer a search that trusts `--labels`, its plan re-checked
//! against `--reference`.

use super::object_progress;
use mpao::Exit;
use mpao::args::{DecodeArgs, TriesArgs};
use mpao::io::format;
use mpao::io::labels::{find_labels, read_labels};
use mpao::io::reports::{CompareFile, CompareScorer, CompareType, ComparedObject, SkippedObject};
use mpao::object::Group;
use mpao::pipeline::{Dataset, Decode, SceneCache, check_labels_present};
use mpao::search::eval::{LabelDiff, Rechecked, recheck};
use mpao::search::{ScoreInput, Scorer};
use mpao::split::Splits;
use mpao::{Error, Result};
use std::collections::BTreeMap;
use std::path::PathBuf;

#[derive(clap::Args, Debug)]
pub struct Args {
    /// Dataset folder (or its dataset.json).
    #[arg(long)]
    dataset: PathBuf,
    /// Split compared.
    #[arg(long, default_value = "test")]
    split: Splits,
    /// The labels taken as the truth (e.g. checked against the full scene).
    #[arg(long)]
    reference: PathBuf,
    /// The labels under test (e.g. checked against depth obstacles).
    #[arg(long)]
    labels: PathBuf,
    /// Scorers whose searches are re-checked (repeatable; as for eval, not ik-init).
    #[arg(long)]
    scorer: Vec<String>,
    #[command(flatten)]
    tries: TriesArgs,
    /// The comparison as JSON (per type and per object).
    #[arg(long)]
    out: Option<PathBuf>,
    #[command(flatten)]
    decode: DecodeArgs,
}

impl Args {
    pub fn config(self) -> Result<Config> {
        let decode = self.decode.config()?;
        let mut scorers = Vec::new();
        for s in &self.scorer {
            scorers.push(mpao::io::scorer::parse_scorer(s)?.into_grid("compare ranks Θ")?);
        }
        Ok(Config {
            dataset: self.dataset,
            split: self.split,
            reference: self.reference,
            labels: self.labels,
            scorers,
            max_tries: self.tries.max_tries(&decode),
            out: self.out,
            decode,
        })
    }
}

pub struct Config {
    pub dataset: PathBuf,
    pub split: Splits,
    pub reference: PathBuf,
    pub labels: PathBuf,
    pub scorers: Vec<Box<dyn Scorer>>,
    pub max_tries: usize,
    pub out: Option<PathBuf>,
    pub decode: Decode,
}

/// Per type: the candidate comparison, objects (reference solved, test solved), and per scorer
/// the re-checked searches.
#[derive(Default)]
struct Tally {
    diff: LabelDiff,
    objects: usize,
    reference_solved: usize,
    test_solved: usize,
    searches: Vec<Vec<Rechecked>>,
}

pub fn run(c: &Config) -> Result<Exit> {
    let d = &c.decode;
    let ds = Dataset::open(&c.dataset)?;
    let work = ds.objects(c.split)?;
    check_labels_present(&c.reference, &work)?;
    check_labels_present(&c.labels, &work)?;
    let mut by_type: BTreeMap<Group, Tally> = BTreeMap::new();
    let mut per_object = Vec::new();
    let mut skipped = Vec::new();
    let mut scenes = SceneCache::new(d.up);
    let bar = object_progress(work.len());
    for &item in &work {
        let (s, o) = (item.scene, item.object);
        bar.set_message(o.to_string());
        let one = (|| -> Result<()> {
            let find = |dir: &PathBuf| {
                find_labels(dir, &s.name, o)
                    .ok_or_else(|| Error::mismatch(format!("no labels of {o} in {}", dir.display())))
            };
            let (rp, tp) = (find(&c.reference)?, find(&c.labels)?);
            let (r, t) = (read_labels(&rp)?, read_labels(&tp)?);
            if r.object != t.object || r.grid != t.grid || r.arm_configs != t.arm_configs || r.grasps != t.grasps {
                return Err(Error::invalid(
                    &tp,
                    "grid",
                    format!("not the same object, Θ and grasps as {}", rp.display()),
                ));
            }
            if t.grasps != 1 {
                return Err(Error::invalid(
                    &tp,
                    "grasps",
                    format!("labels of {} grasps per handle: compare takes the paper's one grasp", t.grasps),
                ));
            }
            let obj = ds.load_object(item)?;
            let (ro, to) = (r.into_outcomes(), t.into_outcomes());
            let diff = LabelDiff::new(&ro, &to);
            let (rf, tf): (Vec<bool>, Vec<bool>) =
                (ro.iter().map(|x| x.success).collect(), to.iter().map(|x| x.success).collect());
            let scene = scenes.scene(&ds, s)?;
            let mut searches = Vec::new();
            for scorer in &c.scorers {
                let input = ScoreInput {
                    obj: &obj,
                    scene,
                    grid: &d.grid,
                    arm_configs: &d.arms,
                    labels: Some(&to),
                    view: Default::default(),
                };
                searches.push(recheck(&scorer.score(&input)?, &rf, &tf, c.max_tries));
            }
            for fam in Group::of(obj.articulation.family()) {
                let e = by_type.entry(fam).or_default();
                e.diff.add(&diff);
                e.objects += 1;
                e.reference_solved += (diff.reference_feasible > 0) as usize;
                e.test_solved += (diff.test_feasible > 0) as usize;
                e.searches.resize(c.scorers.len(), Vec::new());
                for (k, r) in searches.iter().enumerate() {
                    e.searches[k].push(*r);
                }
            }
            per_object.push(ComparedObject {
                object: obj.id.clone(),
                articulation: obj.articulation.name().into(),
                diff,
                searches,
            });
            Ok(())
        })();
        if let Err(e) = one {
            bar.println(format!("error: {o}: {e}"));
            skipped.push(SkippedObject { object: o.to_string(), error: e.to_string() });
        }
        bar.inc(1);
    }
    bar.finish_and_clear();
    let names: Vec<String> = c.scorers.iter().map(|s| s.short()).collect();
    let pct = |a: usize, b: usize| if b == 0 { 0.0 } else { 100.0 * a as f64 / b as f64 };
    println!(
        "{:<15} {:>4} {:>9} {:>9} {:>9} {:>9} {:>7} {:>7}",
        "type", "objs", "ref feas", "test feas", "false +", "false -", "ref ok", "test ok"
    );
    let mut summary = Vec::new();
    for fam in Group::ALL {
        let Some(t) = by_type.get(&fam) else { continue };
        println!(
            "{:<15} {:>4} {:>9} {:>9} {:>9} {:>9} {:>6.1}% {:>6.1}%",
            fam.name(),
            t.objects,
            t.diff.reference_feasible,
            t.diff.test_feasible,
            t.diff.false_feasible,
            t.diff.false_infeasible,
            pct(t.reference_solved, t.objects),
            pct(t.test_solved, t.objects)
        );
        let mut scorers = Vec::new();
        for (k, nm) in names.iter().enumerate() {
            let s = &t.searches[k];
            let found = s.iter().filter(|r| r.tries.is_some()).count();
            let valid = s.iter().filter(|r| r.valid).count();
            let reference = s.iter().filter(|r| r.reference_tries.is_some()).count();
            println!(
                "    {nm:<10} search on test labels: plan found {:>5.1}%, valid in the reference {:>5.1}% (reference search {:>5.1}%)",
                pct(found, t.objects),
                pct(valid, t.objects),
                pct(reference, t.objects)
            );
            scorers.push(CompareScorer { scorer: nm.clone(), found, valid, reference_found: reference });
        }
        summary.push(CompareType {
            family: fam,
            objects: t.objects,
            reference_solved: t.reference_solved,
            test_solved: t.test_solved,
            candidates: t.diff.clone(),
            scorers,
        });
    }
    if let Some(out) = &c.out {
        let file = CompareFile {
            split: c.split.to_string(),
            max_tries: c.max_tries,
            reference: c.reference.display().to_string(),
            labels: c.labels.display().to_string(),
            types: summary,
            objects: per_object,
            skipped: skipped.clone(),
        };
        format::write(out, &file)?;
        println!("-> {}", out.display());
    }
    if !skipped.is_empty() {
        eprintln!("{} objects skipped (see above)", skipped.len());
    }
    Ok(if skipped.is_empty() { Exit::Ok } else { Exit::BadInput })
}
