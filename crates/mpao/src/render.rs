//! RGB-D views of an object in its scene, where a robot's camera would be before approaching:
//! a pinhole camera in front of the face looking at the handle, rendered by casting one ray per
//! pixel through the scene's BVH (parry). The scene is the full one, closed part in place.
//!
//! Conventions. Camera frame: x right, y down, z forward (OpenCV). `pose` maps camera to
//! world. Intrinsics fx, fy, cx, cy in pixels; pixel (u, v) (column, row, from the top left)
//! covers [u, u + 1) × [v, v + 1), its ray goes through its centre. Depth is the z coordinate in
//! the camera frame (m), not the distance along the ray; 0 where the ray hits nothing within
//! `MAX_DEPTH`. RGB: the hit triangle's vertex colours (mean), shaded by a headlight
//! (0.35 + 0.65 |cos|). The marker is the paper's: a red disc at the handle's projection (for a
//! lid, its tip — the handle point of lids).

use crate::candidates::GridSpec;
use crate::math::Pose;
use crate::object::ArticulatedObject;
use crate::scene::Scene;
use nalgebra::{Matrix3, Point3, Rotation3, Translation3, UnitQuaternion, Vector3};
use rand::{Rng, SeedableRng};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// Side of the square views `mpao render` makes and recordings show, unless told otherwise.
pub const DEFAULT_SIZE: u32 = 224;

/// Depth is divided by this (m) in model input tensors.
pub const DEPTH_SCALE: f32 = 5.0;

/// Rays stop here (m).
pub const MAX_DEPTH: f64 = 20.0;
/// Colour of surfaces without vertex colours.
const DEFAULT_COLOR: [u8; 3] = [180, 180, 180];
const MARKER: [u8; 3] = [255, 0, 0];

#[derive(Debug, Clone, PartialEq)]
pub struct Camera {
    pub width: u32,
    pub height: u32,
    pub fx: f64,
    pub fy: f64,
    pub cx: f64,
    pub cy: f64,
    /// Camera → world.
    pub pose: Pose,
}

impl Camera {
    /// A camera at `eye` looking at `target` with world z up in the image, square pixels and
    /// horizontal field of view `hfov` (rad).
    pub fn look_at(eye: Point3<f64>, target: Point3<f64>, width: u32, height: u32, hfov: f64) -> Camera {
        let f = (target - eye).normalize();
        // Looking straight up or down: any horizontal right vector will do.
        let x = {
            let c = f.cross(&Vector3::z());
            if c.norm() < 1e-9 { Vector3::x() } else { c.normalize() }
        };
        let y = f.cross(&x);
        let r = Rotation3::from_matrix_unchecked(Matrix3::from_columns(&[x, y, f]));
        let fx = width as f64 / 2.0 / (hfov / 2.0).tan();
        Camera {
            width,
            height,
            fx,
            fy: fx,
            cx: width as f64 / 2.0,
            cy: height as f64 / 2.0,
            pose: Pose::from_parts(Translation3::from(eye.coords), UnitQuaternion::from_rotation_matrix(&r)),
        }
    }

    /// Image coordinates (u, v, continuous) and depth of a world point; None behind the camera.
    pub fn project(&self, p: &Point3<f64>) -> Option<(f64, f64, f64)> {
        let c = self.pose.inverse() * p;
        (c.z > 1e-9).then(|| (self.fx * c.x / c.z + self.cx, self.fy * c.y / c.z + self.cy, c.z))
    }

    /// The world point at image coordinates (u, v) (continuous) and depth.
    pub fn back_project(&self, u: f64, v: f64, depth: f64) -> Point3<f64> {
        self.pose * Point3::new((u - self.cx) / self.fx * depth, (v - self.cy) / self.fy * depth, depth)
    }

    /// The ray through the centre of pixel (u, v): origin and unit direction (world), and the
    /// direction's z in the camera frame (depth per metre along the ray).
    pub fn ray(&self, u: u32, v: u32) -> (Point3<f64>, Vector3<f64>, f64) {
        let d = Vector3::new((u as f64 + 0.5 - self.cx) / self.fx, (v as f64 + 0.5 - self.cy) / self.fy, 1.0);
        let n = d.norm();
        (Point3::from(self.pose.translation.vector), self.pose.rotation * (d / n), 1.0 / n)
    }
}

/// One rendered view.
#[derive(Debug, Clone)]
pub struct View {
    pub camera: Camera,
    /// Row-major, 3 bytes per pixel.
    pub rgb: Vec<u8>,
    /// Row-major, metres, 0 = no surface.
    pub depth: Vec<f32>,
    /// Where the marker was drawn (continuous image coordinates); None when the handle is
    /// behind the camera or outside the image.
    pub marker: Option<(f64, f64)>,
}

/// The point the marker marks: the handle (lids: the handle point is the tip).
pub fn marker_point(obj: &ArticulatedObject) -> Point3<f64> {
    obj.handle.point
}

/// Renders `scene` (with the part in place) through `camera`, marking `marked`.
pub fn render(scene: &Scene, camera: &Camera, marked: &Point3<f64>) -> View {
    let (w, h) = (camera.width as usize, camera.height as usize);
    let rows: Vec<(Vec<u8>, Vec<f32>)> = (0..h)
        .into_par_iter()
        .map(|v| {
            let mut rgb = Vec::with_capacity(w * 3);
            let mut depth = Vec::with_capacity(w);
            for u in 0..w {
                let (o, d, dz) = camera.ray(u as u32, v as u32);
                match scene.first_hit(o, d, MAX_DEPTH) {
                    Some((t, tri, n)) => {
                        let c = scene.triangle_color(tri).unwrap_or(DEFAULT_COLOR);
                        let shade = 0.35 + 0.65 * n.dot(&d).abs();
                        rgb.extend(c.map(|x| (x as f64 * shade).round().min(255.0) as u8));
                        depth.push((t * dz) as f32);
                    }
                    None => {
                        rgb.extend([0, 0, 0]);
                        depth.push(0.0);
                    }
                }
            }
            (rgb, depth)
        })
        .collect();
    let mut rgb = Vec::with_capacity(w * h * 3);
    let mut depth = Vec::with_capacity(w * h);
    for (r, d) in rows {
        rgb.extend(r);
        depth.extend(d);
    }
    let marker = camera.project(marked).filter(|(u, v, _)| *u >= 0.0 && *v >= 0.0 && *u < w as f64 && *v < h as f64);
    if let Some((mu, mv, _)) = marker {
        let r = marker_radius(camera);
        for v in 0..h {
            for u in 0..w {
                let (du, dv) = (u as f64 + 0.5 - mu, v as f64 + 0.5 - mv);
                if du * du + dv * dv <= r * r {
                    rgb[(v * w + u) * 3..(v * w + u) * 3 + 3].copy_from_slice(&MARKER);
                }
            }
        }
    }
    View { camera: camera.clone(), rgb, depth, marker: marker.map(|(u, v, _)| (u, v)) }
}

/// Radius of the marker disc (pixels): 2 % of the image width, at least 2.
pub fn marker_radius(camera: &Camera) -> f64 {
    (camera.width as f64 * 0.02).max(2.0)
}

/// Where the views of an object are taken from.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ViewSpec {
    pub eye: [f64; 3],
    pub target: [f64; 3],
    /// Horizontal field of view (rad).
    pub hfov: f64,
}

/// The index of the floor view: from view 0's eye, looking down at the floor 0.8 m in front of
/// the face (the middle of the paper's base grid), where the robot will stand — what a depth
/// obstacle check needs to know about the robot's base (`--obstacles depth:0+floor`).
pub const FLOOR_VIEW: usize = usize::MAX;

/// View k of an object. View 0 looks straight at the handle from 1.5 m in front, 1.2 m high,
/// with an 80° field of view; view k ≥ 1 is drawn from a generator seeded with (seed, k): 1–2 m
/// in front of the face, up to 0.5 m sideways, 0.8–1.6 m high, the aim up to 0.1 m off the
/// handle, field of view 70–90°. "In front" is the grid's approach direction (for lids: from
/// the hinge towards the front edge). A view must see the handle: the line from the handle to
/// the eye must be clear of the scene (else the draw is repeated, up to 20 times; the last
/// resort is view 0 moved towards the handle until its line is clear). `FLOOR_VIEW` is view 0
/// aimed down at the floor.
pub fn view_spec(scene: &Scene, obj: &ArticulatedObject, k: usize, seed: u64) -> ViewSpec {
    let (h, right) = GridSpec::directions(obj);
    let p = marker_point(obj);
    let place = |dist: f64, lateral: f64, height: f64, aim: Vector3<f64>, hfov: f64| {
        // Distance measured from the handle, horizontally.
        let eye = Point3::new(p.x, p.y, 0.0) + h * dist + right * lateral + Vector3::z() * height;
        ViewSpec { eye: eye.coords.into(), target: (p + aim).coords.into(), hfov }
    };
    let canonical = place(1.5, 0.0, 1.2, Vector3::zeros(), 80f64.to_radians());
    if k == 0 {
        return clear_or_closer(scene, &p, canonical);
    }
    if k == FLOOR_VIEW {
        let mut v = clear_or_closer(scene, &p, canonical);
        v.target = (Point3::new(p.x, p.y, 0.0) + h * 0.8).coords.into();
        return v;
    }
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed ^ (k as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15));
    for _ in 0..20 {
        let aim =
            Vector3::new(rng.random_range(-0.1..=0.1), rng.random_range(-0.1..=0.1), rng.random_range(-0.1..=0.1));
        let v = place(
            rng.random_range(1.0..=2.0),
            rng.random_range(-0.5..=0.5),
            rng.random_range(0.8..=1.6),
            aim,
            rng.random_range(70f64..=90.0).to_radians(),
        );
        if line_blocked(scene, &p, &Point3::from(v.eye)).is_none() {
            return v;
        }
    }
    clear_or_closer(scene, &p, canonical)
}

/// Where the line from the handle to the eye first meets the scene (distance from the handle),
/// skipping the first 3 cm (the handle's own geometry).
fn line_blocked(scene: &Scene, handle: &Point3<f64>, eye: &Point3<f64>) -> Option<f64> {
    let d = eye - handle;
    let len = d.norm();
    let dir = d / len;
    let skip = 0.03;
    scene.first_hit(handle + dir * skip, dir, len - skip).map(|(t, _, _)| t + skip)
}

/// The view, or, when its line of sight is blocked, the same view moved along that line to
/// 10 cm before the obstacle.
fn clear_or_closer(scene: &Scene, handle: &Point3<f64>, mut v: ViewSpec) -> ViewSpec {
    let eye = Point3::from(v.eye);
    if let Some(t) = line_blocked(scene, handle, &eye) {
        let dir = (eye - handle).normalize();
        v.eye = (handle + dir * (t - 0.1).max(0.2)).coords.into();
    }
    v
}

/// View k of an object (`view_spec`) rendered at `size` × `size` in its scene, marked on the
/// handle: where it was taken from and what it shows.
pub fn render_view(scene: &Scene, obj: &ArticulatedObject, k: usize, seed: u64, size: u32) -> (ViewSpec, View) {
    let spec = view_spec(scene, obj, k, seed);
    let view = render(scene, &spec.camera(size), &marker_point(obj));
    (spec, view)
}

/// A change of where a view is taken from, to measure a model on views outside the ones it was
/// trained on: the eye turned about the vertical through the handle by `yaw_deg`
/// (anticlockwise seen from above) and raised by `lift_m`, still aimed where the view aimed.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ViewShift {
    pub yaw_deg: f64,
    pub lift_m: f64,
}

impl ViewShift {
    pub fn is_none(&self) -> bool {
        self.yaw_deg == 0.0 && self.lift_m == 0.0
    }
}

/// View k of an object (`view_spec`) moved by `shift`; a line of sight the move blocks is
/// handled as `view_spec` does (the eye moved towards the handle until it is clear, then aimed
/// at the handle).
pub fn shifted_view_spec(scene: &Scene, obj: &ArticulatedObject, k: usize, seed: u64, shift: ViewShift) -> ViewSpec {
    let v = view_spec(scene, obj, k, seed);
    if shift.is_none() {
        return v;
    }
    let p = marker_point(obj);
    let turn = Rotation3::from_axis_angle(&Vector3::z_axis(), shift.yaw_deg.to_radians());
    let about = Point3::new(p.x, p.y, 0.0);
    let eye = about + turn * (Point3::from(v.eye) - about) + Vector3::z() * shift.lift_m;
    let target = about + turn * (Point3::from(v.target) - about);
    let mut w =
        clear_or_closer(scene, &p, ViewSpec { eye: eye.coords.into(), target: target.coords.into(), hfov: v.hfov });
    if w.eye != <[f64; 3]>::from(eye.coords) {
        // Moved close, an aim off the handle could leave it outside the image.
        w.target = p.coords.into();
    }
    w
}

impl ViewSpec {
    pub fn camera(&self, size: u32) -> Camera {
        Camera::look_at(Point3::from(self.eye), Point3::from(self.target), size, size, self.hfov)
    }
}

/// A view as a model's input tensor, 4 × H × W channel-first float32: R, G, B (0–1) and depth
/// (metres / `DEPTH_SCALE`, clipped to 0–1; 0 = no surface).
pub fn input_tensor(v: &View) -> Vec<f32> {
    let n = v.depth.len();
    let mut t = vec![0.0f32; 4 * n];
    for i in 0..n {
        for c in 0..3 {
            t[c * n + i] = v.rgb[i * 3 + c] as f32 / 255.0;
        }
        t[3 * n + i] = (v.depth[i] / DEPTH_SCALE).clamp(0.0, 1.0);
    }
    t
}

/// The image an image scorer looks at: view k of the object as `render` draws it (seed 0), or
/// an image a robot took (`io::annotation::load_view`).
#[derive(Debug, Clone, Copy)]
pub enum ImageSource<'a> {
    Rendered(usize),
    /// A rendered view moved off where `render` takes it (`shifted_view_spec`).
    Shifted(usize, ViewShift),
    Given(&'a View),
}

impl Default for ImageSource<'_> {
    fn default() -> Self {
        ImageSource::Rendered(0)
    }
}

impl ImageSource<'_> {
    /// The image at `size` × `size`: rendered at that size, or the given image fitted to it
    /// (`fit_view`).
    pub fn view(&self, scene: &Scene, obj: &ArticulatedObject, size: u32) -> View {
        match self {
            ImageSource::Rendered(k) => render_view(scene, obj, *k, 0, size).1,
            ImageSource::Shifted(k, shift) => {
                render(scene, &shifted_view_spec(scene, obj, *k, 0, *shift).camera(size), &marker_point(obj))
            }
            ImageSource::Given(v) => fit_view(v, size),
        }
    }
}

/// A view as a square `size` × `size` one: its centred square (the models see square images)
/// resampled — RGB by a triangle filter (the `image` crate), depth by the nearest pixel (an
/// average would invent depths between a front and what lies behind it) — with the camera's
/// intrinsics changed to match. The marker stays where the image drew it.
pub fn fit_view(v: &View, size: u32) -> View {
    let (w, h) = (v.camera.width, v.camera.height);
    if (w, h) == (size, size) {
        return v.clone();
    }
    let side = w.min(h);
    let (ox, oy) = ((w - side) / 2, (h - side) / 2);
    let rgb = image::RgbImage::from_raw(w, h, v.rgb.clone()).expect("a view holds width × height RGB pixels");
    let square = image::imageops::crop_imm(&rgb, ox, oy, side, side).to_image();
    let resized = image::imageops::resize(&square, size, size, image::imageops::FilterType::Triangle);
    let scale = size as f64 / side as f64;
    let mut depth = Vec::with_capacity((size * size) as usize);
    for y in 0..size {
        let sy = oy + (((y as f64 + 0.5) / scale) as u32).min(side - 1);
        for x in 0..size {
            let sx = ox + (((x as f64 + 0.5) / scale) as u32).min(side - 1);
            depth.push(v.depth[(sy * w + sx) as usize]);
        }
    }
    let c = &v.camera;
    let camera = Camera {
        width: size,
        height: size,
        fx: c.fx * scale,
        fy: c.fy * scale,
        cx: (c.cx - ox as f64) * scale,
        cy: (c.cy - oy as f64) * scale,
        pose: c.pose,
    };
    let marker = v.marker.map(|(u, m)| ((u - ox as f64) * scale, (m - oy as f64) * scale));
    View { camera, rgb: resized.into_raw(), depth, marker }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 12 × 6 view with depth = 10 · column + row (m) and a camera looking along +x.
    fn wide() -> View {
        let (w, h) = (12u32, 6u32);
        let camera = Camera::look_at(Point3::new(0.0, 0.0, 1.0), Point3::new(2.0, 0.3, 0.8), w, h, 1.2);
        let depth = (0..h).flat_map(|v| (0..w).map(move |u| (10 * u + v) as f32)).collect();
        let rgb = (0..w * h).flat_map(|i| [(i % 256) as u8, 7, 9]).collect();
        View { camera, rgb, depth, marker: Some((7.5, 2.5)) }
    }

    #[test]
    fn a_wide_view_is_fitted_by_its_centred_square() {
        let v = wide();
        let f = fit_view(&v, 3);
        assert_eq!((f.camera.width, f.camera.height, f.depth.len(), f.rgb.len()), (3, 3, 9, 27));
        // The centred 6 × 6 square starts at column 3; each output pixel takes the source pixel
        // under its centre: columns 3 + 1, 3 + 3, 3 + 5 and rows 1, 3, 5.
        for (y, sy) in [1u32, 3, 5].into_iter().enumerate() {
            for (x, sx) in [4u32, 6, 8].into_iter().enumerate() {
                assert_eq!(f.depth[y * 3 + x], (10 * sx + sy) as f32, "pixel {x},{y}");
            }
        }
        // The fitted camera sees the world where the crop put it: u' = (u − 3) / 2, v' = v / 2.
        for p in [Point3::new(2.0, 0.5, 1.1), Point3::new(3.0, -0.4, 0.6), Point3::new(1.5, 0.1, 1.4)] {
            let (u, w, d) = v.camera.project(&p).unwrap();
            let (u2, w2, d2) = f.camera.project(&p).unwrap();
            assert!((u2 - (u - 3.0) / 2.0).abs() < 1e-9 && (w2 - w / 2.0).abs() < 1e-9 && (d2 - d).abs() < 1e-12);
        }
        assert_eq!(f.marker, Some((2.25, 1.25)));
        // A view of the right size comes back as it is.
        let g = fit_view(&f, 3);
        assert_eq!((g.depth, g.rgb), (f.depth, f.rgb));
    }
}
