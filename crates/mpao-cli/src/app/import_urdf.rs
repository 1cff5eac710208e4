//! `mpao import-urdf`: an articulated environment described as URDF (a lab kitchen, a
//! simulator export) → a one-scene `mpao.dataset` every command reads: the scene at the joints'
//! zero positions, one `mpao.object` (v2, with the part's own meshes) per movable joint whose
//! moving links carry a handle, and `import.json` listing what was imported and everything left
//! out with its reason.

use mpao::Exit;
use mpao::args::Floats;
use mpao::environment::Size;
use mpao::importer::{Outcome, Request, import_path};
use mpao::io::format;
use mpao::io::reports::{BatchInput, ImportBatch};
use mpao::math::Pose;
use mpao::split::Split;
use mpao::{Error, Result};
use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::time::Instant;

use mpao::importer::DEFAULT_HANDLE_PATTERN;

/// `--item-timeout` of a batch, s.
const DEFAULT_ITEM_TIMEOUT_S: u64 = 300;

#[derive(clap::Args, Debug)]
pub struct Args {
    /// The environment's URDF (xacro expanded), or a PartNet-Mobility object folder (with its
    /// mobility.urdf, semantics.txt, mobility_v2.json, meta.json); several make one dataset of
    /// a scene each (an input that fails is recorded in import.json and the others go on).
    #[arg(required = true, num_args = 1..)]
    urdf: Vec<PathBuf>,
    /// Directory searched for package://NAME/... (repeatable; ROS_PACKAGE_PATH is searched after).
    #[arg(long = "package-path", value_name = "DIR")]
    package_path: Vec<PathBuf>,
    /// The link placed at --pose (default: the URDF's root).
    #[arg(long)]
    base_link: Option<String>,
    /// Where the base link stands (a PartNet-Mobility object: its bottom centre): x,y,z (m)
    /// and yaw (rad) about z.
    #[arg(long, value_name = "X,Y,Z,YAW", allow_hyphen_values = true)]
    pose: Option<Floats>,
    /// Links and visual elements whose name matches this regular expression are handles.
    #[arg(long, default_value = DEFAULT_HANDLE_PATTERN)]
    handle_pattern: String,
    /// World metres per URDF unit (default: 1, or for a PartNet-Mobility object the typical
    /// height of its category, see --height).
    #[arg(long, allow_hyphen_values = true, conflicts_with = "height")]
    scale: Option<f64>,
    /// Scale the object so that it stands this tall (m).
    #[arg(long, allow_hyphen_values = true)]
    height: Option<f64>,
    /// Leave out doors, drawers and lids that have no handle, instead of giving them a
    /// synthesized interaction point (the middle of the face's free edge).
    #[arg(long)]
    no_synthesized_handles: bool,
    /// Take glTF link meshes' coordinates as they are (default: glTF's y up turned to z up).
    #[arg(long)]
    gltf_keep_axes: bool,
    /// Scene name (default: the URDF's robot name; a PartNet-Mobility folder: partnet_<folder>).
    #[arg(long)]
    name: Option<String>,
    /// The split the scene is put in (an imported environment is usually evaluated, not trained on).
    #[arg(long, value_enum, default_value = "test")]
    split: Split,
    /// Seconds one input may take (default: 300 with several inputs, no limit with one): one
    /// past it is recorded in import.json and the batch goes on (a lab kitchen takes ~1 s).
    #[arg(long, value_parser = super::positive_seconds)]
    item_timeout: Option<f64>,
    /// Folder of the one-scene dataset and import.json.
    #[arg(long)]
    out: PathBuf,
}

impl Args {
    pub fn config(self) -> Result<Config> {
        if self.handle_pattern.is_empty() {
            return Err(Error::flag("--handle-pattern: give a pattern (an empty one matches every link)"));
        }
        let handle = regex::Regex::new(&self.handle_pattern)
            .map_err(|e| Error::flag(format!("--handle-pattern '{}': {e}", self.handle_pattern)))?;
        let pose = match self.pose.map(|p| p.0) {
            None => None,
            Some(v) if v.len() == 4 => Some(Pose::from_parts(
                nalgebra::Translation3::new(v[0], v[1], v[2]),
                nalgebra::UnitQuaternion::from_axis_angle(&nalgebra::Vector3::z_axis(), v[3]),
            )),
            Some(v) => return Err(Error::flag(format!("--pose: expected x,y,z,yaw (4 values), got {}", v.len()))),
        };
        for (flag, v) in [("--scale", self.scale), ("--height", self.height)] {
            if let Some(x) = v
                && !(x.is_finite() && x > 0.0)
            {
                return Err(Error::flag(format!("{flag} {x}: must be a positive number")));
            }
        }
        if self.name.is_some() && self.urdf.len() > 1 {
            return Err(Error::flag("--name names one scene: give it with one input"));
        }
        if let Some(n) = &self.name
            && (n.is_empty() || n.contains(['/', '\\']))
        {
            return Err(Error::flag(format!("--name '{n}': a scene name is a plain file name")));
        }
        let size = match (self.scale, self.height) {
            (Some(s), _) => Some(Size::Scale(s)),
            (_, Some(h)) => Some(Size::Height(h)),
            _ => None,
        };
        let time_limit = match (self.item_timeout, self.urdf.len()) {
            (Some(t), _) => Some(std::time::Duration::from_secs_f64(t)),
            (None, 1) => None,
            (None, _) => Some(std::time::Duration::from_secs(DEFAULT_ITEM_TIMEOUT_S)),
        };
        let request = |path: PathBuf| Request {
            path,
            package_paths: self.package_path.clone(),
            base_link: self.base_link.clone(),
            pose,
            handle: handle.clone(),
            size,
            synthesize_handles: !self.no_synthesized_handles,
            gltf_keep_axes: self.gltf_keep_axes,
            name: self.name.clone(),
            time_limit,
        };
        let requests = self.urdf.iter().cloned().map(request).collect();
        Ok(Config { requests, split: self.split, out: self.out })
    }
}

/// What to import (the library's request) and where the dataset goes.
pub struct Config {
    /// One per input, the same options.
    pub requests: Vec<Request>,
    pub split: Split,
    pub out: PathBuf,
}

pub fn run(c: &Config) -> Result<Exit> {
    match c.requests.as_slice() {
        [one] => {
            let entry = import_one(import_path(one)?, one, c.split, &c.out, &c.out.join("import.json"))?;
            let Some(entry) = entry else { return Ok(Exit::BadInput) };
            mpao::io::dataset::write_manifest(
                &c.out,
                &format!("mpao import-urdf {}", one.path.display()),
                vec![entry],
            )?;
            Ok(Exit::Ok)
        }
        many => run_many(many, c.split, &c.out),
    }
}

/// Several inputs as one dataset, a scene each: each input's report in `OUT/import/<scene>.json`,
/// `OUT/import.json` listing them all with what became of each (an input that fails or brings
/// nothing importable is recorded there and the others go on), the manifest last.
fn run_many(requests: &[Request], split: Split, out: &Path) -> Result<Exit> {
    let mut entries = Vec::new();
    let mut inputs = Vec::new();
    let mut taken = BTreeSet::new();
    for r in requests {
        let input = r.path.display().to_string();
        let result = (|| -> Result<(String, Option<mpao::io::dataset::SceneEntry>)> {
            let mut o = import_path(r)?;
            if taken.contains(&o.scene) {
                // Two inputs of one name (two robots called the same): the later one numbered.
                let name = (2..).map(|k| format!("{}_{k}", o.scene)).find(|n| !taken.contains(n)).expect("a free name");
                o = import_path(&Request { name: Some(name), ..r.clone() })?;
            }
            taken.insert(o.scene.clone());
            let scene = o.scene.clone();
            let report = out.join("import").join(format!("{scene}.json"));
            Ok((scene, import_one(o, r, split, out, &report)?))
        })();
        match result {
            Ok((scene, Some(entry))) => {
                inputs
                    .push(BatchInput { objects: Some(entry.objects.len()), ..batch_input(input, Some(&scene), None) });
                entries.push(entry);
            }
            Ok((scene, None)) => inputs.push(BatchInput {
                objects: Some(0),
                ..batch_input(input, Some(&scene), Some("nothing importable".into()))
            }),
            Err(e) => {
                eprintln!("error: {e} (left out)");
                inputs.push(batch_input(input, None, Some(e.to_string())));
            }
        }
    }
    let failed = inputs.iter().filter(|i| i.error.is_some()).count();
    format::write(&out.join("import.json"), &ImportBatch { inputs })?;
    let listed: Vec<String> = requests.iter().map(|r| r.path.display().to_string()).collect();
    mpao::io::dataset::write_manifest(out, &format!("mpao import-urdf {}", listed.join(" ")), entries)?;
    println!(
        "{} inputs: {} imported, {failed} failed or with nothing importable -> {}",
        requests.len(),
        requests.len() - failed,
        out.display()
    );
    Ok(if failed == 0 { Exit::Ok } else { Exit::BadInput })
}

/// A batch's entry of `input`: its scene and report when it was imported as one.
fn batch_input(input: String, scene: Option<&str>, error: Option<String>) -> BatchInput {
    BatchInput {
        input,
        scene: scene.map(String::from),
        report: scene.map(|s| format!("import/{s}.json")),
        objects: None,
        error,
    }
}

/// One input imported: its report written to `report_path`; when it has objects, its scene
/// written into `out` and its manifest entry returned.
fn import_one(
    o: Outcome,
    request: &Request,
    split: Split,
    out: &Path,
    report_path: &Path,
) -> Result<Option<mpao::io::dataset::SceneEntry>> {
    let t = Instant::now();
    let report = mpao::importer::report(&o, request, split);
    let Outcome { urdf, scene, loaded, imported, warnings, .. } = o;
    let model = &loaded.model;
    let objects: Vec<_> = imported.objects.iter().map(|o| o.object.clone()).collect();
    format::write(report_path, &report)?;
    for (what, why) in &loaded.skipped {
        eprintln!("warning: {what}: left out: {why}");
    }
    for w in warnings.iter().filter(|w| !loaded.warnings.contains(w)) {
        eprintln!("warning: {w}");
    }
    if objects.is_empty() {
        let why = if imported.handle_links == 0 && !request.synthesize_handles {
            format!("no link matches --handle-pattern '{}'", request.handle.as_str())
        } else {
            format!("every movable joint was left out ({:?})", report.skipped_per_reason)
        };
        eprintln!("error: {}: nothing importable: {why}; see {}", urdf.display(), report_path.display());
        return Ok(None);
    }
    let entry = mpao::io::dataset::write_scene_entry(out, &scene, split, &imported.scene, &objects)?;
    // The environment as a URDF at real size in the world, beside its scene: recordings draw
    // it link by link, other tools read it as it is.
    let world = mpao::environment::world_model(model, &imported.urdf_to_world, imported.scale);
    mpao::io::environment::write_environment(&out.join(&scene), &world, &imported.objects)?;
    let e = imported.extent;
    println!(
        "{}: {} links, {} movable joints: {} objects imported ({}), {} left out ({}); {:.2} × {:.2} × {:.2} m (scale {:.4}), {} scene triangles -> {} in {:.1} s",
        urdf.display(),
        report.links,
        report.movable_joints,
        objects.len(),
        report.objects_per_type.iter().map(|(k, v)| format!("{v} {k}")).collect::<Vec<_>>().join(", "),
        imported.skipped.len(),
        report.skipped_per_reason.iter().map(|(k, v)| format!("{v} {k}")).collect::<Vec<_>>().join(", "),
        e[0],
        e[1],
        e[2],
        imported.scale,
        report.scene_triangles,
        out.display(),
        t.elapsed().as_secs_f64()
    );
    Ok(Some(entry))
}
