//! A robot, and an imported environment, logged the way Rerun's own URDF importer logs one
//! (`re_importer`'s `UrdfTree`, Rerun 0.36), so a user finds the layout Rerun's documentation
//! describes (the robot's; an imported environment is drawn by the importer itself under
//! `world/environment`, see `EnvironmentTree`):
//!
//! - `<root>` = `world/robot/<robot name>`, in the frame of the root link (`CoordinateFrame`);
//! - `<root>/visual_geometries/<link>/<visual name or visual_k>` and
//!   `<root>/collision_geometries/<geometry type>/<link>/<collision name or collision_k>`: each
//!   shape in its link's named frame, placed by its origin (`InstancePoses3D`), so visual and
//!   collision geometry (and each kind of collision shape) are hidden or shown with one click;
//! - `tf_static`: every joint's origin as a static `Transform3D` from the parent link's frame
//!   to the child link's, in one chunk, exactly as the importer writes them;
//! - `transforms`: per step of the plan, each joint that moves (or is held, like the fingers)
//!   as a `Transform3D` between the same two frames — Rerun's documented way to animate a URDF;
//! - `world/robot`: where the robot stands, from the world's frame to the root link's.
//!
//! A URDF that a user drops into the same viewer therefore lines up: its links get the same
//! frame names, its `tf_static` rows are the same values on the same entity, and its geometry
//! follows mpao's joint transforms. In a recording of several inspections (one per tab, under a
//! prefix) the frames and the two transform entities carry the tab's prefix, so robots of
//! different tabs do not share frames.
//!
//! Why not call the importer itself: what is drawn must be the model the checker tests, which
//! is not the file read again. mpao reads URDFs tolerantly (real files omit what urdf-rs
//! requires), mounts robots without a pedestal on a link of its own, reads URDF capsules back as
//! capsules, adds Franka's exact meshes inside them, and decodes meshes the importer's
//! `Asset3D` cannot show (COLLADA); and the per-step collision highlights need each shape's
//! kind. So the layout is the importer's and the content mpao's; tests/it/recordings.rs checks
//! the frames, the static transforms and the joint transforms against the importer's own
//! output for the embedded Panda. The search playback's per-try arms stay one sketch entity
//! (`world/try/arm`): a glyph per try, not a robot model.

use super::common::{RED, RecResult, WHITE, p3, v3};
use crate::geometry::{PlacedShape, Shape};
use crate::math::Pose;
use crate::robot::Robot;
use rerun::RecordingStream;
use rerun::external::re_log_types::EntityPathPart;
use rerun::log::{Chunk, RowId};
use rerun::time::{TimePoint, Timeline};

/// Light grey: visuals whose description gives no colour.
const VISUAL_GREY: [u8; 4] = [200, 200, 205, 255];

/// One entity path part, escaped as the importer escapes link and element names.
fn part(s: &str) -> String {
    EntityPathPart::new(s).escaped_string()
}

fn rgba8(c: Option<[f32; 4]>, default: [u8; 4]) -> [u8; 4] {
    c.map(|c| c.map(|v| (v.clamp(0.0, 1.0) * 255.0).round() as u8)).unwrap_or(default)
}

/// A pose as a transform between two named frames.
fn frame_transform(p: &Pose, parent: &str, child: &str) -> rerun::Transform3D {
    let q = p.rotation.quaternion();
    rerun::Transform3D::from_translation_rotation(
        v3(&p.translation.vector),
        rerun::Quaternion::from_xyzw([q.i as f32, q.j as f32, q.k as f32, q.w as f32]),
    )
    .with_parent_frame(parent)
    .with_child_frame(child)
}

/// One drawn shape: its entity, the shape, and its colour when nothing collides.
struct Drawn<'a> {
    path: String,
    shape: &'a PlacedShape,
    color: [u8; 4],
}

/// The robot's entities and frames in a recording.
pub(super) struct RobotTree<'a> {
    robot: &'a Robot,
    /// Per kinematic frame: its named transform frame (the link's name, prefixed in a tab).
    frames: Vec<String>,
    /// The implicit frame of the world entity the robot stands in.
    world_frame: String,
    placement: String,
    tf_static: String,
    transforms: String,
    root: String,
    /// Per kinematic frame: its visual shapes and its collision shapes.
    visuals: Vec<Vec<Drawn<'a>>>,
    collisions: Vec<Vec<Drawn<'a>>>,
    /// Per kinematic frame: whether its shapes show red now (None: not logged on the timeline).
    shown: Vec<Option<bool>>,
    /// The joint transforms of the steps so far, sent by `finish`.
    moved: Vec<(Option<i64>, rerun::Transform3D)>,
}

impl<'a> RobotTree<'a> {
    pub fn new(prefix: &str, robot: &'a Robot) -> Self {
        let kin = &robot.kin;
        let names: Vec<&str> = kin.frame_names().collect();
        let frames = names.iter().map(|n| format!("{prefix}{n}")).collect();
        let root = format!("{prefix}world/robot/{}", part(&robot.model.name));
        let links = |i: usize| &robot.model.links[kin.frame_link(i)];
        // A robot whose description has visuals shows them solid and its collision model as a
        // translucent layer over them; one without (collision shapes only) shows those solid.
        let any_visual = (0..names.len()).any(|i| !links(i).visuals.is_empty());
        let tint = |i: usize| links(i).visuals.iter().find_map(|v| v.rgba).map_or(WHITE, |c| rgba8(Some(c), WHITE));
        let translucent = |c: [u8; 4]| if any_visual { [c[0], c[1], c[2], 70] } else { c };
        let visuals = (0..names.len()).map(|i| visual_drawn(&root, names[i], &links(i).visuals)).collect();
        let collisions = (0..names.len())
            .map(|i| {
                let color = translucent(tint(i));
                let mut v = collision_drawn(&root, names[i], &robot.collision.frames[i], "collision", color);
                // The exact shapes that decide a contact of the enclosing ones (Franka's
                // meshes inside the capsules): shown too, as what the checker tests.
                if let Some(exact) = &robot.collision.exact {
                    v.extend(collision_drawn(&root, names[i], &exact[i], "exact", color));
                }
                v
            })
            .collect();
        RobotTree {
            robot,
            frames,
            world_frame: format!("tf#/{prefix}world"),
            placement: format!("{prefix}world/robot"),
            tf_static: format!("{prefix}tf_static"),
            transforms: format!("{prefix}transforms"),
            root,
            visuals,
            collisions,
            shown: vec![None; names.len()],
            moved: Vec::new(),
        }
    }

    /// The model, placed at `base` in the world: geometry, root frame, the static transforms.
    pub fn log_model(&self, rec: &RecordingStream, base: &Pose) -> RecResult<()> {
        let kin = &self.robot.kin;
        rec.log_static(self.placement.clone(), &frame_transform(base, &self.world_frame, &self.frames[0]))?;
        rec.log_static(
            self.root.clone(),
            &[
                &rerun::CoordinateFrame::new(self.frames[0].as_str()) as &dyn rerun::AsComponents,
                &rerun::TransformAxes3D::new(0.25),
            ],
        )?;
        // Every joint's origin, in one static chunk, as the importer writes `tf_static`.
        let rows = (0..self.frames.len()).filter_map(|i| {
            kin.frame_parent(i).map(|p| (None, frame_transform(&kin.frame_origin(i), &self.frames[p], &self.frames[i])))
        });
        send_transforms(rec, &self.tf_static, &rows.collect::<Vec<_>>())?;
        for (i, layer) in self.visuals.iter().chain(self.collisions.iter()).enumerate() {
            let frame = &self.frames[i % self.frames.len()];
            for d in layer {
                log_shape(rec, d, frame)?;
            }
        }
        Ok(())
    }

    /// Step `step` (the current time of the `step` timeline): the joint transforms at `q`, and
    /// the shapes of each link red from a step where it is in `colliding` (link names), back in
    /// their own colour from one where it is not — logged where that changes, since a colour
    /// holds until the next one.
    pub fn log_step(&mut self, rec: &RecordingStream, step: i64, q: &[f64], colliding: &[&str]) -> RecResult<()> {
        let kin = &self.robot.kin;
        for i in 0..self.frames.len() {
            if let (Some(p), true) = (kin.frame_parent(i), kin.frame_has_motion(i)) {
                self.moved.push((Some(step), frame_transform(&kin.local_pose(i, q), &self.frames[p], &self.frames[i])));
            }
        }
        let mut hit = vec![false; self.frames.len()];
        for c in colliding {
            if let Some(i) = kin.frame_index(c) {
                hit[i] = true;
            }
        }
        for (i, (vs, cs)) in self.visuals.iter().zip(&self.collisions).enumerate() {
            if self.shown[i] == Some(hit[i]) {
                continue;
            }
            for d in vs {
                recolor(rec, d, if hit[i] { RED } else { d.color })?;
            }
            for d in cs {
                recolor(rec, d, if hit[i] { [RED[0], RED[1], RED[2], d.color[3].max(200)] } else { d.color })?;
            }
            self.shown[i] = Some(hit[i]);
        }
        Ok(())
    }

    /// Sends the joint transforms of every step.
    pub fn finish(self, rec: &RecordingStream) -> RecResult<()> {
        send_transforms(rec, &self.transforms, &self.moved)
    }
}

/// An imported environment, drawn by Rerun's own URDF importer from the `scene.urdf` that
/// `import-urdf` wrote (a standard file mpao made, so the importer serves here): under
/// `world/environment/<name>`, its static transforms on `world/environment/tf_static` (an entity
/// of its own, so its rows never replace the robot's), and the object's joint moving on
/// `world/environment/transforms`. Its frames are its link names, as a dropped `scene.urdf` has
/// them, unless one is also a robot frame: then all carry `environment/` (and a tab's prefix).
pub(super) struct EnvironmentTree<'a> {
    env: &'a crate::environment::WorldEnvironment,
    object: &'a crate::environment::EnvironmentObject,
    frame_prefix: String,
    world_frame: String,
    placement: String,
    tf_static: String,
    transforms: String,
    moved: Vec<(Option<i64>, rerun::Transform3D)>,
}

impl<'a> EnvironmentTree<'a> {
    pub fn new(prefix: &str, d: super::common::EnvironmentDrawing<'a>, robot: Option<&Robot>) -> Self {
        let model = &d.env.model;
        let taken = |n: &str| robot.is_some_and(|r| r.kin.frame_index(n).is_some());
        let clash = model.links.iter().any(|l| taken(&l.name));
        EnvironmentTree {
            env: d.env,
            object: d.object,
            frame_prefix: if clash { format!("{prefix}environment/") } else { prefix.to_string() },
            world_frame: format!("tf#/{prefix}world"),
            placement: format!("{prefix}world/environment"),
            tf_static: format!("{prefix}world/environment/tf_static"),
            transforms: format!("{prefix}world/environment/transforms"),
            moved: Vec::new(),
        }
    }

    fn frame(&self, link: usize) -> String {
        format!("{}{}", self.frame_prefix, self.env.model.links[link].name)
    }

    /// The environment at the joints' zero, through the importer: geometry, root frame, the
    /// static transforms; its root at the world's origin (`scene.urdf` is in world coordinates).
    pub fn log_model(&self, rec: &RecordingStream) -> RecResult<()> {
        use rerun::external::re_importer::UrdfTree;
        let root = self.frame(self.env.model.root);
        rec.log_static(self.placement.clone(), &frame_transform(&Pose::identity(), &self.world_frame, &root))?;
        let tree = UrdfTree::from_file_path(&self.env.urdf, Some(self.placement.as_str().into()))
            .map_err(|e| rerun::RecordingStreamError::ImporterError(e.into()))?
            .with_frame_prefix(self.frame_prefix.clone())
            .with_static_transform_entity(self.tf_static.as_str());
        tree.emit(&mut |c| rec.send_chunk(c), &TimePoint::STATIC, true)
            .map_err(|e| rerun::RecordingStreamError::ImporterError(e.into()))
    }

    /// Step `step`: the object's joint where the part is at `opening` ∈ [0, 1] of `range`
    /// (the object's, in the joint's units: `scene.urdf` is at real size).
    pub fn log_step(&mut self, step: i64, opening: f64, range: f64) {
        let j = &self.env.model.joints[self.object.joint];
        let v = self.object.sign * opening.clamp(0.0, 1.0) * range;
        let motion = match j.kind {
            crate::robot::model::JointKind::Prismatic => {
                Pose::from_parts((j.axis.into_inner() * v).into(), Default::default())
            }
            _ => Pose::from_parts(Default::default(), nalgebra::UnitQuaternion::from_axis_angle(&j.axis, v)),
        };
        let t = frame_transform(&(j.origin * motion), &self.frame(j.parent), &self.frame(j.child));
        self.moved.push((Some(step), t));
    }

    pub fn finish(self, rec: &RecordingStream) -> RecResult<()> {
        send_transforms(rec, &self.transforms, &self.moved)
    }
}

/// Each visual of a link as its own entity under `root`, as the importer names them.
fn visual_drawn<'s>(root: &str, link: &str, shapes: &'s [PlacedShape]) -> Vec<Drawn<'s>> {
    let link = part(link);
    shapes
        .iter()
        .enumerate()
        .map(|(k, v)| Drawn {
            path: format!(
                "{root}/visual_geometries/{link}/{}",
                v.name.as_deref().map(part).unwrap_or(format!("visual_{k}"))
            ),
            shape: v,
            color: rgba8(v.rgba, VISUAL_GREY),
        })
        .collect()
}

/// Each collision shape of a link as its own entity under `root`, by geometry type, named as
/// the importer names them (`<stem>_k` where an element has no name), in `color`.
fn collision_drawn<'s>(
    root: &str,
    link: &str,
    shapes: &'s [PlacedShape],
    stem: &str,
    color: [u8; 4],
) -> Vec<Drawn<'s>> {
    let link = part(link);
    shapes
        .iter()
        .enumerate()
        .map(|(k, s)| Drawn {
            path: format!(
                "{root}/collision_geometries/{}/{link}/{}",
                // The importer's names for geometry types are mpao's.
                s.shape.kind(),
                s.name.as_deref().map(part).unwrap_or(format!("{stem}_{k}"))
            ),
            shape: s,
            color,
        })
        .collect()
}

/// Named-frame transforms on `entity`, static (None) or at their step, in chunks of a fixed
/// number of rows: the batcher would cut them where its clock says, and two recordings of one
/// plan would differ.
fn send_transforms(rec: &RecordingStream, entity: &str, rows: &[(Option<i64>, rerun::Transform3D)]) -> RecResult<()> {
    const ROWS: usize = 4096;
    for rows in rows.chunks(ROWS) {
        let mut chunk = Chunk::builder(entity);
        for (step, t) in rows {
            let at = step.map_or(TimePoint::STATIC, |k| TimePoint::from([(Timeline::new_sequence("step"), k)]));
            chunk = chunk.with_archetype(RowId::new(), at, t);
        }
        rec.send_chunk(chunk.build().map_err(rerun::RecordingStreamError::Chunk)?);
    }
    Ok(())
}

/// One shape as its own entity: in `frame`, placed by its origin, solid in its colour.
fn log_shape(rec: &RecordingStream, d: &Drawn, frame: &str) -> RecResult<()> {
    let s = d.shape;
    let q = s.origin.rotation.quaternion();
    let pose = rerun::InstancePoses3D::new()
        .with_translations([v3(&s.origin.translation.vector)])
        .with_quaternions([rerun::Quaternion::from_xyzw([q.i as f32, q.j as f32, q.k as f32, q.w as f32])]);
    rec.log_static(d.path.clone(), &[&rerun::CoordinateFrame::new(frame) as &dyn rerun::AsComponents, &pose])?;
    let c = d.color;
    let solid = rerun::FillMode::Solid;
    match &s.shape {
        Shape::Mesh { mesh, .. } => {
            let mut m = rerun::Mesh3D::new(mesh.positions.iter().copied())
                .with_triangle_indices(mesh.triangles.iter().copied().map(rerun::TriangleIndices::from));
            if let Some(vc) = &mesh.vertex_colors {
                m = m.with_vertex_colors(vc.iter().map(|v| rerun::Color::from_rgb(v[0], v[1], v[2])));
            }
            rec.log_static(
                d.path.clone(),
                &m.with_albedo_factor(rerun::Rgba32::from_unmultiplied_rgba(c[0], c[1], c[2], c[3])),
            )
        }
        Shape::Cuboid { half_extents: h } => rec.log_static(
            d.path.clone(),
            &rerun::Boxes3D::from_half_sizes([v3(h)]).with_colors([c]).with_fill_mode(solid),
        ),
        Shape::Cylinder { radius, half_length } => rec.log_static(
            d.path.clone(),
            &rerun::Cylinders3D::from_lengths_and_radii([(2.0 * half_length) as f32], [*radius as f32])
                .with_colors([c])
                .with_fill_mode(solid),
        ),
        Shape::Sphere { radius } => rec.log_static(
            d.path.clone(),
            &rerun::Ellipsoids3D::from_radii([*radius as f32]).with_colors([c]).with_fill_mode(solid),
        ),
        Shape::Capsule { a, b, radius } => rec.log_static(
            d.path.clone(),
            &rerun::Capsules3D::from_endpoints_and_radii([p3(a)], [p3(b)], [*radius as f32])
                .with_colors([c])
                .with_fill_mode(solid),
        ),
    }
}

/// A step's colour of a shape logged by `log_shape`.
fn recolor(rec: &RecordingStream, d: &Drawn, c: [u8; 4]) -> RecResult<()> {
    let path = d.path.clone();
    match &d.shape.shape {
        Shape::Mesh { .. } => rec.log(
            path,
            &rerun::Mesh3D::update_fields()
                .with_albedo_factor(rerun::Rgba32::from_unmultiplied_rgba(c[0], c[1], c[2], c[3])),
        ),
        Shape::Cuboid { .. } => rec.log(path, &rerun::Boxes3D::update_fields().with_colors([c])),
        Shape::Cylinder { .. } => rec.log(path, &rerun::Cylinders3D::update_fields().with_colors([c])),
        Shape::Sphere { .. } => rec.log(path, &rerun::Ellipsoids3D::update_fields().with_colors([c])),
        Shape::Capsule { .. } => rec.log(path, &rerun::Capsules3D::update_fields().with_colors([c])),
    }
}
