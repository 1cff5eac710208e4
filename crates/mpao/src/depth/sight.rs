//! How a view sees a voxel centre: free, behind the surface its pixel sees, or outside it.

use crate::math::Pose;
use crate::render::View;
use nalgebra::Point3;

/// How one view saw a voxel centre.
pub(super) enum Seen {
    /// In its image, in front of the surface its pixel sees (or on a ray that met none).
    Free,
    /// In its image, at or behind that surface.
    Behind,
    /// Outside its image, or closer than 5 cm to the camera.
    Outside,
}

/// A view ready to classify voxel centres: its camera's inverse pose computed once
/// (`Camera::project` inverts it per call, and this runs for millions of voxels).
pub(super) struct Sight<'a> {
    view: &'a View,
    world_to_camera: Pose,
}

impl<'a> Sight<'a> {
    pub(super) fn new(view: &'a View) -> Self {
        Sight { view, world_to_camera: view.camera.pose.inverse() }
    }

    /// The voxel centre `c`, compared with the depth of the pixel it falls in. (Comparing with
    /// the nearest depth over the cube's whole image instead thickens every surface seen at a
    /// grazing angle by a voxel towards the camera: the floor then touches the robot's column.)
    pub(super) fn classify(&self, c: &Point3<f64>) -> Seen {
        let cam = &self.view.camera;
        let q = self.world_to_camera * c;
        if q.z <= 0.05 {
            return Seen::Outside;
        }
        let (u, v) = (cam.fx * q.x / q.z + cam.cx, cam.fy * q.y / q.z + cam.cy);
        let (w, h) = (cam.width as usize, cam.height as usize);
        if !(u >= 0.0 && v >= 0.0 && u < w as f64 && v < h as f64) {
            return Seen::Outside;
        }
        let d = self.view.depth[v as usize * w + u as usize];
        if d == 0.0 || (d as f64) > q.z {
            // 0: the rendered ray met no surface within `render::MAX_DEPTH` (the rooms have no
            // ceiling), so everything along it is free.
            Seen::Free
        } else {
            Seen::Behind
        }
    }
}
