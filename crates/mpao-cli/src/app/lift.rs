//! `mpao lift`: one 2D annotation (face polygon + handle line on an image) lifted to an
//! `mpao.object` file with the image's camera and depth (`mpao::lift` documents the steps).

use mpao::Exit;
use mpao::io::annotation::{load_annotation, load_view_depth};
use mpao::io::object::to_file;
use mpao::io::write_json;
use mpao::{Error, Result};
use std::path::PathBuf;

/// The command's flags; they need no check beyond clap's, so they are its config.
#[derive(clap::Args, Debug)]
pub struct Config {
    /// The camera: a `mpao.views` file (`mpao render`; view --view-index) or one camera object.
    #[arg(long)]
    pub view: PathBuf,
    /// Which view of the --view file (`--index` is its old name).
    #[arg(long = "view-index", alias = "index", value_name = "VIEW_INDEX", default_value_t = 0)]
    pub index: usize,
    /// Depth image (.npy, float32 metres, rows × columns); default: the one the view names.
    #[arg(long)]
    pub depth: Option<PathBuf>,
    /// The 2D annotation (`mpao.annotation`: face polygon and handle line).
    #[arg(long)]
    pub annotation: PathBuf,
    /// The lifted object file to write (`mpao.object`).
    #[arg(long)]
    pub out: PathBuf,
    /// The lift's report (fit residual, reprojection errors) as JSON.
    #[arg(long)]
    pub report: Option<PathBuf>,
}

pub fn run(c: &Config) -> Result<Exit> {
    let (cam, depth) = load_view_depth(&c.view, c.index, c.depth.as_deref())?;
    let a = load_annotation(&c.annotation)?;
    if (a.width, a.height) != (cam.width, cam.height) {
        return Err(Error::invalid(
            &c.annotation,
            "width",
            format!("annotated on {} × {} px, the camera is {} × {}", a.width, a.height, cam.width, cam.height),
        ));
    }
    let (obj, report) = mpao::lift::lift(&cam, &depth, &a.part).map_err(|e| e.in_file(&c.annotation))?;
    if let Some(r) = &c.report {
        write_json(r, &report)?;
    }
    if let Some(why) = report.refused {
        eprintln!("error: {}: lift refused, {why}; nothing written to {}", c.annotation.display(), c.out.display());
        return Ok(Exit::Refused);
    }
    // What lift made must pass the object format's own validation.
    let file = to_file(&obj);
    mpao::io::object::validate(&file, &c.out)?;
    write_json(&c.out, &file)?;
    println!(
        "{} ({}{}): face {:.3} × {:.3} m, plane fit {:.1} mm RMS over {} of {} pixels, reprojection corners {:.2} px, handle {:.2} px -> {}",
        obj.id,
        obj.articulation.name(),
        if report.guessed_type { ", guessed" } else { "" },
        obj.width(),
        obj.height(),
        report.fit_residual * 1e3,
        report.inliers,
        report.face_pixels,
        report.corner_reprojection,
        report.handle_reprojection,
        c.out.display()
    );
    Ok(Exit::Ok)
}
