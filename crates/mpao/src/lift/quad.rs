//! The clicked face quadrilateral and handle line in the image: corner order, bounds, area,
//! inside tests and distances.

use super::Quad;

/// The corners in order around their centroid (image angle), starting anywhere.
pub fn order_quad(q: &[[f64; 2]; 4]) -> [[f64; 2]; 4] {
    let c = q.iter().fold([0.0, 0.0], |a, p| [a[0] + p[0] / 4.0, a[1] + p[1] / 4.0]);
    let mut v = *q;
    v.sort_by(|a, b| (a[1] - c[1]).atan2(a[0] - c[0]).total_cmp(&(b[1] - c[1]).atan2(b[0] - c[0])));
    v
}

/// The image box (min, max corners) of a quadrilateral.
pub fn quad_bounds(q: &Quad) -> ([f64; 2], [f64; 2]) {
    q.iter().fold(([f64::MAX; 2], [f64::MIN; 2]), |(lo, hi), p| {
        ([lo[0].min(p[0]), lo[1].min(p[1])], [hi[0].max(p[0]), hi[1].max(p[1])])
    })
}

/// Area (px²) of a quadrilateral whose corners are in order around it (`order_quad`).
pub fn quad_area(q: &Quad) -> f64 {
    0.5 * (0..4).map(|i| q[i][0] * q[(i + 1) % 4][1] - q[(i + 1) % 4][0] * q[i][1]).sum::<f64>().abs()
}

/// Whether an image point lies inside a quadrilateral whose corners are in order around it
/// (`order_quad`).
pub fn point_in_quad(poly: &Quad, p: [f64; 2]) -> bool {
    inside(poly, p[0], p[1])
}

pub(super) fn inside(poly: &[[f64; 2]; 4], x: f64, y: f64) -> bool {
    let mut c = false;
    for i in 0..4 {
        let (a, b) = (poly[i], poly[(i + 1) % 4]);
        if (a[1] > y) != (b[1] > y) && x < (b[0] - a[0]) * (y - a[1]) / (b[1] - a[1]) + a[0] {
            c = !c;
        }
    }
    c
}

pub(super) fn seg_dist(p: [f64; 2], a: [f64; 2], b: [f64; 2]) -> f64 {
    let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
    let l2 = dx * dx + dy * dy;
    let t = if l2 > 0.0 { (((p[0] - a[0]) * dx + (p[1] - a[1]) * dy) / l2).clamp(0.0, 1.0) } else { 0.0 };
    ((p[0] - a[0] - t * dx).powi(2) + (p[1] - a[1] - t * dy).powi(2)).sqrt()
}
