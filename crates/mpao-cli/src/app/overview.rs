//! `mpao overview`: a whole dataset in one recording — every scene side by side, each object
//! coloured by its state (solved / unsolved / unlabelled; red: a quality check failed), bar
//! charts per articulation type, and the table of quality-check failures — so annotation
//! problems can be found at dataset scale.

use mpao::Exit;
use mpao::args::LiveArgs;
use mpao::io::dataset::load_manifest;
use mpao::io::labels::{find_labels, read_summary};
use mpao::io::object::load_object;
use mpao::io::scene_mesh::{Up, load_scene};
use mpao::object::ArticulatedObject;
use mpao::record::{ObjectState, OverviewObject, OverviewScene, Sink, send_overview};
use mpao::scene::Scene;
use mpao::split::Splits;
use mpao::{Error, Result};
use std::collections::BTreeMap;
use std::io::Write;
use std::path::PathBuf;
use std::time::Instant;

#[derive(clap::Args, Debug)]
pub struct Args {
    /// Dataset folder (or its dataset.json).
    #[arg(long)]
    dataset: PathBuf,
    /// Split shown (the other scenes are left out).
    #[arg(long, default_value = "all")]
    split: Splits,
    /// Labels folder of the dataset (`label --dataset`): objects solved or not.
    #[arg(long)]
    labels: Option<PathBuf>,
    /// The recording file (or stream it live: --connect, --spawn, --stdout).
    #[arg(short, long, visible_aliases = ["recording", "save"])]
    out: Option<PathBuf>,
    #[command(flatten)]
    live: LiveArgs,
    /// Up axis of the scene files.
    #[arg(long, default_value = "z")]
    up: Up,
}

impl Args {
    pub fn config(self) -> Result<Config> {
        let sink = self.live.required(self.out, "overview")?;
        Ok(Config { dataset: self.dataset, split: self.split, labels: self.labels, sink, up: self.up })
    }
}

pub struct Config {
    pub dataset: PathBuf,
    pub split: Splits,
    pub labels: Option<PathBuf>,
    pub sink: Sink,
    pub up: Up,
}

pub fn run(c: &Config) -> Result<Exit> {
    let t = Instant::now();
    let (m, root) = load_manifest(&c.dataset)?;
    let entries: Vec<_> = m.scenes_of(c.split).collect();
    if entries.is_empty() {
        return Err(Error::mismatch(format!("split '{}' of {} has no scenes", c.split, c.dataset.display())));
    }
    let mut say = super::report_stream(&c.sink);
    // Load what can be loaded; a bad scene or object is reported and left out.
    let mut loaded: Vec<(String, Scene, Vec<ArticulatedObject>)> = Vec::new();
    let mut failed = 0;
    for s in &entries {
        let one = (|| -> Result<(Scene, Vec<ArticulatedObject>)> {
            let (scene, _) = load_scene(&root.join(&s.mesh), s.up.unwrap_or(c.up))?;
            let objects = s.objects.iter().map(|o| load_object(&root.join(o))).collect::<Result<Vec<_>>>()?;
            Ok((scene, objects))
        })();
        match one {
            Ok((scene, objects)) => loaded.push((s.name.clone(), scene, objects)),
            Err(e) => {
                let _ = writeln!(say, "error: scene {}: {e}", s.name);
                failed += 1;
            }
        }
    }
    // Scenes on a square-ish grid of cells as large as the largest scene, 1 m apart.
    let extent = |sc: &Scene| sc.mesh.bounds().map(|(lo, hi)| [hi[0] - lo[0], hi[1] - lo[1]]).unwrap_or([0.0, 0.0]);
    let cell = loaded.iter().fold([0.0f32; 2], |a, (_, sc, _)| {
        let e = extent(sc);
        [a[0].max(e[0]), a[1].max(e[1])]
    });
    let per_row = (loaded.len() as f64).sqrt().ceil().max(1.0) as usize;
    let mut scenes = Vec::new();
    for (k, (name, sc, objects)) in loaded.iter().enumerate() {
        let (lo, _) = sc.mesh.bounds().unwrap_or(([0.0; 3], [0.0; 3]));
        let offset = [
            (k % per_row) as f64 * (cell[0] as f64 + 1.0) - lo[0] as f64,
            (k / per_row) as f64 * (cell[1] as f64 + 1.0) - lo[1] as f64,
            0.0,
        ];
        let rel: BTreeMap<&str, &String> = entries
            .iter()
            .find(|s| s.name == *name)
            .map(|s| s.objects.iter().map(|o| (stem(o), o)).collect())
            .unwrap_or_default();
        let mut objs = Vec::new();
        for obj in objects {
            let checks = match sc.without_part(obj) {
                Ok(stat) => mpao::quality::check_object(obj, sc, &stat),
                Err(e) => {
                    let _ = writeln!(say, "error: {}: scene without the part: {e}", obj.id);
                    Vec::new()
                }
            };
            let mut reasons = BTreeMap::new();
            let mut state = ObjectState::Unlabelled;
            if let (Some(dir), Some(o)) = (&c.labels, rel.get(obj.id.as_str()))
                && let Some(path) = find_labels(dir, name, o)
            {
                match read_summary(&path) {
                    Ok(sum) => {
                        for r in sum.reasons {
                            *reasons.entry(r).or_insert(0) += 1;
                        }
                        state =
                            if reasons.contains_key("success") { ObjectState::Solved } else { ObjectState::Unsolved };
                    }
                    Err(e) => {
                        let _ = writeln!(say, "error: {e}");
                    }
                }
            }
            objs.push(OverviewObject { obj, state, checks, reasons });
        }
        scenes.push(OverviewScene { name: name.clone(), mesh: &sc.mesh, offset, objects: objs });
    }
    let size = send_overview(&c.sink, "mpao-overview", &scenes)?;
    let all: Vec<&OverviewObject> = scenes.iter().flat_map(|s| &s.objects).collect();
    let n = |st: ObjectState| all.iter().filter(|o| o.state == st).count();
    let _ = writeln!(
        say,
        "{} scenes, {} objects: {} solved, {} unsolved, {} unlabelled, {} with a failed quality check; {} in {:.1} s",
        scenes.len(),
        all.len(),
        n(ObjectState::Solved),
        n(ObjectState::Unsolved),
        n(ObjectState::Unlabelled),
        all.iter().filter(|o| o.quality_failed()).count(),
        super::sent(&c.sink, size),
        t.elapsed().as_secs_f64()
    );
    Ok(if failed > 0 { Exit::BadInput } else { Exit::Ok })
}

/// An object's id from its file path (`objects/kitchen_000_02_drawer.json` → `kitchen_000_02_drawer`).
fn stem(rel: &str) -> &str {
    let name = rel.rsplit('/').next().unwrap_or(rel);
    name.strip_suffix(".json").unwrap_or(name)
}
