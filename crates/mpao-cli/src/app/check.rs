//! `mpao check`: annotation quality checks of one object in its scene (exit 4 when one fails).

use mpao::io::scene_mesh::Up;
use mpao::{Exit, Result};
use serde_json::json;
use std::path::PathBuf;

/// The command's flags; they need no check beyond clap's, so they are its config.
#[derive(clap::Args, Debug)]
pub struct Config {
    /// Scene mesh (OBJ, STL, GLB/glTF).
    #[arg(long)]
    pub scene: PathBuf,
    /// Object JSON (mpao.object).
    #[arg(long)]
    pub object: PathBuf,
    /// Up axis of the scene file (y for HM3D / Habitat / glTF sources).
    #[arg(long, default_value = "z")]
    pub up: Up,
    /// Print the checks as JSON instead of a table.
    #[arg(long)]
    pub json: bool,
    /// A view of the object (`mpao.views` file, view --view-index, or one camera): adds the
    /// checks against its depth image (face plane fit, corners on the depth surface).
    #[arg(long)]
    pub view: Option<PathBuf>,
    /// Which view of the --view file (`--index` is its old name).
    #[arg(long = "view-index", alias = "index", value_name = "VIEW_INDEX", default_value_t = 0, requires = "view")]
    pub index: usize,
    /// The view's depth image (default: the one the view names).
    #[arg(long, requires = "view")]
    pub depth: Option<PathBuf>,
    /// The 2D annotation the object was lifted from: adds the reprojection checks.
    #[arg(long, requires = "view")]
    pub annotation: Option<PathBuf>,
}

pub fn run(c: &Config) -> Result<Exit> {
    let (scene_path, object_path, up, json) = (&c.scene, &c.object, c.up, c.json);
    use mpao::quality::{Verdict, check_object, overall};
    let obj = mpao::io::object::load_object(object_path)?;
    let (scene, rep) = mpao::io::scene_mesh::load_scene(scene_path, up)?;
    let static_scene = scene.without_part(&obj).map_err(|e| e.in_file(scene_path))?;
    let mut checks = check_object(&obj, &scene, &static_scene);
    if let Some(view) = &c.view {
        let (cam, depth) = mpao::io::annotation::load_view_depth(view, c.index, c.depth.as_deref())?;
        let ann = c.annotation.as_deref().map(mpao::io::annotation::load_annotation).transpose()?;
        checks.extend(mpao::quality::check_lifted(&obj, &cam, &depth, ann.as_ref().map(|a| &a.part)));
    }
    let verdict = overall(&checks);
    if json {
        let o = json!({
            "object": obj.id,
            "scene": scene_path.display().to_string(),
            "verdict": verdict,
            "degenerate_triangles_dropped": rep.degenerate_triangles_dropped,
            "checks": checks,
        });
        println!("{}", serde_json::to_string_pretty(&o).expect("json"));
    } else {
        println!("{} ({}, {}) in {}", obj.id, obj.category.name(), obj.articulation.name(), scene_path.display());
        println!("{:<20} {:>10} {:<8} {:<7} {:<34} detail", "check", "value", "unit", "verdict", "threshold");
        for c in &checks {
            let v = match c.verdict {
                Verdict::Pass => "pass",
                Verdict::Warn => "WARN",
                Verdict::Fail => "FAIL",
            };
            println!("{:<20} {:>10.4} {:<8} {:<7} {:<34} {}", c.name, c.value, c.unit, v, c.threshold, c.detail);
        }
        println!("overall: {verdict:?}");
    }
    Ok(if verdict == Verdict::Fail { Exit::CheckFailed } else { Exit::Ok })
}
