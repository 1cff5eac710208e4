//! `mpao render`: RGB-D views of one object in its scene (closed part in place) with the
//! paper's marker, and the list of views with their cameras (`mpao.views` v1).

use mpao::Exit;
use mpao::io::annotation::{ViewsFile, write_view_images};
use mpao::io::object::load_object;
use mpao::io::scene_mesh::{Up, load_scene};
use mpao::io::write_json;
use mpao::render::render_view;
use mpao::{Error, Result};
use std::path::PathBuf;
use std::time::Instant;

/// The command's flags; they need no check beyond clap's, so they are its config.
#[derive(clap::Args, Debug)]
pub struct Config {
    /// Scene mesh (OBJ, STL, GLB/glTF).
    #[arg(long)]
    pub scene: PathBuf,
    /// Object file (`mpao.object`).
    #[arg(long)]
    pub object: PathBuf,
    /// Folder of the views (PNG, depth .npy, views.json).
    #[arg(long)]
    pub out: PathBuf,
    /// Image width and height (pixels).
    #[arg(long, default_value_t = mpao::render::DEFAULT_SIZE, value_parser = clap::builder::RangedU64ValueParser::<u32>::new().range(8..=4096))]
    pub size: u32,
    /// Views: the first straight in front of the handle, the others jittered (seeded).
    #[arg(long, default_value_t = 1, value_parser = clap::builder::RangedU64ValueParser::<usize>::new().range(1..=1000))]
    pub views: usize,
    /// Seed of the cameras (views after the first).
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Up axis of the scene file.
    #[arg(long, default_value = "z")]
    pub up: Up,
}

pub fn run(c: &Config) -> Result<Exit> {
    let obj = load_object(&c.object)?;
    let (scene, _) = load_scene(&c.scene, c.up)?;
    std::fs::create_dir_all(&c.out).map_err(|e| Error::io(&c.out, e))?;
    let mut list = Vec::new();
    let t = Instant::now();
    for k in 0..c.views {
        let (spec, v) = render_view(&scene, &obj, k, c.seed, c.size);
        list.push(write_view_images(&c.out, &format!("{}_view{k}", obj.id), k, Some(&spec), &v)?);
        if v.marker.is_none() {
            eprintln!("warning: view {k}: the handle is outside the image (no marker)");
        }
    }
    let secs = t.elapsed().as_secs_f64();
    let index = c.out.join(format!("{}.views.json", obj.id));
    let file = ViewsFile {
        object: Some(obj.id.clone()),
        scene: Some(obj.scene.clone()),
        seed: Some(c.seed),
        ..ViewsFile::new(list)
    };
    write_json(&index, &file)?;
    println!("{}: {} views of {}×{} in {:.2} s -> {}", obj.id, c.views, c.size, c.size, secs, index.display());
    Ok(Exit::Ok)
}
