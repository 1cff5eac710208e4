//! The face plane from the face pixels' points: RANSAC among planes of the annotation's
//! orientation, then a total-least-squares fit on the inliers.

use super::INLIER;
use crate::object::ArticulationType;
use nalgebra::{Matrix3, Point3, SymmetricEigen, Vector3};

/// A plane: unit normal and offset (n · x = d).
#[derive(Debug, Clone, Copy)]
pub(super) struct Plane {
    pub(super) n: Vector3<f64>,
    pub(super) d: f64,
}

impl Plane {
    pub(super) fn dist(&self, p: &Point3<f64>) -> f64 {
        self.n.dot(&p.coords) - self.d
    }

    /// Where the ray (origin, direction) meets the plane, if in front.
    pub(super) fn hit(&self, o: &Point3<f64>, dir: &Vector3<f64>) -> Option<Point3<f64>> {
        let den = self.n.dot(dir);
        if den.abs() < 1e-9 {
            return None;
        }
        let t = (self.d - self.n.dot(&o.coords)) / den;
        (t > 0.0).then(|| o + dir * t)
    }
}

/// The orientation a face's plane must have, from the annotation's type: fronts (drawers,
/// doors, down-hinges) are vertical, lids horizontal; without a type, any.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) enum Facing {
    Front,
    Top,
    Any,
}

impl Facing {
    pub(super) fn of(t: Option<ArticulationType>) -> Self {
        match t {
            None => Facing::Any,
            Some(ArticulationType::UpHinge) => Facing::Top,
            Some(_) => Facing::Front,
        }
    }

    /// Whether a unit normal is within `RANSAC_ORIENTATION` of this facing.
    pub(super) fn admits(self, n: &Vector3<f64>) -> bool {
        let lim = RANSAC_ORIENTATION.to_radians();
        match self {
            Facing::Front => n.z.abs() <= lim.sin(),
            Facing::Top => n.z.abs() >= lim.cos(),
            Facing::Any => true,
        }
    }

    pub(super) fn describe(self) -> &'static str {
        match self {
            Facing::Front => "of a vertical front",
            Facing::Top => "of a horizontal lid",
            Facing::Any => "at all",
        }
    }
}

/// Plane hypotheses RANSAC draws, the points each is scored on, and how far from the facing's
/// orientation (deg) a hypothesis may lie — beyond the 15° the normal is later snapped within,
/// so that depth noise on three points does not reject the face's plane.
pub(super) const RANSAC_HYPOTHESES: usize = 400;
pub(super) const RANSAC_SCORED: usize = 4000;
pub(super) const RANSAC_ORIENTATION: f64 = 25.0;

/// Per facing, the plane through three face points with the most points within `INLIER` among
/// an even subsample, of that facing's orientation, and its support. One set of draws serves
/// every facing (each hypothesis is scored once). Seeded by the point count: the same pixels
/// give the same planes.
pub(super) fn ransac<const N: usize>(points: &[Point3<f64>], facings: [Facing; N]) -> [Option<(usize, Plane)>; N] {
    use rand::{Rng, SeedableRng};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(points.len() as u64);
    let stride = points.len().div_ceil(RANSAC_SCORED).max(1);
    let scored: Vec<Point3<f64>> = points.iter().step_by(stride).copied().collect();
    let mut best: [Option<(usize, Plane)>; N] = [None; N];
    for _ in 0..RANSAC_HYPOTHESES {
        let [a, b, c] = [0; 3].map(|_| points[rng.random_range(0..points.len())]);
        let Some(n) = (b - a).cross(&(c - a)).try_normalize(1e-12) else { continue };
        if !facings.iter().any(|f| f.admits(&n)) {
            continue;
        }
        let p = Plane { n, d: n.dot(&a.coords) };
        let support = scored.iter().filter(|q| p.dist(q).abs() <= INLIER).count();
        for (f, b) in facings.iter().zip(best.iter_mut()) {
            if f.admits(&n) && b.as_ref().is_none_or(|(s, _)| support > *s) {
                *b = Some((support, p));
            }
        }
    }
    best
}

/// Total least squares plane of points.
pub(super) fn fit(points: &[Point3<f64>]) -> Plane {
    let c = points.iter().fold(Vector3::zeros(), |a, p| a + p.coords) / points.len() as f64;
    let mut m = Matrix3::zeros();
    for p in points {
        let d = p.coords - c;
        m += d * d.transpose();
    }
    let e = SymmetricEigen::new(m);
    let k = e.eigenvalues.imin();
    let n = e.eigenvectors.column(k).into_owned().normalize();
    Plane { n, d: n.dot(&c) }
}
