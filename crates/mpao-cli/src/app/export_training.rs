//! `mpao export-training`: per object of a split, rendered views as input tensors and the labels
//! as a target tensor, `.npy` files with a manifest (`mpao.training` v1).
//!
//! Input, per view: float32 4 × S × S, channels R, G, B (0–1, the rendered image with the
//! marker) and depth (metres / `DEPTH_SCALE`, clipped to 0–1; 0 = no surface). Target, per
//! object: float32 (heights × arms) × rows × cols = 40 × 11 × 16, 1 = feasible, in candidate
//! index order (channel = height · arms + arm).
//!
//! With `--trajectories N`, also what the imitation baseline (`train/imitation.py`) learns
//! from: per view the 10 waypoints in that view's camera frame (float32 10 × 9,
//! `search::imitation::waypoint_tensor`), and per object up to N of its feasible plans (float32
//! M × (3 + 10 · dof): base grid row and column, column height in m, the configurations at the 10
//! waypoints), decoded again from the labels' feasible candidates — evenly spread over them in
//! index order, so every base and height they cover is represented.

use super::object_progress;
use mpao::Exit;
use mpao::args::DecodeArgs;
use mpao::io::format;
use mpao::io::labels::{find_labels, read_labels};
use mpao::io::npy::write_npy_f32;
use mpao::io::reports::{SkippedObject, TensorInfo, TrainingData, TrainingEntry};
use mpao::pipeline::{Dataset, SceneCache, check_labels_present};
use mpao::render::{DEPTH_SCALE, input_tensor, render_view};
use mpao::search::imitation::waypoint_tensor;
use mpao::split::Splits;
use mpao::{Error, Result};
use std::path::PathBuf;

/// The command's flags; they need no check beyond clap's, so they are its config.
#[derive(clap::Args, Debug)]
pub struct Config {
    /// Dataset folder (or its dataset.json).
    #[arg(long)]
    pub dataset: PathBuf,
    /// Labels folder of the dataset (`label --dataset`).
    #[arg(long)]
    pub labels: PathBuf,
    /// Split exported.
    #[arg(long, default_value = "train")]
    pub split: Splits,
    /// Views rendered per object.
    #[arg(long, default_value_t = 4, value_parser = clap::builder::RangedU64ValueParser::<usize>::new().range(1..=1000))]
    pub views: usize,
    /// Side of each view's square image (px).
    #[arg(long, default_value_t = mpao::render::DEFAULT_SIZE, value_parser = clap::builder::RangedU64ValueParser::<u32>::new().range(8..=4096))]
    pub size: u32,
    /// Seed of the views' cameras.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Folder of the training tensors (.npy) and their manifest.
    #[arg(long)]
    pub out: PathBuf,
    /// Also export up to N feasible plans per object and the waypoints per view (the imitation
    /// baseline's training data); 0: none.
    #[arg(long, default_value_t = 0)]
    pub trajectories: usize,
    /// How the labels were made (for `--trajectories`, which decodes their feasible candidates).
    #[command(flatten)]
    pub decode: DecodeArgs,
}

/// Up to `n` of `feasible` (candidate indices, in order), evenly spread.
fn spread(feasible: &[usize], n: usize) -> Vec<usize> {
    if feasible.len() <= n {
        return feasible.to_vec();
    }
    (0..n).map(|k| feasible[k * feasible.len() / n]).collect()
}

pub fn run(c: &Config) -> Result<Exit> {
    let d = c.decode.config()?;
    let robots = if c.trajectories > 0 { d.robots()? } else { Vec::new() };
    let ds = Dataset::open(&c.dataset)?;
    let work = ds.objects(c.split)?;
    check_labels_present(&c.labels, &work)?;
    let mut scenes = SceneCache::new(d.up);
    let mut entries = Vec::new();
    let mut failed = Vec::new();
    let bar = object_progress(work.len());
    let mut shape: Option<[u64; 3]> = None;
    for &item in &work {
        let (s, o) = (item.scene, item.object);
        bar.set_message(o.to_string());
        let one = (|| -> Result<Vec<TrainingEntry>> {
            let path = find_labels(&c.labels, &s.name, o)
                .ok_or_else(|| Error::mismatch(format!("no labels of {o} in {}", c.labels.display())))?;
            let l = read_labels(&path)?;
            if l.grasps != 1 {
                return Err(Error::invalid(
                    &path,
                    "grasps",
                    format!(
                        "labels of {} grasps per handle: the training targets are Θ's with the paper's grasp (label with --grasps 1)",
                        l.grasps
                    ),
                ));
            }
            let (hs, arms) = (l.grid.heights.len() * l.arm_configs.len(), l.grid.rows as u64);
            let sh = [hs as u64, arms, l.grid.cols as u64];
            if *shape.get_or_insert(sh) != sh {
                return Err(Error::invalid(&path, "grid", "labels of this split were made with different grids"));
            }
            let (obj, scene, stat) = scenes.prepare(&ds, item)?;
            let target: Vec<f32> = l.candidates.iter().map(|c| c.outcome.success as u8 as f32).collect();
            let label_rel = format!("labels/{}.npy", obj.id);
            write_npy_f32(&c.out.join(&label_rel), &sh, &target)?;
            // The imitation data: the object's feasible plans, and (below) its waypoints.
            let mut waypoints = None;
            let mut traj_rel = None;
            if c.trajectories > 0 {
                let obstacles = d.obstacles(scene, &stat, &obj)?;
                let checker = d.checker(&obj, &obstacles, &robots)?;
                let feasible: Vec<usize> =
                    l.candidates.iter().filter(|c| c.outcome.success).map(|c| c.index.index).collect();
                let mut rows = Vec::new();
                let mut m = 0u64;
                for i in spread(&feasible, c.trajectories) {
                    let plan = checker.decode_full(i);
                    if !plan.outcome.success || plan.waypoint_q.len() != checker.waypoints.len() {
                        return Err(Error::mismatch(format!(
                            "candidate {i} of {} is labelled feasible but decodes {} (were the labels made with other settings?)",
                            obj.id,
                            plan.outcome.reason_name()
                        )));
                    }
                    let cand = plan.candidate;
                    rows.extend([cand.row as f32, cand.col as f32, checker.grid.heights[cand.height] as f32]);
                    rows.extend(plan.waypoint_q.iter().flatten().map(|&v| v as f32));
                    m += 1;
                }
                let width = 3 + checker.waypoints.len() * robots[0].robot.kin.dof();
                let rel = format!("trajectories/{}.npy", obj.id);
                write_npy_f32(&c.out.join(&rel), &[m, width as u64], &rows)?;
                traj_rel = Some(rel);
                waypoints = Some(checker.waypoints.clone());
            }
            let mut out = Vec::new();
            for k in 0..c.views {
                let (_, v) = render_view(scene, &obj, k, c.seed, c.size);
                let rel = format!("inputs/{}_view{k}.npy", obj.id);
                write_npy_f32(&c.out.join(&rel), &[4, c.size as u64, c.size as u64], &input_tensor(&v))?;
                let mut e = TrainingEntry {
                    object: obj.id.clone(),
                    scene: s.name.clone(),
                    split: s.split,
                    articulation: obj.articulation.name().into(),
                    family: obj.articulation.family(),
                    view: k,
                    input: rel,
                    label: label_rel.clone(),
                    positives: l.successes,
                    marker_px: v.marker.map(|(u, v)| [u, v]),
                    waypoints: None,
                    trajectories: None,
                };
                if let Some(w) = &waypoints {
                    let wrel = format!("waypoints/{}_view{k}.npy", obj.id);
                    write_npy_f32(&c.out.join(&wrel), &[w.len() as u64, 9], &waypoint_tensor(&v.camera, w))?;
                    e.waypoints = Some(wrel);
                    e.trajectories = traj_rel.clone();
                }
                out.push(e);
            }
            Ok(out)
        })();
        match one {
            Ok(e) => entries.extend(e),
            Err(e) => {
                bar.println(format!("error: {o}: {e}"));
                failed.push(SkippedObject { object: o.to_string(), error: e.to_string() });
            }
        }
        bar.inc(1);
    }
    bar.finish_and_clear();
    let [a, r, cc] = shape.unwrap_or([0, 0, 0]);
    let f32 = |shape: Option<Vec<u64>>, meaning: &str| TensorInfo {
        shape,
        dtype: "float32".into(),
        meaning: Some(meaning.into()),
        ..Default::default()
    };
    let (n_entries, n_failed) = (entries.len(), failed.len());
    let file = TrainingData {
        dataset: c.dataset.display().to_string(),
        labels: c.labels.display().to_string(),
        split: c.split.to_string(),
        views: c.views,
        size: c.size,
        seed: c.seed,
        trajectories: c.trajectories,
        input: TensorInfo {
            shape: Some(vec![4, c.size as u64, c.size as u64]),
            dtype: "float32".into(),
            channels: Some(["r", "g", "b", "depth"].map(String::from).to_vec()),
            normalisation: Some(format!("rgb / 255; depth_m / {DEPTH_SCALE} clipped to [0, 1], 0 = no surface")),
            meaning: None,
        },
        label: f32(Some(vec![a, r, cc]), "1 = feasible candidate; channel = height * arms + arm"),
        waypoints: f32(
            Some(vec![10, 9]),
            "per view: each waypoint in the camera frame, position (m) then the first two columns of its rotation",
        ),
        trajectory: f32(
            None,
            "per object, M x (3 + 10 * dof): base grid row, column (fractional), column height (m), the configurations at the 10 waypoints (rad)",
        ),
        entries,
        failed,
    };
    format::write(&c.out.join("manifest.json"), &file)?;
    println!("{n_entries} inputs of {} objects -> {} ({n_failed} failed)", work.len() - n_failed, c.out.display());
    Ok(if n_failed == 0 { Exit::Ok } else { Exit::BadInput })
}
