//! The voxel grid of depth obstacles: its construction from surface points and views, its
//! distance transform and block minima, and the queries (`Obstacles`) against it.

use super::edt::{BLOCK, block_minima, edt_3d};
use super::sight::{Seen, Sight};
use super::*;

/// The occupied voxels of depth images, with their distance transform.
pub struct DepthObstacles {
    voxel: f64,
    /// Centre of voxel (0, 0, 0): a multiple of `voxel` on every axis.
    origin: Point3<f64>,
    dims: [usize; 3],
    /// Per voxel (x fastest): distance (m) from its centre to the nearest occupied centre; 0 =
    /// occupied.
    dist: Vec<f32>,
    /// Per block of `BLOCK`³ voxels (x fastest): the least `dist` in it (0: a voxel in it is
    /// occupied). A lower bound that decides most clearance tests and skips empty runs of the
    /// scans from a table small enough to stay in cache; `dist` (MBs) decides the rest.
    coarse: Vec<f32>,
    /// Blocks per axis.
    blocks: [usize; 3],
    /// Per occupied voxel: the mean normal of its points.
    normals: HashMap<usize, Vector3<f64>>,
    /// Points that marked a voxel.
    pub points: usize,
    /// Occupied voxels that hold no point: unseen space taken as occupied (`Unseen`). A ray
    /// that meets one first sees it facing against the ray: for base placement's upward rays an
    /// overhang, which fails a base only when low. (Facing up, the column would stand "inside a
    /// solid" under every unseen voxel high above it: with `Unseen::Unknown` every base failed;
    /// a solid the column really stands in has its inside occupied too, and the column's own
    /// shape meets it.)
    pub unseen: usize,
}

impl std::fmt::Debug for DepthObstacles {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "DepthObstacles({} points, {} voxels of {} m, {} of them unseen)",
            self.points,
            self.occupied(),
            self.voxel,
            self.unseen
        )
    }
}

impl DepthObstacles {
    /// Voxelises `points` that lie inside `bounds` (min, max corners, world) and are not
    /// excluded. None when no point is left (nothing seen: no obstacle at all is not an error of
    /// the geometry, but callers should say so).
    pub fn new(
        points: &[SurfacePoint],
        bounds: (Point3<f64>, Point3<f64>),
        exclude: &PointTest<'_>,
        voxel: f64,
    ) -> Option<Self> {
        Self::build(points, bounds, exclude, voxel, None)
    }

    /// The obstacles that `views` show of `obj`'s surroundings within `bounds`: their surface
    /// points outside the part's region and, unless `unseen` is free, the voxels of `bounds`
    /// outside the part's region that no view saw free (`Unseen`). None when no point is left.
    pub fn from_views(
        views: &[View],
        bounds: (Point3<f64>, Point3<f64>),
        obj: &ArticulatedObject,
        voxel: f64,
        unseen: Unseen,
    ) -> Option<Self> {
        let points: Vec<SurfacePoint> = views.iter().flat_map(surface_points).collect();
        let inside = part_region(obj);
        if unseen == Unseen::Free {
            return Self::new(&points, bounds, &inside, voxel);
        }
        // The region's own test may query a mesh: its box first, for millions of voxels.
        let (plo, phi) = part_region_bounds(obj);
        let in_part = |p: &Point3<f64>| (0..3).all(|k| p[k] >= plo[k] && p[k] <= phi[k]) && inside(p);
        let sights: Vec<Sight> = views.iter().map(Sight::new).collect();
        let occupy = |c: &Point3<f64>| {
            let mut behind = false;
            for s in &sights {
                match s.classify(c) {
                    Seen::Free => return false,
                    Seen::Behind => behind = true,
                    Seen::Outside => {}
                }
            }
            unseen == Unseen::Unknown || behind
        };
        Self::build(&points, bounds, &in_part, voxel, Some(&occupy))
    }

    /// The grid: the points' voxels and, with `occupy`, every other voxel of `bounds` outside
    /// the excluded region whose centre it calls occupied; then the distance transform.
    fn build(
        points: &[SurfacePoint],
        bounds: (Point3<f64>, Point3<f64>),
        exclude: &PointTest<'_>,
        voxel: f64,
        occupy: Option<&PointTest<'_>>,
    ) -> Option<Self> {
        let (blo, bhi) = bounds;
        let kept: Vec<&SurfacePoint> = points
            .iter()
            .filter(|s| {
                let p = &s.point;
                (0..3).all(|k| p[k] >= blo[k] && p[k] <= bhi[k]) && !exclude(p)
            })
            .collect();
        let first = kept.first()?;
        let cell = |p: &Point3<f64>| p.coords.map(|x| (x / voxel).round());
        let (mut lo, mut hi) = (cell(&first.point), cell(&first.point));
        if occupy.is_some() {
            // Unseen space fills the bounds: the grid spans them (rounding keeps every point's cell).
            (lo, hi) = (cell(&blo), cell(&bhi));
        }
        for s in &kept {
            let c = cell(&s.point);
            lo = lo.inf(&c);
            hi = hi.sup(&c);
        }
        let origin = Point3::from(lo * voxel);
        let dims = [0, 1, 2].map(|k| (hi[k] - lo[k]) as usize + 1);
        let n = dims[0] * dims[1] * dims[2];
        let mut sq = vec![FAR; n];
        let mut normals: HashMap<usize, Vector3<f64>> = HashMap::new();
        for s in &kept {
            let c = cell(&s.point) - lo;
            let i = (c.z as usize * dims[1] + c.y as usize) * dims[0] + c.x as usize;
            sq[i] = 0.0;
            *normals.entry(i).or_insert_with(Vector3::zeros) += s.normal;
        }
        for v in normals.values_mut() {
            *v = v.try_normalize(1e-12).unwrap_or_else(Vector3::z);
        }
        let mut unseen = 0;
        if let Some(occupy) = occupy {
            use rayon::prelude::*;
            let layer = dims[0] * dims[1];
            unseen = sq
                .par_chunks_mut(layer)
                .enumerate()
                .map(|(z, cells)| {
                    let mut marked = 0;
                    for (j, d) in cells.iter_mut().enumerate() {
                        let (x, y) = (j % dims[0], j / dims[0]);
                        let c = origin + Vector3::new(x as f64, y as f64, z as f64) * voxel;
                        if *d != 0.0 && !exclude(&c) && occupy(&c) {
                            *d = 0.0;
                            marked += 1;
                        }
                    }
                    marked
                })
                .sum();
        }
        edt_3d(&mut sq, dims);
        let dist: Vec<f32> = {
            use rayon::prelude::*;
            sq.par_iter().map(|&d| (d.sqrt() * voxel) as f32).collect()
        };
        let (coarse, blocks) = block_minima(&dist, dims);
        Some(DepthObstacles { voxel, origin, dims, dist, coarse, blocks, normals, points: kept.len(), unseen })
    }

    /// Occupied voxels.
    pub fn occupied(&self) -> usize {
        self.normals.len() + self.unseen
    }

    pub fn voxel(&self) -> f64 {
        self.voxel
    }

    /// Centres of the occupied voxels (world), in grid order.
    pub fn occupied_centres(&self) -> Vec<Point3<f64>> {
        (0..self.dist.len()).filter(|&i| self.dist[i] == 0.0).map(|i| self.centre_of(i)).collect()
    }

    /// The obstacles as recordings draw them (`drawn_centres` and the voxel side).
    pub fn drawing(&self) -> DepthDrawing {
        let (seen, unseen) = self.drawn_centres();
        DepthDrawing { seen, unseen, voxel: self.voxel() }
    }

    /// Centres of the voxels a viewer draws: those holding seen points, and the unseen ones
    /// that face free space across a face (the surface of the unseen space; the millions inside
    /// it, and those on the grid's own boundary, would hide the scene).
    pub fn drawn_centres(&self) -> (Vec<Point3<f64>>, Vec<Point3<f64>>) {
        let mut seen: Vec<usize> = self.normals.keys().copied().collect();
        seen.sort_unstable();
        let [nx, ny, nz] = self.dims;
        let free = |x: usize, y: usize, z: usize| self.dist[self.index([x, y, z])] != 0.0;
        let shell = (0..self.dist.len()).filter(|&i| {
            let (x, y, z) = (i % nx, (i / nx) % ny, i / (nx * ny));
            self.dist[i] == 0.0
                && !self.normals.contains_key(&i)
                && ((x > 0 && free(x - 1, y, z))
                    || (x + 1 < nx && free(x + 1, y, z))
                    || (y > 0 && free(x, y - 1, z))
                    || (y + 1 < ny && free(x, y + 1, z))
                    || (z > 0 && free(x, y, z - 1))
                    || (z + 1 < nz && free(x, y, z + 1)))
        });
        let shell: Vec<Point3<f64>> =
            if self.unseen == 0 { Vec::new() } else { shell.map(|i| self.centre_of(i)).collect() };
        (seen.into_iter().map(|i| self.centre_of(i)).collect(), shell)
    }

    fn centre_of(&self, i: usize) -> Point3<f64> {
        let [nx, ny, _] = self.dims;
        let (x, y, z) = (i % nx, (i / nx) % ny, i / (nx * ny));
        self.origin + Vector3::new(x as f64, y as f64, z as f64) * self.voxel
    }

    fn index(&self, c: [usize; 3]) -> usize {
        (c[2] * self.dims[1] + c[1]) * self.dims[0] + c[0]
    }

    /// Half a voxel cube's diagonal: how far a point of a cube lies from its centre at most.
    fn half_diagonal(&self) -> f64 {
        self.voxel * 0.5 * 3f64.sqrt()
    }

    /// The block (`coarse`'s index) of a cell.
    fn block_of(&self, c: [usize; 3]) -> usize {
        (c[2] / BLOCK * self.blocks[1] + c[1] / BLOCK) * self.blocks[0] + c[0] / BLOCK
    }

    /// The cell whose centre is nearest to `p`, clamped into the grid.
    fn nearest_cell(&self, p: &Point3<f64>) -> [usize; 3] {
        let cell = |k: usize| round_index((p[k] - self.origin[k]) / self.voxel).min(self.dims[k] - 1);
        [cell(0), cell(1), cell(2)]
    }

    /// Whether the clearance of `p` is at most `limit`, the clearance being a lower bound of the
    /// distance from `p` to every occupied cube: the nearest cell's distance less `p`'s offset
    /// from its centre and a cube's half diagonal. The block's least distance in its place is
    /// no greater, and so (rounding is monotone) is every step of the same arithmetic: when
    /// even that is above `limit`, so is the clearance, and the fine grid is not read. The
    /// screen compares squares, with a margin (1 nm) far above the rounding of either form.
    fn clearance_within(&self, p: &Point3<f64>, limit: f64) -> bool {
        let c = self.nearest_cell(p);
        let centre = self.origin + Vector3::new(c[0] as f64, c[1] as f64, c[2] as f64) * self.voxel;
        let (off2, hd) = ((p - centre).norm_squared(), self.half_diagonal());
        let room = self.coarse[self.block_of(c)] as f64 - hd - limit - 1e-9;
        if room > 0.0 && off2 < room * room {
            return false;
        }
        self.dist[self.index(c)] as f64 - off2.sqrt() - hd <= limit
    }

    /// Quick test of the capsule (segment a–b, radius r): None when it certainly touches no
    /// occupied cube, else the box (world) that holds every cube it could touch — around the
    /// samples whose clearance does not rule a contact out (a touching cube lies within r plus
    /// half the sample spacing of some sample, its centre within a half diagonal more).
    fn capsule_suspects(&self, a: &Point3<f64>, b: &Point3<f64>, r: f64) -> Option<(Point3<f64>, Point3<f64>)> {
        let len = (b - a).norm();
        let h = self.voxel;
        // First with half the spacing's upper bound (h / 2, and 1 nm for the rounding of
        // len / n): far then is far with the samples' own `half` too (the test is monotone in
        // its limit), and most capsules are decided before the division.
        if self.segment_far(a, b, len, r + h / 2.0 + 1e-9) {
            return None;
        }
        let n = (len / h).ceil().max(1.0) as usize;
        let half = len / n as f64 / 2.0;
        if self.segment_far(a, b, len, r + half) {
            return None;
        }
        let grow = Vector3::repeat(r + half + self.half_diagonal());
        let mut bx: Option<(Point3<f64>, Point3<f64>)> = None;
        for j in 0..=n {
            let s = a + (b - a) * (j as f64 / n as f64);
            if self.clearance_within(&s, r + half) {
                let (lo, hi) = (s - grow, s + grow);
                bx = Some(match bx {
                    None => (lo, hi),
                    Some((l, u)) => (l.inf(&lo), u.sup(&hi)),
                });
            }
        }
        bx
    }

    /// Whether every sample of the segment a–b (length `len`) has a clearance above `limit`,
    /// from one lookup at its midpoint. With the segment inside the grid's cubes each sample is
    /// within a half diagonal of its cell's centre, and so is the midpoint; the distance
    /// transform changes no faster than the centres move apart; so a sample's clearance is at
    /// least the midpoint cell's distance less four half diagonals and half the length. The
    /// margin (10 µm plus a millionth of the distance) is far above the f32 rounding of the
    /// distances and the f64 rounding of the samples.
    fn segment_far(&self, a: &Point3<f64>, b: &Point3<f64>, len: f64, limit: f64) -> bool {
        let half = self.voxel / 2.0;
        let inside = (0..3).all(|k| {
            let hi = self.origin[k] + (self.dims[k] - 1) as f64 * self.voxel + half;
            a[k].min(b[k]) - 1e-9 >= self.origin[k] - half && a[k].max(b[k]) + 1e-9 <= hi
        });
        if !inside {
            return false;
        }
        let c = self.nearest_cell(&(a + (b - a) * 0.5));
        let hd = self.half_diagonal();
        // Any lower bound of the midpoint cell's distance will do: the block's least (in cache)
        // first, the cell's own when that is not enough.
        let far = |d: f64| d - 4.0 * hd - len / 2.0 - limit > 1e-5 + 1e-6 * d;
        far(self.coarse[self.block_of(c)] as f64) || far(self.dist[self.index(c)] as f64)
    }

    /// Exact test: the first occupied cube that `shape` at `pose` intersects, by its centre,
    /// among those within the shape's box (and `within`, when given), in grid order.
    fn exact_contact(
        &self,
        pose: &Pose,
        shape: &dyn Shape,
        within: Option<(Point3<f64>, Point3<f64>)>,
    ) -> Option<Point3<f64>> {
        let ranges = self.scan_ranges(&shape.compute_aabb(&parry_pose(pose)), within);
        self.first_occupied(ranges, self.cube_test(pose, shape))
    }

    /// Whether `shape` at `pose` touches the cube centred at a point. Cubes are screened by
    /// their centre's distance to the shape's core (a capsule's segment, else its bounding
    /// sphere's centre): beyond the radius plus the cube's half diagonal they cannot touch; a
    /// capsule containing the centre certainly touches; parry decides the rest.
    fn cube_test<'a>(&self, pose: &Pose, shape: &'a dyn Shape) -> impl Fn(&Point3<f64>) -> bool + 'a {
        let pp = parry_pose(pose);
        let hd = self.half_diagonal();
        let p = |v: PV| Point3::new(v.x as f64, v.y as f64, v.z as f64);
        let (a, b, r, solid_core) = match shape.as_capsule() {
            Some(c) => (pose * p(c.segment.a), pose * p(c.segment.b), c.radius as f64, true),
            None => {
                let s = shape.compute_bounding_sphere(&pp);
                (p(s.center), p(s.center), s.radius as f64, shape.as_ball().is_some())
            }
        };
        let ab = b - a;
        let len2 = ab.norm_squared();
        let h = (self.voxel / 2.0) as f32;
        let cube = Cuboid::new(PV::new(h, h, h));
        move |c: &Point3<f64>| {
            let t = if len2 > 0.0 { ((c - a).dot(&ab) / len2).clamp(0.0, 1.0) } else { 0.0 };
            let dc = (c - (a + ab * t)).norm();
            if dc > r + hd {
                return false;
            }
            if solid_core && dc <= r {
                return true;
            }
            let cp = parry3d::math::Pose::from_translation(PV::new(c.x as f32, c.y as f32, c.z as f32));
            parry3d::query::intersection_test(&pp, shape, &cp, &cube).is_ok_and(|r| r.intersecting)
        }
    }

    /// The cells (inclusive ranges per axis; empty as (1, 0)) whose cubes may meet `aabb`,
    /// within `within` when given.
    fn scan_ranges(
        &self,
        aabb: &parry3d::bounding_volume::Aabb,
        within: Option<(Point3<f64>, Point3<f64>)>,
    ) -> [(usize, usize); 3] {
        let half = self.voxel / 2.0;
        [0, 1, 2].map(|k| {
            let (mut lo, mut hi) = (aabb.mins[k] as f64 - half, aabb.maxs[k] as f64 + half);
            if let Some((wl, wh)) = within {
                lo = lo.max(wl[k]);
                hi = hi.min(wh[k]);
            }
            let lo = ((lo - self.origin[k]) / self.voxel).ceil().max(0.0) as usize;
            let hi = ((hi - self.origin[k]) / self.voxel).floor();
            if hi < 0.0 { (1, 0) } else { (lo, (hi as usize).min(self.dims[k] - 1)) }
        })
    }

    /// The centre of the first occupied cell of `ranges`, in grid order (x fastest), that
    /// passes `test`. Blocks without an occupied cell are stepped over whole.
    fn first_occupied(&self, ranges: [(usize, usize); 3], test: impl Fn(&Point3<f64>) -> bool) -> Option<Point3<f64>> {
        let [rx, ry, rz] = ranges;
        for z in rz.0..=rz.1 {
            for y in ry.0..=ry.1 {
                // The row's first block; x's is `x / BLOCK` further on.
                let row = self.block_of([0, y, z]);
                let mut x = rx.0;
                while x <= rx.1 {
                    if self.coarse[row + x / BLOCK] != 0.0 {
                        x = (x / BLOCK + 1) * BLOCK;
                        continue;
                    }
                    let i = self.index([x, y, z]);
                    x += 1;
                    if self.dist[i] == 0.0 {
                        let c = self.centre_of(i);
                        if test(&c) {
                            return Some(c);
                        }
                    }
                }
            }
        }
        None
    }
}

impl Obstacles for DepthObstacles {
    fn contact(&self, pose: &Pose, shape: &dyn Shape) -> Option<Point3<f64>> {
        match shape.as_capsule() {
            Some(c) => {
                let p = |v: PV| pose * Point3::new(v.x as f64, v.y as f64, v.z as f64);
                let within = self.capsule_suspects(&p(c.segment.a), &p(c.segment.b), c.radius as f64)?;
                self.exact_contact(pose, shape, Some(within))
            }
            None => {
                let s = shape.compute_bounding_sphere(&parry_pose(pose));
                let c = s.center;
                if !self.clearance_within(&Point3::new(c.x as f64, c.y as f64, c.z as f64), s.radius as f64) {
                    return None;
                }
                self.exact_contact(pose, shape, None)
            }
        }
    }

    fn ray_hit(&self, origin: Point3<f64>, dir: Vector3<f64>, max: f64) -> Option<(f64, Vector3<f64>)> {
        let half = self.voxel / 2.0;
        // Clip the ray to the grid's box of cubes.
        let (mut t0, mut t1) = (0.0f64, max);
        for k in 0..3 {
            let lo = self.origin[k] - half;
            let hi = self.origin[k] + (self.dims[k] - 1) as f64 * self.voxel + half;
            if dir[k].abs() < 1e-12 {
                if origin[k] < lo || origin[k] > hi {
                    return None;
                }
            } else {
                let (a, b) = ((lo - origin[k]) / dir[k], (hi - origin[k]) / dir[k]);
                t0 = t0.max(a.min(b));
                t1 = t1.min(a.max(b));
            }
        }
        if t0 > t1 {
            return None;
        }
        let p = origin + dir * t0;
        let mut cell = self.nearest_cell(&p).map(|c| c as i64);
        let mut t_next = [0.0; 3];
        let mut delta = [f64::INFINITY; 3];
        let mut step = [0i64; 3];
        for k in 0..3 {
            let centre = self.origin[k] + cell[k] as f64 * self.voxel;
            if dir[k] > 1e-12 {
                step[k] = 1;
                delta[k] = self.voxel / dir[k];
                t_next[k] = t0 + (centre + half - p[k]) / dir[k];
            } else if dir[k] < -1e-12 {
                step[k] = -1;
                delta[k] = -self.voxel / dir[k];
                t_next[k] = t0 + (centre - half - p[k]) / dir[k];
            } else {
                t_next[k] = f64::INFINITY;
            }
        }
        let mut t = t0;
        loop {
            let c = cell.map(|c| c as usize);
            let i = self.index(c);
            if self.dist[i] == 0.0 {
                return Some((t, self.normals.get(&i).copied().unwrap_or(-dir)));
            }
            let k = if t_next[0] <= t_next[1] && t_next[0] <= t_next[2] {
                0
            } else if t_next[1] <= t_next[2] {
                1
            } else {
                2
            };
            t = t_next[k];
            if t > t1 {
                return None;
            }
            cell[k] += step[k];
            if cell[k] < 0 || cell[k] >= self.dims[k] as i64 {
                return None;
            }
            t_next[k] += delta[k];
        }
    }
}

/// `x.round().max(0.0) as usize` (NaN: 0) without a call to libm's `round` (the per-sample
/// lookups' hot spot on a baseline x86-64 target): below 0 the rounding clamps to 0; above, the
/// truncation and the fraction `x - t` are exact, and the half rounds up, as `round`'s away
/// from zero does.
fn round_index(x: f64) -> usize {
    if x.is_nan() || x <= 0.0 {
        return 0;
    }
    // From 2^52 on every f64 is an integer: no fraction to round (saturating from 2^64).
    if x >= 4_503_599_627_370_496.0 {
        return x as usize;
    }
    // Below it the signed conversions are exact and single instructions (the unsigned ones are not).
    let t = x as i64;
    let up = x - t as f64 >= 0.5;
    (t + up as i64) as usize
}

#[cfg(test)]
mod tests {
    use super::*;
    use parry3d::shape::{Ball, Capsule};
    use rand::{Rng, SeedableRng};

    /// A random cloud: a wall (x = 1), a floor patch and a box's top, with normals.
    fn cloud() -> Vec<SurfacePoint> {
        let mut pts = Vec::new();
        let sp = |x, y, z, n: [f64; 3]| SurfacePoint { point: Point3::new(x, y, z), normal: Vector3::from(n) };
        for i in 0..60 {
            for j in 0..60 {
                let (a, b) = (i as f64 * 0.013, j as f64 * 0.013);
                pts.push(sp(1.0, a - 0.4, b, [-1.0, 0.0, 0.0]));
                pts.push(sp(a - 0.2, b - 0.4, 0.0, [0.0, 0.0, 1.0]));
                if i < 20 && j < 20 {
                    pts.push(sp(0.3 + a, b - 0.1, 0.5, [0.0, 0.0, 1.0]));
                }
            }
        }
        pts
    }

    fn obstacles() -> DepthObstacles {
        let all = (Point3::new(-10.0, -10.0, -10.0), Point3::new(10.0, 10.0, 10.0));
        DepthObstacles::new(&cloud(), all, &|_| false, DEFAULT_VOXEL).unwrap()
    }

    /// Every occupied cube tested, no quick test: the reference.
    fn brute(o: &DepthObstacles, pose: &Pose, shape: &dyn Shape) -> bool {
        let h = (o.voxel / 2.0) as f32;
        let cube = Cuboid::new(PV::new(h, h, h));
        o.occupied_centres().iter().any(|c| {
            let cp = parry3d::math::Pose::from_translation(PV::new(c.x as f32, c.y as f32, c.z as f32));
            parry3d::query::intersection_test(&parry_pose(pose), shape, &cp, &cube).is_ok_and(|r| r.intersecting)
        })
    }

    #[test]
    fn quick_test_never_misses_a_contact() {
        let o = obstacles();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        let (mut hits, mut n) = (0, 0);
        for _ in 0..600 {
            let t = Vector3::new(rng.random_range(-0.4..1.2), rng.random_range(-0.6..0.6), rng.random_range(-0.1..0.8));
            let r = nalgebra::UnitQuaternion::from_scaled_axis(Vector3::new(
                rng.random_range(-3.0..3.0),
                rng.random_range(-3.0..3.0),
                rng.random_range(-3.0..3.0),
            ));
            let pose = Pose::from_parts(t.into(), r);
            let rad = rng.random_range(0.005..0.08) as f32;
            let cap = Capsule::new(PV::new(0.0, 0.0, -0.1), PV::new(0.0, 0.0, 0.12), rad);
            let ball = Ball::new(rad);
            for shape in [&cap as &dyn Shape, &ball] {
                let want = brute(&o, &pose, shape);
                assert_eq!(o.contact(&pose, shape).is_some(), want, "at {t:?} radius {rad}");
                hits += want as usize;
                n += 1;
            }
        }
        // Both kinds of answer occur.
        assert!(hits > n / 10 && hits < n * 9 / 10, "{hits} of {n} touch");
    }

    /// `round_index` is `round`, clamped below at 0, NaN to 0, on edges of the rounding and
    /// on random values of every magnitude.
    #[test]
    fn round_index_is_round_clamped() {
        let plain = |x: f64| x.round().max(0.0) as usize;
        let mut xs = vec![0.0, -0.0, 0.5, 1.5, 2.5, -0.5, -0.6, 0.49999999999999994, 1e300, -1e300, 4503599627370497.0];
        xs.extend([f64::NAN, f64::INFINITY, f64::NEG_INFINITY, f64::MIN_POSITIVE, 2f64.powi(52), 2f64.powi(63)]);
        xs.extend([
            2f64.powi(52).next_down(),
            2f64.powi(52) - 0.5,
            2f64.powi(64),
            2f64.powi(64).next_down(),
            1e19,
            3e19,
        ]);
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(2);
        for _ in 0..200000 {
            let e = rng.random_range(-4..20);
            let x: f64 = rng.random_range(-1.0..1.0) * 2f64.powi(e);
            xs.extend([x, x.round() + 0.5, x.round() - 0.5, (x.round() + 0.5).next_down()]);
        }
        for x in xs {
            assert_eq!(round_index(x), plain(x), "{x:e}");
        }
    }

    /// The clearance test reading the fine grid at every point (no block minima).
    fn clearance_plain(o: &DepthObstacles, p: &Point3<f64>, limit: f64) -> bool {
        let c = [0, 1, 2].map(|k| (((p[k] - o.origin[k]) / o.voxel).round().max(0.0) as usize).min(o.dims[k] - 1));
        let centre = o.origin + Vector3::new(c[0] as f64, c[1] as f64, c[2] as f64) * o.voxel;
        o.dist[o.index(c)] as f64 - (p - centre).norm() - o.voxel * 0.5 * 3f64.sqrt() <= limit
    }

    /// `capsule_suspects` sampling every point of the segment, with the plain clearance.
    fn suspects_plain(
        o: &DepthObstacles,
        a: &Point3<f64>,
        b: &Point3<f64>,
        r: f64,
    ) -> Option<(Point3<f64>, Point3<f64>)> {
        let len = (b - a).norm();
        let n = (len / o.voxel).ceil().max(1.0) as usize;
        let half = len / n as f64 / 2.0;
        let grow = Vector3::repeat(r + half + o.voxel * 0.5 * 3f64.sqrt());
        (0..=n)
            .map(|j| a + (b - a) * (j as f64 / n as f64))
            .filter(|s| clearance_plain(o, s, r + half))
            .map(|s| (s - grow, s + grow))
            .reduce(|(l, u), (lo, hi)| (l.inf(&lo), u.sup(&hi)))
    }

    /// `contact` with the plain clearance and suspects and a scan of every cell in range.
    fn contact_plain(o: &DepthObstacles, pose: &Pose, shape: &dyn Shape) -> Option<Point3<f64>> {
        let within = match shape.as_capsule() {
            Some(c) => {
                let p = |v: PV| pose * Point3::new(v.x as f64, v.y as f64, v.z as f64);
                Some(suspects_plain(o, &p(c.segment.a), &p(c.segment.b), c.radius as f64)?)
            }
            None => {
                let s = shape.compute_bounding_sphere(&parry_pose(pose));
                if !clearance_plain(
                    o,
                    &Point3::new(s.center.x as f64, s.center.y as f64, s.center.z as f64),
                    s.radius as f64,
                ) {
                    return None;
                }
                None
            }
        };
        let [rx, ry, rz] = o.scan_ranges(&shape.compute_aabb(&parry_pose(pose)), within);
        let test = o.cube_test(pose, shape);
        let cells = (rz.0..=rz.1).flat_map(|z| (ry.0..=ry.1).flat_map(move |y| (rx.0..=rx.1).map(move |x| [x, y, z])));
        cells.map(|c| o.index(c)).find(|&i| o.dist[i] == 0.0 && test(&o.centre_of(i))).map(|i| o.centre_of(i))
    }

    /// The block minima, the one-lookup segment screen and the block steps of the scan change
    /// no answer: the suspects' boxes and the contacts (which cube) are those of the plain
    /// reading, for capsules, balls and hulls inside, across and outside a grid with much free
    /// space, and the screens do decide many of the cases.
    #[test]
    fn screens_give_the_plain_answers() {
        let mut pts = cloud();
        let sp = |x, y, z| SurfacePoint { point: Point3::new(x, y, z), normal: Vector3::z() };
        for i in 0..10 {
            for j in 0..10 {
                let (a, b) = (i as f64 * 0.013, j as f64 * 0.013);
                pts.push(sp(-1.0 + a, -1.0 + b, -0.5));
                pts.push(sp(2.0 - a, 1.0 - b, 1.5));
            }
        }
        let all = (Point3::new(-10.0, -10.0, -10.0), Point3::new(10.0, 10.0, 10.0));
        let o = DepthObstacles::new(&pts, all, &|_| false, DEFAULT_VOXEL).unwrap();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
        let (mut far, mut hits, mut n) = (0, 0, 0);
        for _ in 0..3000 {
            let mut p = || -> Point3<f64> {
                Point3::new(rng.random_range(-1.3..2.3), rng.random_range(-1.3..1.3), rng.random_range(-0.8..1.8))
            };
            let (a, b) = (p(), p());
            let b = a + (b - a) * 0.25;
            let r: f64 = rng.random_range(0.005..0.1);
            let len = (b - a).norm();
            let half = len / (len / o.voxel).ceil().max(1.0) / 2.0;
            far += o.segment_far(&a, &b, len, r + half) as usize;
            assert_eq!(o.capsule_suspects(&a, &b, r), suspects_plain(&o, &a, &b, r), "{a} {b} {r}");
        }
        for _ in 0..1500 {
            // Two in three near the wall, floor and box; the others anywhere.
            let t = if rng.random_bool(2.0 / 3.0) {
                Vector3::new(rng.random_range(-0.4..1.2), rng.random_range(-0.6..0.6), rng.random_range(-0.1..0.8))
            } else {
                Vector3::new(rng.random_range(-1.2..2.2), rng.random_range(-1.2..1.2), rng.random_range(-0.7..1.7))
            };
            let rot = nalgebra::UnitQuaternion::from_scaled_axis(Vector3::from_fn(|_, _| rng.random_range(-3.0..3.0)));
            let pose = Pose::from_parts(t.into(), rot);
            let rad = rng.random_range(0.005..0.08) as f32;
            let cap = Capsule::new(PV::new(0.0, 0.0, -0.1), PV::new(0.0, 0.0, 0.12), rad);
            let ball = Ball::new(rad);
            let corners: Vec<PV> = (0..12)
                .map(|_| {
                    PV::new(rng.random_range(-0.06..0.06), rng.random_range(-0.06..0.06), rng.random_range(-0.12..0.12))
                })
                .collect();
            let hull = parry3d::shape::ConvexPolyhedron::from_convex_hull(&corners).unwrap();
            for shape in [&cap as &dyn Shape, &ball, &hull] {
                let want = contact_plain(&o, &pose, shape);
                assert_eq!(o.contact(&pose, shape), want, "at {t:?} radius {rad}");
                hits += want.is_some() as usize;
                n += 1;
            }
        }
        assert!(far > 600 && far < 2700, "the segment screen decided {far} of 3000");
        assert!(hits > n / 20 && hits < n / 2, "{hits} of {n} touch");
    }

    #[test]
    fn rays_stop_at_the_first_cube_with_its_normal() {
        let o = obstacles();
        // Up from the floor patch to the box top at z = 0.5 (its cubes start 1 cm lower).
        let (t, n) = o.ray_hit(Point3::new(0.4, 0.0, 0.03), Vector3::z(), 3.0).unwrap();
        assert!((t - (0.5 - 0.01 - 0.03)).abs() < 1e-6, "{t}");
        assert_eq!(n, Vector3::z());
        // Sideways into the wall.
        let (t, n) = o.ray_hit(Point3::new(0.0, 0.1, 0.3), Vector3::x(), 3.0).unwrap();
        assert!((t - 0.99).abs() < 1e-6, "{t}");
        assert_eq!(n, -Vector3::x());
        // Up outside the box: nothing; too short: nothing.
        assert!(o.ray_hit(Point3::new(-0.1, 0.0, 0.03), Vector3::z(), 3.0).is_none());
        assert!(o.ray_hit(Point3::new(0.0, 0.1, 0.3), Vector3::x(), 0.9).is_none());
    }
}
