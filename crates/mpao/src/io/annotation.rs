//! 2D annotations (`mpao.annotation` v1, the input of `mpao lift`) and cameras: one view entry
//! of a `mpao.views` file (`mpao render`) or a bare camera object with the same fields.

use crate::error::{Error, Result};
use crate::lift::Annotation2d;
use crate::render::Camera;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

pub const FORMAT: &str = "mpao.annotation";
pub const VERSION: u32 = 1;

impl crate::io::format::Format for AnnotationFile {
    const NAME: &'static str = FORMAT;
    const VERSION: u32 = VERSION;
    const HEADER_IN_TYPE: bool = true;
}

/// One annotated part of one image.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields)]
pub struct AnnotationFile {
    pub format: String,
    pub version: u32,
    /// The image clicked on (for the record; lifting uses the camera and depth).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub image: Option<String>,
    /// Image size (px) the coordinates refer to.
    pub width: u32,
    pub height: u32,
    #[serde(flatten)]
    pub part: Annotation2d,
    /// Where a detector (`mpao detect`) made the annotation: its scores and the model.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub detection: Option<DetectionInfo>,
}

/// A detected annotation's provenance.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields)]
pub struct DetectionInfo {
    /// The face centre's probability (0–1).
    pub score: f64,
    /// Probability that the paper's marker is on this part's handle.
    pub marked: f64,
    pub model: String,
}

pub fn load_annotation(path: &Path) -> Result<AnnotationFile> {
    let v: serde_json::Value = super::read_json(path)?;
    // Say which polygon is short (serde would only say "invalid length").
    for (key, n, what) in [("face", 4, "corners"), ("handle", 2, "ends")] {
        match v.get(key).and_then(|x| x.as_array()) {
            Some(list) if list.len() == n => {}
            Some(list) => {
                return Err(Error::invalid(path, key, format!("expected {n} {what}, got {}", list.len())));
            }
            None => return Err(Error::invalid(path, key, format!("missing: a list of {n} [x, y] {what}"))),
        }
    }
    let a: AnnotationFile = super::format::from_value(v, path)?;
    if a.width == 0 || a.height == 0 {
        return Err(Error::invalid(path, "width", "the image size must be positive"));
    }
    let pts = a.part.face.iter().chain(&a.part.handle);
    for (i, p) in pts.enumerate() {
        if !(p[0].is_finite() && p[1].is_finite()) {
            return Err(Error::invalid(path, if i < 4 { "face" } else { "handle" }, "coordinates must be finite"));
        }
    }
    Ok(a)
}

/// A camera as `mpao render` writes it (one entry of `views`): intrinsics in pixels and the
/// camera → world transform (OpenCV axes: x right, y down, z forward), row-major 4 × 4.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct CameraFile {
    pub width: u32,
    pub height: u32,
    pub fx: f64,
    pub fy: f64,
    pub cx: f64,
    pub cy: f64,
    pub camera_to_world: [[f64; 4]; 4],
    /// The view's depth image (.npy), relative to the file.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub depth: Option<String>,
    /// The view's colour image (PNG), relative to the file.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rgb: Option<String>,
    /// Where the marker was drawn in it (pixels), as `mpao render` writes it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub marker_px: Option<[f64; 2]>,
}

impl CameraFile {
    /// Checked: positive size and focal lengths, a rotation matrix (orthonormal, det 1 within
    /// 1e-4), last row 0 0 0 1.
    pub fn camera(&self, path: &Path) -> Result<Camera> {
        let m = &self.camera_to_world;
        let finite = m.iter().flatten().chain([&self.fx, &self.fy, &self.cx, &self.cy]).all(|v| v.is_finite());
        if !finite || self.width == 0 || self.height == 0 || self.fx <= 0.0 || self.fy <= 0.0 {
            return Err(Error::invalid(path, "camera", "size and focal lengths must be positive and finite"));
        }
        let pose = crate::math::pose_from_rows(m).ok_or_else(|| {
            Error::invalid(path, "camera_to_world", "not a rigid transform (rotation and translation)")
        })?;
        Ok(Camera { width: self.width, height: self.height, fx: self.fx, fy: self.fy, cx: self.cx, cy: self.cy, pose })
    }
}

/// `mpao.views`: a list of views (camera, colour and depth images), docs/formats.md.
pub const VIEWS_FORMAT: &str = "mpao.views";
pub const VIEWS_VERSION: u32 = 1;

impl crate::io::format::Format for ViewsFile {
    const NAME: &'static str = VIEWS_FORMAT;
    const VERSION: u32 = VIEWS_VERSION;
    const HEADER_IN_TYPE: bool = true;
}
/// The conventions every `mpao.views` file states.
pub const VIEWS_CONVENTIONS: &str = "camera x right, y down, z forward; camera_to_world row-major 4x4 (mpao's z-up frame); depth: float32 metres along the camera z axis, 0 = no surface; marker: red disc at the handle (lids: the tip)";

/// A `mpao.views` file, as `mpao render`, `import-scale --write-views` and the Python module
/// write it (`load_camera`, `load_image` read its entries back).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct ViewsFile {
    pub format: String,
    pub version: u32,
    /// The object the views were drawn of (`mpao render`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub object: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub scene: Option<String>,
    /// The seed views k ≥ 1 were drawn from.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub seed: Option<u64>,
    /// The release image the view re-renders (`import-scale --write-views`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub image: Option<String>,
    #[serde(default)]
    pub conventions: String,
    pub views: Vec<ViewEntry>,
}

impl ViewsFile {
    /// A file of `views`, the rest of its header unset.
    pub fn new(views: Vec<ViewEntry>) -> ViewsFile {
        ViewsFile {
            format: VIEWS_FORMAT.into(),
            version: VIEWS_VERSION,
            object: None,
            scene: None,
            seed: None,
            image: None,
            conventions: VIEWS_CONVENTIONS.into(),
            views,
        }
    }
}

/// One view of a `mpao.views` file: its index, its camera with the files it names, and, when
/// `mpao render` drew it, from where.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct ViewEntry {
    pub index: usize,
    #[serde(flatten)]
    pub camera: CameraFile,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub eye: Option<[f64; 3]>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub target: Option<[f64; 3]>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub hfov_deg: Option<f64>,
    /// Pixels with a surface in the depth image.
    #[serde(default)]
    pub pixels_with_depth: usize,
}

/// The entry of view `index` (`spec`: how it was drawn, when it was), naming its colour and
/// depth files `rgb` and `depth` (relative to the views file).
pub fn view_entry(
    index: usize,
    spec: Option<&crate::render::ViewSpec>,
    v: &crate::render::View,
    rgb: &str,
    depth: &str,
) -> ViewEntry {
    let cam = &v.camera;
    ViewEntry {
        index,
        camera: CameraFile {
            width: cam.width,
            height: cam.height,
            fx: cam.fx,
            fy: cam.fy,
            cx: cam.cx,
            cy: cam.cy,
            camera_to_world: crate::math::matrix_row_major(&cam.pose),
            depth: Some(depth.into()),
            rgb: Some(rgb.into()),
            marker_px: v.marker.map(|(u, v)| [u, v]),
        },
        eye: spec.map(|s| s.eye),
        target: spec.map(|s| s.target),
        hfov_deg: spec.map(|s| s.hfov.to_degrees()),
        pixels_with_depth: v.depth.iter().filter(|d| **d > 0.0).count(),
    }
}

/// Entry `index` of a `mpao.views` file, or the file itself when it is one camera object.
fn camera_entry(path: &Path, index: usize) -> Result<CameraFile> {
    let v: serde_json::Value = super::read_json(path)?;
    let entry = match v.get("views") {
        Some(list) => {
            let list = list.as_array().ok_or_else(|| Error::invalid(path, "views", "expected a list"))?;
            list.get(index)
                .cloned()
                .ok_or_else(|| Error::invalid(path, "views", format!("no view {index} ({} views)", list.len())))?
        }
        None => v,
    };
    serde_json::from_value(entry).map_err(|e| Error::invalid(path, "camera", e.to_string()))
}

/// A file an entry names, resolved against the folder of the file that names it.
fn beside(path: &Path, name: &str) -> PathBuf {
    path.parent().unwrap_or(Path::new(".")).join(name)
}

/// The camera of `path`: a `mpao.views` file (view `index`) or one camera object. Also the
/// depth file it names, resolved against the file's folder.
pub fn load_camera(path: &Path, index: usize) -> Result<(Camera, Option<PathBuf>)> {
    let c = camera_entry(path, index)?;
    let depth = c.depth.as_ref().map(|d| beside(path, d));
    Ok((c.camera(path)?, depth))
}

/// A view's camera and depth image (`depth`, else the file the view names), checked to match.
pub fn load_view_depth(view: &Path, index: usize, depth: Option<&Path>) -> Result<(Camera, Vec<f32>)> {
    let (cam, named_depth) = load_camera(view, index)?;
    let depth_path = depth
        .map(Path::to_path_buf)
        .or(named_depth)
        .ok_or_else(|| Error::mismatch(format!("{} names no depth image: give --depth D.npy", view.display())))?;
    let depth = read_depth(&depth_path, &cam)?;
    Ok((cam, depth))
}

/// A depth image (.npy, float32 metres) checked to be `camera`'s size, rows × columns.
pub fn read_depth(file: &Path, camera: &Camera) -> Result<Vec<f32>> {
    let (shape, depth) = super::npy::read_npy_f32(file)?;
    if shape != [camera.height as u64, camera.width as u64] {
        return Err(Error::invalid(
            file,
            "shape",
            format!("{shape:?}, the camera is {} × {} (rows × columns expected)", camera.height, camera.width),
        ));
    }
    Ok(depth)
}

/// The camera of view `index` of `path` (as `load_camera`) and, when the entry names a colour
/// PNG, the image it took: that PNG and the depth `.npy` it names, both checked to have the
/// camera's size, depths finite and ≥ 0.
pub fn load_image(path: &Path, index: usize) -> Result<(Camera, Option<crate::render::View>)> {
    let c = camera_entry(path, index)?;
    let camera = c.camera(path)?;
    let Some(rgb) = &c.rgb else { return Ok((camera, None)) };
    let depth = c.depth.as_ref().ok_or_else(|| {
        Error::invalid(path, "depth", format!("view {index} names a colour image but no depth image"))
    })?;
    let (rgb_file, depth_file) = (beside(path, rgb), beside(path, depth));
    let (w, h) = (camera.width, camera.height);
    let img = crate::guard::guarded(&rgb_file, "image", || {
        image::open(&rgb_file).map_err(|e| Error::invalid(&rgb_file, "image", e.to_string()))
    })?
    .to_rgb8();
    if img.dimensions() != (w, h) {
        let (iw, ih) = img.dimensions();
        return Err(Error::invalid(&rgb_file, "size", format!("{iw} × {ih} px, the camera is {w} × {h}")));
    }
    let depth = read_depth(&depth_file, &camera)?;
    if depth.iter().any(|d| !d.is_finite() || *d < 0.0) {
        return Err(Error::invalid(&depth_file, "depth", "depths must be finite and ≥ 0 (0 = none)"));
    }
    let marker = c.marker_px.map(|[u, v]| (u, v));
    Ok((camera.clone(), Some(crate::render::View { camera, rgb: img.into_raw(), depth, marker })))
}

/// Writes view `index` as `dir/<stem>.png` and `dir/<stem>.depth.npy` (`dir` made if needed) and
/// returns its `mpao.views` entry naming them (`spec`: how it was drawn, when it was).
pub fn write_view_images(
    dir: &Path,
    stem: &str,
    index: usize,
    spec: Option<&crate::render::ViewSpec>,
    v: &crate::render::View,
) -> Result<ViewEntry> {
    let (rgb, depth) = (format!("{stem}.png"), format!("{stem}.depth.npy"));
    let png = dir.join(&rgb);
    super::create_parent(&png)?;
    super::write_atomic(&png, &view_png(v, &png)?)?;
    super::npy::write_npy_f32(&dir.join(&depth), &[v.camera.height as u64, v.camera.width as u64], &v.depth)?;
    Ok(view_entry(index, spec, v, &rgb, &depth))
}

/// The RGB image as PNG bytes.
pub fn view_png(view: &crate::render::View, path: &Path) -> Result<Vec<u8>> {
    let img = image::RgbImage::from_raw(view.camera.width, view.camera.height, view.rgb.clone())
        .ok_or_else(|| Error::invalid(path, "image", "buffer size"))?;
    let mut out = Vec::new();
    img.write_to(&mut std::io::Cursor::new(&mut out), image::ImageFormat::Png)
        .map_err(|e| Error::invalid(path, "png", e.to_string()))?;
    Ok(out)
}

/// The image a camera took (`load_image`); an entry that names no colour image is an error.
pub fn load_view(path: &Path, index: usize) -> Result<crate::render::View> {
    load_image(path, index)?.1.ok_or_else(|| {
        Error::invalid(path, "rgb", format!("view {index} names no rgb image (the image scorers need one)"))
    })
}

/// `mpao.cameras` v1: per image file name, its camera (as in `mpao.views`) and depth image
/// (.npy, relative to the cameras file).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct CamerasFile {
    /// Per image file name of the release, its camera and depth image.
    pub images: std::collections::BTreeMap<String, CameraFile>,
}

impl super::format::Format for CamerasFile {
    const NAME: &'static str = "mpao.cameras";
    const VERSION: u32 = 1;
}
