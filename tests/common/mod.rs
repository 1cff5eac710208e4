//! Fixtures shared by integration tests.
#![allow(dead_code)]

use mpao::object::{ArticulatedObject, ArticulationType, Category, Handle, HandleKind};
use nalgebra::{Point3, Vector3};

/// A free-standing drawer: front 0.4 m × 0.2 m at y = 1.0 facing -y, handle bar at 0.63 m,
/// 0.4 m deep, 0.25 m travel.
pub fn drawer() -> ArticulatedObject {
    ArticulatedObject {
        id: "drawer".into(),
        scene: "test".into(),
        category: Category::Drawer,
        articulation: ArticulationType::Prismatic,
        face: [
            Point3::new(-0.2, 1.0, 0.5),
            Point3::new(0.2, 1.0, 0.5),
            Point3::new(0.2, 1.0, 0.7),
            Point3::new(-0.2, 1.0, 0.7),
        ],
        handle: Handle {
            point: Point3::new(0.0, 0.96, 0.63),
            kind: HandleKind::Bar,
            direction: Some(Vector3::x_axis()),
            length: 0.2,
        },
        axis: None,
        range: 0.25,
        thickness: 0.4,
    }
}
