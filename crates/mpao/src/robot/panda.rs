//! The default robot: a Franka Emika Panda on a vertical column, written as URDF from Franka's
//! published modified-DH kinematics, with a capsule collision model.
//!
//! `urdf(h)` writes the description for a column of height `h` (the method uses 0.25, 0.5, 1.0
//! and 1.5 m); `assets/robots/panda/panda.urdf` is its output for the default height and a test
//! keeps the two in sync. The URDF goes through the same loader as any other robot
//! (`io::robot::panda_model`).

use crate::error::Result;
use nalgebra::{UnitQuaternion, Vector3};
use std::fmt::Write;

/// Column height of the shipped `panda.urdf`.
pub const DEFAULT_MOUNT_HEIGHT: f64 = 0.5;
/// Franka's "ready" configuration, the usual start of cold IK.
pub const READY: [f64; 7] = [
    0.0,
    -std::f64::consts::FRAC_PI_4,
    0.0,
    -3.0 * std::f64::consts::FRAC_PI_4,
    0.0,
    std::f64::consts::FRAC_PI_2,
    std::f64::consts::FRAC_PI_4,
];
pub const BASE_LINK: &str = "column";
pub const TIP_FRAME: &str = "panda_hand_tcp";
pub const SRDF: &str = include_str!("../../../../assets/robots/panda/panda.srdf");
/// Column radius (m) and the gap between its collision cylinder and the floor, so standing on
/// the floor is not a collision.
pub const COLUMN_RADIUS: f64 = 0.1;
pub const COLUMN_FLOOR_GAP: f64 = 0.02;
/// Height of the top of link1's collision capsule above the mount (m): the arm is there in
/// every configuration, so nothing may overhang the column below it.
pub const LINK1_TOP: f64 = 0.45;

/// Franka's modified-DH table (Craig convention): (a_{i-1}, d_i, alpha_{i-1}) for joints 1..7,
/// then the flange (d = 0.107).
pub const DH: [(f64, f64, f64); 8] = {
    use std::f64::consts::FRAC_PI_2 as H;
    [
        (0.0, 0.333, 0.0),
        (0.0, 0.0, -H),
        (0.0, 0.316, H),
        (0.0825, 0.0, H),
        (-0.0825, 0.384, -H),
        (0.0, 0.0, H),
        (0.088, 0.0, H),
        (0.0, 0.107, 0.0),
    ]
};
/// Joint limits (rad) from Franka's datasheet.
pub const LIMITS: [(f64, f64); 7] = [
    (-2.8973, 2.8973),
    (-1.7628, 1.7628),
    (-2.8973, 2.8973),
    (-3.0718, -0.0698),
    (-2.8973, 2.8973),
    (-0.0175, 3.7525),
    (-2.8973, 2.8973),
];
const EFFORT: [f64; 7] = [87.0, 87.0, 87.0, 87.0, 12.0, 12.0, 12.0];
const VELOCITY: [f64; 7] = [2.175, 2.175, 2.175, 2.175, 2.61, 2.61, 2.61];
/// Hand: rotated -pi/4 about the flange z; TCP 0.1034 m further; fingers at 0.0584 m.
pub const HAND_YAW: f64 = -std::f64::consts::FRAC_PI_4;
pub const TCP_OFFSET: f64 = 0.1034;
pub const FINGER_OFFSET: f64 = 0.0584;
pub const FINGER_TRAVEL: f64 = 0.04;

/// Franka's own collision meshes (franka_description via example-robot-data 6.0.0, Apache-2.0;
/// `assets/robots/panda/collision/`), per link, in the link frame: the exact shapes of
/// `--collision-model meshes` (their convex hulls; the capsules enclose them).
pub const COLLISION_MESHES: &[(&str, &str, &[u8])] = &[
    ("panda_link0", "link0.stl", include_bytes!("../../../../assets/robots/panda/collision/link0.stl")),
    ("panda_link1", "link1.stl", include_bytes!("../../../../assets/robots/panda/collision/link1.stl")),
    ("panda_link2", "link2.stl", include_bytes!("../../../../assets/robots/panda/collision/link2.stl")),
    ("panda_link3", "link3.stl", include_bytes!("../../../../assets/robots/panda/collision/link3.stl")),
    ("panda_link4", "link4.stl", include_bytes!("../../../../assets/robots/panda/collision/link4.stl")),
    ("panda_link5", "link5.stl", include_bytes!("../../../../assets/robots/panda/collision/link5.stl")),
    ("panda_link6", "link6.stl", include_bytes!("../../../../assets/robots/panda/collision/link6.stl")),
    ("panda_link7", "link7.stl", include_bytes!("../../../../assets/robots/panda/collision/link7.stl")),
    ("panda_hand", "hand.stl", include_bytes!("../../../../assets/robots/panda/collision/hand.stl")),
];

/// Franka's collision boxes of the left finger (franka_description's `panda.urdf`): centre,
/// roll about x (rad), full size (m). The right finger is the same mirrored in y.
pub const FINGER_BOXES: &[([f64; 3], f64, [f64; 3])] = &[
    ([0.0, 18.5e-3, 11e-3], 0.0, [22e-3, 15e-3, 20e-3]),
    ([0.0, 6.8e-3, 2.2e-3], 0.0, [22e-3, 8.8e-3, 3.8e-3]),
    ([0.0, 15.9e-3, 28.35e-3], std::f64::consts::FRAC_PI_6, [17.5e-3, 7e-3, 23.5e-3]),
    ([0.0, 7.58e-3, 45.25e-3], 0.0, [17.5e-3, 15.2e-3, 18.5e-3]),
];

/// Collision capsules (segment a → b in the link frame, radius), fitted to cover Franka's own
/// convex collision meshes (franka_description) with a margin; see docs/panda.md.
pub const CAPSULES: &[(&str, [f64; 3], [f64; 3], f64)] = &[
    ("panda_link0", [-0.065, 0.0, 0.05], [0.0, 0.0, 0.05], 0.112),
    ("panda_link1", [0.0, 0.0, -0.17], [0.0, 0.0, -0.04], 0.084),
    ("panda_link1", [0.0, -0.06, -0.05], [0.0, -0.06, 0.0], 0.084),
    ("panda_link2", [0.0, 0.0, 0.06], [0.0, -0.05, 0.06], 0.084),
    ("panda_link2", [0.0, -0.03, 0.0], [0.0, -0.17, 0.0], 0.084),
    ("panda_link3", [0.0, 0.0, -0.1], [0.0, 0.0, 0.0], 0.092),
    ("panda_link3", [0.0825, 0.0, 0.0], [0.0825, 0.05, 0.0], 0.092),
    ("panda_link4", [0.0, 0.0, 0.0], [0.0, 0.0, 0.05], 0.095),
    ("panda_link4", [-0.0825, 0.0, 0.0], [-0.0825, 0.06, 0.0], 0.095),
    ("panda_link5", [0.0, 0.0, -0.23], [0.0, 0.0, 0.0], 0.083),
    ("panda_link5", [0.0, 0.075, -0.22], [0.0, 0.075, -0.09], 0.068),
    ("panda_link5", [0.0, 0.0, 0.0], [0.0, 0.07, 0.0], 0.073),
    ("panda_link6", [0.0, 0.0, 0.0], [0.09, 0.0, 0.0], 0.086),
    ("panda_link7", [0.0, 0.0, 0.075], [0.04, 0.04, 0.075], 0.06),
    ("panda_hand", [0.0, -0.09, 0.02], [0.0, 0.09, 0.02], 0.055),
    ("panda_leftfinger", [0.0, 0.012, 0.012], [0.0, 0.012, 0.045], 0.024),
    ("panda_rightfinger", [0.0, -0.012, 0.012], [0.0, -0.012, 0.045], 0.024),
];

fn capsule_xml(out: &mut String, tag: &str, a: [f64; 3], b: [f64; 3], r: f64, material: bool) {
    let (a, b) = (Vector3::from(a), Vector3::from(b));
    let d = b - a;
    let mid = (a + b) / 2.0;
    let len = d.norm();
    let rot = if len < 1e-12 {
        UnitQuaternion::identity()
    } else {
        UnitQuaternion::rotation_between(&Vector3::z(), &d).unwrap_or_else(|| {
            // Anti-parallel to z: half a turn about x.
            UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI)
        })
    };
    let (r0, p0, y0) = rot.euler_angles();
    let material = if material { "\n      <material name=\"panda_white\"/>" } else { "" };
    let sphere = |out: &mut String, c: Vector3<f64>| {
        let _ = writeln!(
            out,
            "    <{tag}>\n      <origin xyz=\"{} {} {}\"/>\n      <geometry><sphere radius=\"{}\"/></geometry>{material}\n    </{tag}>",
            f(c.x),
            f(c.y),
            f(c.z),
            f(r)
        );
    };
    if len < 1e-12 {
        sphere(out, mid);
        return;
    }
    // URDF 1.0 has no capsule (ROS's urdfdom and pinocchio reject it): a cylinder between the
    // sphere centres and a sphere at each end, the same solid, which mpao reads back as one
    // capsule (io::urdf).
    let _ = writeln!(out, "    <{tag}>");
    let _ = writeln!(
        out,
        "      <origin xyz=\"{} {} {}\" rpy=\"{} {} {}\"/>",
        f(mid.x),
        f(mid.y),
        f(mid.z),
        f(r0),
        f(p0),
        f(y0)
    );
    let _ = writeln!(out, "      <geometry><cylinder radius=\"{}\" length=\"{}\"/></geometry>{material}", f(r), f(len));
    let _ = writeln!(out, "    </{tag}>");
    sphere(out, a);
    sphere(out, b);
}

/// Numbers printed with enough digits to round-trip, without noise like 0.30000000000000004.
fn f(v: f64) -> String {
    let s = format!("{:.12}", v);
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" { "0".to_string() } else { s.to_string() }
}

fn link_xml(out: &mut String, name: &str) {
    let _ = writeln!(out, "  <link name=\"{name}\">");
    for &(_, a, b, r) in CAPSULES.iter().filter(|c| c.0 == name) {
        capsule_xml(out, "visual", a, b, r, true);
        capsule_xml(out, "collision", a, b, r, false);
    }
    let _ = writeln!(out, "  </link>");
}

/// Column heights the model supports (m): above the floor gap, at most 3 m.
pub fn check_mount_height(h: f64) -> Result<()> {
    if (0.05..=3.0).contains(&h) {
        Ok(())
    } else {
        Err(crate::Error::flag(format!("--base-height {h}: expected a column height in metres, 0.05 to 3")))
    }
}

/// The URDF text for a column of height `mount_height` (m).
pub fn urdf(mount_height: f64) -> String {
    let h = mount_height;
    let mut s = String::new();
    let _ = writeln!(s, "<?xml version=\"1.0\"?>");
    let _ = writeln!(
        s,
        "<!-- Franka Emika Panda on a {} m column. Generated by `mpao robot urdf` (base height {} m)",
        f(h),
        f(h)
    );
    let _ = writeln!(
        s,
        "     from Franka's published modified-DH parameters; collision model: capsules, each written as a"
    );
    let _ = writeln!(s, "     cylinder and two end spheres (standard URDF 1.0 geometry). -->");
    let _ = writeln!(s, "<robot name=\"panda_column\">");
    let _ = writeln!(s, "  <material name=\"panda_white\"><color rgba=\"0.92 0.92 0.92 1\"/></material>");
    let _ = writeln!(s, "  <material name=\"column_grey\"><color rgba=\"0.35 0.35 0.38 1\"/></material>");
    // Column: floor (z = 0) to the arm's mounting flange (z = h).
    let _ = writeln!(s, "  <link name=\"{BASE_LINK}\">");
    let _ = writeln!(
        s,
        "    <visual>\n      <origin xyz=\"0 0 {}\"/>\n      <geometry><cylinder radius=\"{}\" length=\"{}\"/></geometry>\n      <material name=\"column_grey\"/>\n    </visual>",
        f(h / 2.0),
        f(COLUMN_RADIUS),
        f(h)
    );
    let ch = h - COLUMN_FLOOR_GAP;
    let _ = writeln!(
        s,
        "    <collision>\n      <origin xyz=\"0 0 {}\"/>\n      <geometry><cylinder radius=\"{}\" length=\"{}\"/></geometry>\n    </collision>",
        f(COLUMN_FLOOR_GAP + ch / 2.0),
        f(COLUMN_RADIUS),
        f(ch)
    );
    let _ = writeln!(s, "  </link>");
    let _ = writeln!(
        s,
        "  <joint name=\"column_mount\" type=\"fixed\">\n    <parent link=\"{BASE_LINK}\"/>\n    <child link=\"panda_link0\"/>\n    <origin xyz=\"0 0 {}\" rpy=\"0 0 0\"/>\n  </joint>",
        f(h)
    );
    link_xml(&mut s, "panda_link0");
    for (i, &(a, d, alpha)) in DH.iter().enumerate() {
        let child = format!("panda_link{}", i + 1);
        link_xml(&mut s, &child);
        // Modified DH: Rx(alpha) Tx(a) Rz(theta) Tz(d) = origin(Rx(alpha), (a, -d sin alpha, d cos alpha)) Rz(theta).
        let xyz = [a, -d * alpha.sin(), d * alpha.cos()];
        let origin = format!("<origin xyz=\"{} {} {}\" rpy=\"{} 0 0\"/>", f(xyz[0]), f(xyz[1]), f(xyz[2]), f(alpha));
        if i < 7 {
            let (lo, hi) = LIMITS[i];
            let _ = writeln!(
                s,
                "  <joint name=\"panda_joint{}\" type=\"revolute\">\n    <parent link=\"panda_link{i}\"/>\n    <child link=\"{child}\"/>\n    {origin}\n    <axis xyz=\"0 0 1\"/>\n    <limit lower=\"{}\" upper=\"{}\" effort=\"{}\" velocity=\"{}\"/>\n  </joint>",
                i + 1,
                f(lo),
                f(hi),
                f(EFFORT[i]),
                f(VELOCITY[i])
            );
        } else {
            let _ = writeln!(
                s,
                "  <joint name=\"panda_joint8\" type=\"fixed\">\n    <parent link=\"panda_link7\"/>\n    <child link=\"{child}\"/>\n    {origin}\n  </joint>"
            );
        }
    }
    link_xml(&mut s, "panda_hand");
    let _ = writeln!(
        s,
        "  <joint name=\"panda_hand_joint\" type=\"fixed\">\n    <parent link=\"panda_link8\"/>\n    <child link=\"panda_hand\"/>\n    <origin xyz=\"0 0 0\" rpy=\"0 0 {}\"/>\n  </joint>",
        f(HAND_YAW)
    );
    let _ = writeln!(s, "  <link name=\"{TIP_FRAME}\"/>");
    let _ = writeln!(
        s,
        "  <joint name=\"panda_hand_tcp_joint\" type=\"fixed\">\n    <parent link=\"panda_hand\"/>\n    <child link=\"{TIP_FRAME}\"/>\n    <origin xyz=\"0 0 {}\" rpy=\"0 0 0\"/>\n  </joint>",
        f(TCP_OFFSET)
    );
    for (side, sign, mimic) in [("left", 1.0, false), ("right", -1.0, true)] {
        let link = format!("panda_{side}finger");
        link_xml(&mut s, &link);
        let n = if mimic { 2 } else { 1 };
        let _ = write!(
            s,
            "  <joint name=\"panda_finger_joint{n}\" type=\"prismatic\">\n    <parent link=\"panda_hand\"/>\n    <child link=\"{link}\"/>\n    <origin xyz=\"0 0 {}\" rpy=\"0 0 0\"/>\n    <axis xyz=\"0 {} 0\"/>\n    <limit lower=\"0\" upper=\"{}\" effort=\"20\" velocity=\"0.2\"/>\n",
            f(FINGER_OFFSET),
            f(sign),
            f(FINGER_TRAVEL)
        );
        if mimic {
            let _ = writeln!(s, "    <mimic joint=\"panda_finger_joint1\"/>");
        }
        let _ = writeln!(s, "  </joint>");
    }
    let _ = writeln!(s, "</robot>");
    s
}
