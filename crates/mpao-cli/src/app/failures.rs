//! `mpao failures`: failure cases of a dataset split for review — per object a recording of
//! up to 3 failed candidates nearest to success (or, with no feasible candidate at all, of its
//! best attempts), and an index in Markdown and JSON. Resumable: objects whose recording and
//! summary exist are reused. With a live sink, each new object's recording is also streamed
//! (reused ones are not: their files are there).

use super::object_progress;
use mpao::Exit;
use mpao::args::{DecodeArgs, ViewerArgs};
use mpao::feasibility::RobotAtHeight;
use mpao::inspect::{Inspected, Place, inspect_object_within, nearest_failures};
use mpao::io::format;
use mpao::io::reports::{FailureCase, FailuresIndex, ObjectError, ReviewedObject};
use mpao::io::{write_atomic, write_json};
use mpao::pipeline::{Dataset, Decode, Item, SceneCache};
use mpao::record::{Sink, send_recording, write_recording};
use mpao::split::Splits;
use mpao::{Error, Result};
use std::path::{Path, PathBuf};

#[derive(clap::Args, Debug)]
pub struct Args {
    /// Dataset folder (or its dataset.json).
    #[arg(long)]
    dataset: PathBuf,
    /// Split reviewed.
    #[arg(long, default_value = "all")]
    split: Splits,
    /// Folder of the recordings (one per object) and their index.md / index.json.
    #[arg(long)]
    out: PathBuf,
    /// Also stream each new object's recording live (--connect [URL] or --spawn).
    #[command(flatten)]
    live: ViewerArgs,
    /// Seconds one object may take to label: one past it is recorded in the index's errors and
    /// the review goes on.
    #[arg(long, default_value_t = 300.0, value_parser = super::positive_seconds)]
    item_timeout: f64,
    #[command(flatten)]
    decode: DecodeArgs,
}

impl Args {
    pub fn config(self) -> Result<Config> {
        let live = self.live.sink()?;
        Ok(Config {
            dataset: self.dataset,
            split: self.split,
            out: self.out,
            live,
            item_timeout: std::time::Duration::from_secs_f64(self.item_timeout),
            decode: self.decode.config()?,
        })
    }
}

pub struct Config {
    pub dataset: PathBuf,
    pub split: Splits,
    pub out: PathBuf,
    /// A viewer to stream each new object's recording to, beside its file.
    pub live: Option<Sink>,
    /// Time one object may take to label.
    pub item_timeout: std::time::Duration,
    pub decode: Decode,
}

pub fn run(c: &Config) -> Result<Exit> {
    let d = &c.decode;
    let out = &c.out;
    let ds = Dataset::open(&c.dataset)?;
    let robots = d.robots()?;
    let work = ds.objects(c.split)?;
    std::fs::create_dir_all(out).map_err(|e| Error::io(out, e))?;
    let bar = object_progress(work.len());
    let mut index: Vec<ReviewedObject> = Vec::new();
    let mut errors = Vec::new();
    let mut scenes = SceneCache::new(d.up);
    let mut reused = 0;
    // A viewer that goes away stops the run (the index of what is done is still written).
    let mut live_failed = None;
    for item in work {
        let (s, o) = (item.scene, item.object);
        let stem = Path::new(o).file_stem().and_then(|x| x.to_str()).unwrap_or("object").to_string();
        let file = out.join(format!("{stem}.rrd"));
        let meta = out.join(format!(".{stem}.json"));
        bar.set_message(stem.clone());
        if file.is_file()
            && let Some(v) =
                std::fs::read_to_string(&meta).ok().and_then(|t| serde_json::from_str::<ReviewedObject>(&t).ok())
        {
            index.push(v);
            reused += 1;
            bar.inc(1);
            continue;
        }
        let r = (|| -> Result<ReviewedObject> {
            let x = review(&ds, &mut scenes, item, &robots, d, c.item_timeout)?;
            let tabs = case_tabs(&x, &robots, d);
            write_recording(&file, &x.obj.id, &tabs)?;
            if let Some(live) = &c.live {
                live_failed = send_recording(live, &x.obj.id, &tabs).err();
            }
            let feasible = x.labels.iter().filter(|l| l.success).count();
            let cases = x
                .plans
                .iter()
                .map(|p| FailureCase {
                    candidate: p.candidate.index,
                    reason: p.outcome.failure.as_ref().map(|f| f.reason().name().to_string()),
                    failure: p.outcome.failure.clone(),
                    progress: p.outcome.progress,
                })
                .collect();
            let v = ReviewedObject {
                object: x.obj.id.clone(),
                scene: s.name.clone(),
                articulation: x.obj.articulation.name().to_string(),
                feasible_candidates: feasible,
                no_feasible_candidate: feasible == 0,
                cases,
                file: file.file_name().map(|n| n.to_string_lossy().into_owned()),
            };
            write_json(&meta, &v)?;
            Ok(v)
        })();
        match r {
            Ok(v) => index.push(v),
            Err(e) => {
                bar.println(format!("error: {e}"));
                errors.push(ObjectError { object: o.to_string(), scene: s.name.clone(), error: e.to_string() });
            }
        }
        bar.inc(1);
        if live_failed.is_some() {
            break;
        }
    }
    bar.finish_and_clear();
    write_index(c, &index, &errors)?;
    println!(
        "{} objects reviewed ({reused} already done, reused), {} errors -> {}",
        index.len(),
        errors.len(),
        out.join("index.md").display()
    );
    if let Some(e) = live_failed {
        return Err(e);
    }
    Ok(if errors.is_empty() { Exit::Ok } else { Exit::BadInput })
}

/// One object labelled, with its 3 failed candidates nearest to success decoded.
fn review<'s>(
    ds: &Dataset,
    scenes: &'s mut SceneCache,
    item: Item,
    robots: &[RobotAtHeight],
    d: &Decode,
    limit: std::time::Duration,
) -> Result<Inspected<'s>> {
    let obj = ds.load_object(item)?;
    let sc = scenes.scene(ds, item.scene)?;
    let mesh = ds.mesh_path(item.scene);
    let mut x = inspect_object_within(obj, sc, robots, d, &|l| nearest_failures(l, 3), Some(limit))
        .map_err(|e| e.in_file(&mesh))?;
    x.environment = mpao::io::environment::load_environment(&mesh)?;
    Ok(x)
}

/// A tab per reviewed case.
fn case_tabs<'a>(x: &'a Inspected, robots: &'a [RobotAtHeight], d: &'a Decode) -> Vec<mpao::record::Tab<'a>> {
    x.plans
        .iter()
        .enumerate()
        .map(|(k, p)| {
            let title =
                format!("{} — case {}: candidate {} ({})", x.obj.id, k + 1, p.candidate.index, p.outcome.reason_name());
            let place = Place { name: Some(format!("case {}", k + 1)), prefix: format!("case{}/", k + 1), title };
            x.tab(k, place, robots, d, None)
        })
        .collect()
}

/// `index.md` (a table of the cases, then the objects that failed) and `index.json`.
fn write_index(c: &Config, index: &[ReviewedObject], errors: &[ObjectError]) -> Result<()> {
    let out = &c.out;
    let mut md = String::from(
        "# Failure cases\n\n| object | type | feasible candidates | case | candidate | reason | progress | file |\n|---|---|---|---|---|---|---|---|\n",
    );
    for v in index {
        for (k, c) in v.cases.iter().enumerate() {
            md.push_str(&format!(
                "| {} | {} | {} | {} | {} | {} | {:.2} | {} |\n",
                v.object,
                v.articulation,
                v.feasible_candidates,
                k + 1,
                c.candidate,
                c.reason.as_deref().unwrap_or(""),
                c.progress,
                v.file.as_deref().unwrap_or("")
            ));
        }
    }
    if !errors.is_empty() {
        md.push_str("\n## Objects that could not be processed\n\n");
        for e in errors {
            md.push_str(&format!("- {}: {}\n", e.object, e.error));
        }
    }
    write_atomic(&out.join("index.md"), md.as_bytes())?;
    let file = FailuresIndex { split: c.split.to_string(), objects: index.to_vec(), errors: errors.to_vec() };
    format::write(&out.join("index.json"), &file)
}
