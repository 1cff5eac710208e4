//! The environment as a URDF tree in the world at real size, and its objects there.

use super::*;

/// Name of the root link `world_model` adds (`world` itself is a common link name in URDFs).
pub const WORLD_LINK: &str = "mpao_world";

/// The environment as a URDF tree in the world, at real size: `model` scaled by `scale` about
/// its root frame, under a new root link `WORLD_LINK` whose fixed joint places it by
/// `urdf_to_world` (`Imported`'s; its rotation and translation, the scale taken out), so every
/// link's geometry at the joints' zero lies where the scene has it. Slides' limits scale with
/// the model; angles do not. What `import-urdf` writes as `scene.urdf` beside `scene.obj`.
pub fn world_model(model: &RobotModel, urdf_to_world: &[[f64; 4]; 4], scale: f64) -> RobotModel {
    let m = nalgebra::Matrix4::from_fn(|r, c| urdf_to_world[r][c]);
    let rot = nalgebra::Rotation3::from_matrix(&(m.fixed_view::<3, 3>(0, 0) / scale).into_owned());
    let place = Pose::from_parts(nalgebra::Translation3::new(m[(0, 3)], m[(1, 3)], m[(2, 3)]), rot.into());
    let s = scale;
    let pose = |p: &Pose| Pose::from_parts((p.translation.vector * s).into(), p.rotation);
    let shape = |p: &PlacedShape| {
        let shape = match &p.shape {
            Shape::Sphere { radius } => Shape::Sphere { radius: radius * s },
            Shape::Capsule { a, b, radius } => Shape::Capsule { a: a * s, b: b * s, radius: radius * s },
            Shape::Cuboid { half_extents } => Shape::Cuboid { half_extents: half_extents * s },
            Shape::Cylinder { radius, half_length } => {
                Shape::Cylinder { radius: radius * s, half_length: half_length * s }
            }
            Shape::Mesh { mesh, source } => {
                Shape::Mesh { mesh: Arc::new((**mesh).clone().scaled([s; 3])), source: source.clone() }
            }
        };
        PlacedShape { origin: pose(&p.origin), shape, rgba: p.rgba, name: p.name.clone() }
    };
    let mut out = model.clone();
    for l in &mut out.links {
        l.visuals = l.visuals.iter().map(shape).collect();
        l.collisions = l.collisions.iter().map(shape).collect();
    }
    for j in &mut out.joints {
        j.origin = pose(&j.origin);
        if j.kind == JointKind::Prismatic {
            j.limits = (j.limits.0 * s, j.limits.1 * s);
            if let Some(m) = &mut j.mimic {
                m.offset *= s;
            }
        }
    }
    let child = out.root;
    out.links.push(crate::robot::model::Link { name: WORLD_LINK.into(), visuals: Vec::new(), collisions: Vec::new() });
    out.root = out.links.len() - 1;
    out.joints.push(crate::robot::model::Joint {
        name: format!("{WORLD_LINK}_joint"),
        kind: JointKind::Fixed,
        parent: out.root,
        child,
        origin: place,
        axis: Vector3::z_axis(),
        limits: (0.0, 0.0),
        mimic: None,
    });
    out
}

/// An imported environment at real size in the world (`world_model`, as `scene.urdf` holds it)
/// and the joint that moves each of its objects: what recordings draw link by link.
#[derive(Debug, Clone)]
pub struct WorldEnvironment {
    /// The URDF file it was read from (`scene.urdf`).
    pub urdf: std::path::PathBuf,
    pub model: RobotModel,
    pub objects: Vec<EnvironmentObject>,
}

#[derive(Debug, Clone, PartialEq)]
pub struct EnvironmentObject {
    pub id: String,
    /// Index into the model's joints.
    pub joint: usize,
    /// +1 when the part opens towards the joint's positive values, −1 towards negative ones.
    pub sign: f64,
}

impl WorldEnvironment {
    pub fn object(&self, id: &str) -> Option<&EnvironmentObject> {
        self.objects.iter().find(|o| o.id == id)
    }
}
