//! An imported environment beside its scene: written as a standard URDF 1.0 file at real size
//! in the world (`scene.urdf`, its meshes as OBJ files beside it; read back by mpao, pinocchio
//! and Rerun's own URDF importer alike) with `environment.json` (the joint of each object), and
//! read back for recordings, which draw it link by link.

use crate::error::{Error, Result};
use crate::geometry::Shape;
use crate::io::dataset::obj_text;
use crate::math::Pose;
use crate::robot::model::{JointKind, RobotModel};
use std::collections::HashMap;
use std::fmt::Write as _;
use std::path::Path;

/// Numbers that round-trip, without noise like 0.30000000000000004.
fn num(v: f64) -> String {
    let s = format!("{v:.12}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" { "0".into() } else { s.into() }
}

fn attr(s: &str) -> std::borrow::Cow<'_, str> {
    quick_xml::escape::escape(s)
}

fn origin(p: &Pose) -> String {
    let t = p.translation.vector;
    let (r, pi, y) = p.rotation.euler_angles();
    format!("<origin xyz=\"{} {} {}\" rpy=\"{} {} {}\"/>", num(t.x), num(t.y), num(t.z), num(r), num(pi), num(y))
}

/// Writes `model` to `path` and its meshes, each once, into the folder `<stem>_meshes` beside
/// it (OBJ with their colours, named by link). Capsules are written as URDF 1.0 writes them: a
/// cylinder between the sphere centres and a sphere at each end (mpao reads them back as one).
pub fn write_urdf(model: &RobotModel, path: &Path) -> Result<()> {
    let stem = path.file_stem().and_then(|s| s.to_str()).unwrap_or("model");
    let dir = path.parent().unwrap_or(Path::new("."));
    let meshes_dir = format!("{stem}_meshes");
    std::fs::create_dir_all(dir.join(&meshes_dir)).map_err(|e| Error::io(dir.join(&meshes_dir), e))?;
    // A mesh shared by several elements (PartNet-Mobility repeats each visual as a collision)
    // is written once.
    let mut written: HashMap<*const crate::geometry::TriMesh, String> = HashMap::new();
    let mut s = String::new();
    let _ = writeln!(s, "<?xml version=\"1.0\"?>\n<!-- written by mpao -->\n<robot name=\"{}\">", attr(&model.name));
    for (li, l) in model.links.iter().enumerate() {
        let _ = writeln!(s, "  <link name=\"{}\">", attr(&l.name));
        for (tag, shapes) in [("visual", &l.visuals), ("collision", &l.collisions)] {
            for (k, p) in shapes.iter().enumerate() {
                let element = |s: &mut String, o: &Pose, geometry: String| {
                    let name = p.name.as_deref().map(|n| format!(" name=\"{}\"", attr(n))).unwrap_or_default();
                    let material = match (tag, p.rgba) {
                        ("visual", Some(c)) => format!(
                            "\n      <material name=\"{}_{tag}{k}\"><color rgba=\"{} {} {} {}\"/></material>",
                            attr(&l.name),
                            num(c[0] as f64),
                            num(c[1] as f64),
                            num(c[2] as f64),
                            num(c[3] as f64)
                        ),
                        _ => String::new(),
                    };
                    let _ = writeln!(
                        s,
                        "    <{tag}{name}>\n      {}\n      <geometry>{geometry}</geometry>{material}\n    </{tag}>",
                        origin(o)
                    );
                };
                match &p.shape {
                    Shape::Sphere { radius } => {
                        element(&mut s, &p.origin, format!("<sphere radius=\"{}\"/>", num(*radius)))
                    }
                    Shape::Cuboid { half_extents: h } => element(
                        &mut s,
                        &p.origin,
                        format!("<box size=\"{} {} {}\"/>", num(2.0 * h.x), num(2.0 * h.y), num(2.0 * h.z)),
                    ),
                    Shape::Cylinder { radius, half_length } => element(
                        &mut s,
                        &p.origin,
                        format!("<cylinder radius=\"{}\" length=\"{}\"/>", num(*radius), num(2.0 * half_length)),
                    ),
                    Shape::Capsule { a, b, radius } => {
                        let d = b - a;
                        let len = d.norm();
                        let sphere = format!("<sphere radius=\"{}\"/>", num(*radius));
                        let at = |c: &nalgebra::Point3<f64>| p.origin * Pose::translation(c.x, c.y, c.z);
                        if len > 1e-12 {
                            let rot = nalgebra::UnitQuaternion::rotation_between(&nalgebra::Vector3::z(), &d)
                                .unwrap_or_else(|| {
                                    nalgebra::UnitQuaternion::from_axis_angle(
                                        &nalgebra::Vector3::x_axis(),
                                        std::f64::consts::PI,
                                    )
                                });
                            let mid = nalgebra::center(a, b);
                            let o = p.origin * Pose::from_parts(mid.coords.into(), rot);
                            element(
                                &mut s,
                                &o,
                                format!("<cylinder radius=\"{}\" length=\"{}\"/>", num(*radius), num(len)),
                            );
                            element(&mut s, &at(a), sphere.clone());
                        }
                        element(&mut s, &at(b), sphere);
                    }
                    Shape::Mesh { mesh, .. } => {
                        let key = std::sync::Arc::as_ptr(mesh);
                        let file = match written.get(&key) {
                            Some(f) => f.clone(),
                            None => {
                                let base = format!("{}_{li}_{tag}{k}", crate::environment::file_safe(&l.name));
                                let (obj, mtl) = obj_text(mesh, &format!("{base}.mtl"));
                                for (ext, text) in [("obj", obj), ("mtl", mtl)] {
                                    let p = dir.join(&meshes_dir).join(format!("{base}.{ext}"));
                                    std::fs::write(&p, text).map_err(|e| Error::io(&p, e))?;
                                }
                                let f = format!("{meshes_dir}/{base}.obj");
                                written.insert(key, f.clone());
                                f
                            }
                        };
                        element(&mut s, &p.origin, format!("<mesh filename=\"{}\"/>", attr(&file)));
                    }
                }
            }
        }
        let _ = writeln!(s, "  </link>");
    }
    for j in &model.joints {
        let kind = match j.kind {
            JointKind::Revolute => "revolute",
            JointKind::Continuous => "continuous",
            JointKind::Prismatic => "prismatic",
            JointKind::Fixed => "fixed",
        };
        let a = j.axis.into_inner();
        let _ = write!(
            s,
            "  <joint name=\"{}\" type=\"{kind}\">\n    <parent link=\"{}\"/>\n    <child link=\"{}\"/>\n    {}\n",
            attr(&j.name),
            attr(&model.links[j.parent].name),
            attr(&model.links[j.child].name),
            origin(&j.origin)
        );
        if j.kind != JointKind::Fixed {
            let _ = writeln!(s, "    <axis xyz=\"{} {} {}\"/>", num(a.x), num(a.y), num(a.z));
        }
        if matches!(j.kind, JointKind::Revolute | JointKind::Prismatic) {
            let _ = writeln!(
                s,
                "    <limit lower=\"{}\" upper=\"{}\" effort=\"0\" velocity=\"0\"/>",
                num(j.limits.0),
                num(j.limits.1)
            );
        }
        if let Some(m) = &j.mimic {
            let _ = writeln!(
                s,
                "    <mimic joint=\"{}\" multiplier=\"{}\" offset=\"{}\"/>",
                attr(&m.joint),
                num(m.multiplier),
                num(m.offset)
            );
        }
        let _ = writeln!(s, "  </joint>");
    }
    let _ = writeln!(s, "</robot>");
    std::fs::write(path, s).map_err(|e| Error::io(path, e))
}

/// The file beside a scene's `scene.obj` that names its URDF and the joint of each object.
pub const ENVIRONMENT_FILE: &str = "environment.json";

/// `mpao.environment` v1: the URDF beside a scene and the joint of each of its objects.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct EnvironmentFile {
    /// The URDF's file name, beside this file.
    pub urdf: String,
    pub objects: Vec<EnvironmentEntry>,
}

/// One object of an environment: the joint that moves it and the sign of the joint values it
/// opens towards (+1 or −1).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct EnvironmentEntry {
    pub id: String,
    pub joint: String,
    pub sign: f64,
}

impl crate::io::format::Format for EnvironmentFile {
    const NAME: &'static str = "mpao.environment";
    const VERSION: u32 = 1;
}

/// Writes an imported environment into its scene folder `dir`: `scene.urdf` (the model at real
/// size in the world, `environment::world_model`) with its meshes, and `environment.json`
/// (`mpao.environment`): the URDF's file name and, per object, the joint that moves it and the
/// sign of the joint's values it opens towards.
pub fn write_environment(dir: &Path, world: &RobotModel, objects: &[crate::environment::ImportedObject]) -> Result<()> {
    write_urdf(world, &dir.join("scene.urdf"))?;
    let f = EnvironmentFile {
        urdf: "scene.urdf".into(),
        objects: objects
            .iter()
            .map(|o| EnvironmentEntry { id: o.object.id.clone(), joint: o.joint.clone(), sign: o.sign })
            .collect(),
    };
    crate::io::format::write_pretty(&dir.join(ENVIRONMENT_FILE), &f)
}

/// Reads the environment beside the scene file `scene_file` (`environment.json` in its folder),
/// if there is one: its URDF loaded as mpao loads any (visual meshes included), and each
/// object's joint. A scene without one (generated kitchens, release scenes) gives None.
pub fn load_environment(scene_file: &Path) -> Result<Option<crate::environment::WorldEnvironment>> {
    let dir = scene_file.parent().unwrap_or(Path::new("."));
    let path = dir.join(ENVIRONMENT_FILE);
    if !path.is_file() {
        return Ok(None);
    }
    let f: EnvironmentFile = crate::io::format::read(&path)?;
    // A file beside it, as `import-urdf` writes it: never a path out of the scene's folder.
    let plain = Path::new(&f.urdf).file_name().is_some_and(|n| n == std::ffi::OsStr::new(&f.urdf));
    if !plain {
        return Err(Error::invalid(&path, "urdf", format!("'{}': expected a file name beside it", f.urdf)));
    }
    // Links and joints are what recordings need of it (Rerun's importer reads the meshes).
    let opts = crate::io::urdf::LoadOptions::default();
    let urdf = dir.join(&f.urdf);
    let model = crate::io::urdf::load_urdf_file(&urdf, &opts)?.model;
    let mut objects = Vec::new();
    for e in f.objects {
        let joint = model.joints.iter().position(|j| j.name == e.joint && j.kind.is_movable()).ok_or_else(|| {
            Error::invalid(&path, "objects", format!("{}: '{}' is not a movable joint of {}", e.id, e.joint, f.urdf))
        })?;
        if !e.sign.is_finite() || e.sign.abs() != 1.0 {
            return Err(Error::invalid(&path, "objects", format!("{}: sign {}, expected 1 or -1", e.id, e.sign)));
        }
        objects.push(crate::environment::EnvironmentObject { id: e.id, joint, sign: e.sign });
    }
    Ok(Some(crate::environment::WorldEnvironment { urdf, model, objects }))
}
