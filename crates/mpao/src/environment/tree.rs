//! The URDF tree at the joints' zero positions: link poses, each link's geometry, subtrees,
//! and where handles and parts sit in it.

use super::*;

/// World pose of every link at the joints' zero positions, the base link at `pose`.
pub fn link_poses(model: &RobotModel, base: usize, pose: &Pose) -> Vec<Pose> {
    let mut fk = vec![Pose::identity(); model.links.len()];
    // Parents before children: walk from the root.
    let down = model.child_joints();
    let mut stack = vec![model.root];
    while let Some(l) = stack.pop() {
        for j in down[l].iter().map(|&j| &model.joints[j]) {
            fk[j.child] = fk[l] * j.origin;
            stack.push(j.child);
        }
    }
    let to_world = pose * fk[base].inverse();
    fk.iter().map(|p| to_world * p).collect()
}

/// A link's geometry, split into its body and its handle visuals (the link itself is not a
/// handle link): the body from its collision elements, else its visuals; the handle from the
/// visuals whose name matches the pattern, with the collision elements that repeat them (same
/// mesh, same origin, as PartNet-Mobility writes one collision per visual) left out of the body.
/// Coloured by the link's first visual material, else the mesh's own colours, else grey.
pub(super) struct LinkGeometry {
    pub(super) body: TriMesh,
    /// Per handle visual name (one handle may be several meshes of one name): its triangles.
    pub(super) handles: Vec<(String, TriMesh)>,
}

pub(super) fn link_geometry(
    model: &RobotModel,
    link: usize,
    pose: &Pose,
    handle: &regex::Regex,
    whole_handle: bool,
) -> LinkGeometry {
    let l = &model.links[link];
    let rgb = |c: [f32; 4]| [c[0], c[1], c[2]].map(|x| (x.clamp(0.0, 1.0) * 255.0).round() as u8);
    let material = l.visuals.iter().find_map(|v| v.rgba).map(rgb);
    let mesh_of = |s: &PlacedShape| {
        let mut m = s.shape.triangles().transformed(&(pose * s.origin));
        let n = m.positions.len();
        m.vertex_colors = match (material, m.vertex_colors.take()) {
            (Some(c), _) => Some(vec![c; n]),
            (None, Some(c)) => Some(c),
            (None, None) => Some(vec![GREY; n]),
        };
        m
    };
    let named = |s: &PlacedShape| !whole_handle && s.name.as_deref().is_some_and(|n| handle.is_match(n));
    let handle_visuals: Vec<&PlacedShape> = l.visuals.iter().filter(|v| named(v)).collect();
    let same = |a: &PlacedShape, b: &PlacedShape| match (&a.shape, &b.shape) {
        (Shape::Mesh { source: x, .. }, Shape::Mesh { source: y, .. }) => x == y && a.origin == b.origin,
        (x, y) => x == y && a.origin == b.origin,
    };
    let mut body = TriMesh::default();
    let mut handles: Vec<(String, TriMesh)> = Vec::new();
    let mut add_handle = |name: &str, m: &TriMesh| match handles.iter_mut().find(|(n, _)| n == name) {
        Some((_, h)) => h.append(m),
        None => handles.push((name.to_string(), m.clone())),
    };
    if l.collisions.is_empty() {
        for v in &l.visuals {
            match named(v) {
                true => add_handle(v.name.as_deref().unwrap_or(""), &mesh_of(v)),
                false => body.append(&mesh_of(v)),
            }
        }
    } else {
        let mut covered = vec![false; handle_visuals.len()];
        for c in &l.collisions {
            let twin = handle_visuals.iter().position(|v| same(v, c));
            match (twin, named(c)) {
                (Some(k), _) => {
                    covered[k] = true;
                    add_handle(handle_visuals[k].name.as_deref().unwrap_or(""), &mesh_of(c));
                }
                (None, true) => add_handle(c.name.as_deref().unwrap_or(""), &mesh_of(c)),
                (None, false) => body.append(&mesh_of(c)),
            }
        }
        // Handle visuals without a collision twin still say where the handle is.
        for (v, _) in handle_visuals.iter().zip(&covered).filter(|(_, c)| !**c) {
            add_handle(v.name.as_deref().unwrap_or(""), &mesh_of(v));
        }
    }
    if whole_handle {
        // A handle link: all of it is the handle (body first so the scene keeps its order).
        return LinkGeometry { body: TriMesh::default(), handles: vec![(String::new(), body)] };
    }
    LinkGeometry { body, handles }
}

/// Links below `link` (itself included), and for each whether a movable joint lies between;
/// `down` is the model's `child_joints`.
pub(super) fn subtree(model: &RobotModel, down: &[Vec<usize>], link: usize) -> Vec<(usize, Option<usize>)> {
    let mut out = vec![(link, None)];
    let mut k = 0;
    while k < out.len() {
        let (l, moved) = out[k];
        for &ji in &down[l] {
            let j = &model.joints[ji];
            let m = if j.kind.is_movable() { moved.or(Some(ji)) } else { moved };
            out.push((j.child, m));
        }
        k += 1;
    }
    out
}

/// The tree's structure as each movable joint's questions need it, built in a few linear
/// passes so that import stays linear in the links (a subtree per joint would be quadratic on
/// a long chain): the rigid groups (links joined by fixed joints; a movable joint's child
/// starts a new one) and, per link, the first handle carrier below it in breadth-first order.
pub(super) struct Tree {
    pub(super) down: Vec<Vec<usize>>,
    /// Links in breadth-first order from the root, and each link's place in it.
    pub(super) order: Vec<usize>,
    pub(super) rank: Vec<usize>,
    /// Per link: the first link of its rigid group.
    pub(super) group: Vec<usize>,
    /// Per group (by its first link): the handle carriers in it, breadth-first.
    pub(super) carriers_in: Vec<Vec<usize>>,
    /// Per group: the movable joints that leave it.
    pub(super) exits: Vec<Vec<usize>>,
    /// Per link: the rank of the first carrier in its subtree (`usize::MAX`: none).
    pub(super) first_carrier: Vec<usize>,
    /// Depth-first entry and exit times: `b` is below `a` when `tin[a] <= tin[b] < tout[a]`.
    pub(super) tin: Vec<usize>,
    pub(super) tout: Vec<usize>,
}

impl Tree {
    pub(super) fn new(model: &RobotModel, carries_handle: impl Fn(usize) -> bool) -> Self {
        let n = model.links.len();
        let down = model.child_joints();
        let mut order = vec![model.root];
        let mut group = vec![model.root; n];
        let mut k = 0;
        while k < order.len() {
            let l = order[k];
            for &ji in &down[l] {
                let j = &model.joints[ji];
                group[j.child] = if j.kind.is_movable() { j.child } else { group[l] };
                order.push(j.child);
            }
            k += 1;
        }
        let mut rank = vec![0; n];
        for (r, &l) in order.iter().enumerate() {
            rank[l] = r;
        }
        let mut carriers_in = vec![Vec::new(); n];
        for &l in &order {
            if carries_handle(l) {
                carriers_in[group[l]].push(l);
            }
        }
        let mut exits = vec![Vec::new(); n];
        for (ji, j) in model.joints.iter().enumerate() {
            if j.kind.is_movable() {
                exits[group[j.parent]].push(ji);
            }
        }
        let mut first_carrier = vec![usize::MAX; n];
        for &l in order.iter().rev() {
            let own = if carries_handle(l) { rank[l] } else { usize::MAX };
            let below = down[l].iter().map(|&j| first_carrier[model.joints[j].child]).min().unwrap_or(usize::MAX);
            first_carrier[l] = own.min(below);
        }
        let (mut tin, mut tout) = (vec![0; n], vec![0; n]);
        let mut clock = 0;
        let mut stack = vec![(model.root, false)];
        while let Some((l, done)) = stack.pop() {
            if done {
                tout[l] = clock;
                continue;
            }
            tin[l] = clock;
            clock += 1;
            stack.push((l, true));
            stack.extend(down[l].iter().map(|&j| (model.joints[j].child, false)));
        }
        Tree { down, order, rank, group, carriers_in, exits, first_carrier, tin, tout }
    }

    /// The handle carriers below `link` (itself included) with no movable joint between, for
    /// the child of a movable joint (the first link of its group), breadth-first.
    pub(super) fn rigid_carriers(&self, link: usize) -> &[usize] {
        if self.group[link] == link { &self.carriers_in[link] } else { &[] }
    }

    /// The first carrier below `link` in breadth-first order and the movable joint below
    /// `link` that it lies beyond (None when it is rigidly on `link`'s group).
    pub(super) fn first_carrier(&self, model: &RobotModel, link: usize) -> Option<(usize, Option<usize>)> {
        let r = self.first_carrier[link];
        let h = *self.order.get(r)?;
        let below = |a: usize| self.tin[a] <= self.tin[h] && self.tin[h] < self.tout[a];
        let via = self.exits[self.group[link]].iter().copied().find(|&j| below(model.joints[j].child));
        debug_assert_eq!(self.rank[h], r);
        Some((h, via))
    }
}

/// A handle candidate: the link it is fixed to, its visual's name (empty for a handle link),
/// and its geometry (in the world).
pub(super) struct HandleGroup<'a> {
    pub(super) link: usize,
    pub(super) visual: &'a str,
    pub(super) mesh: &'a TriMesh,
}

/// Where the URDF's geometry goes: `iso` places each link (composed exactly as the poses are);
/// `affine` (scale, floor offset and the user's pose), when there is one, maps the result.
pub(super) struct Placement {
    pub(super) affine: Option<nalgebra::Similarity3<f64>>,
}

impl Placement {
    pub(super) fn point(&self, p: Point3<f64>) -> Point3<f64> {
        self.affine.map_or(p, |a| a * p)
    }
    pub(super) fn vector(&self, v: Vector3<f64>) -> Vector3<f64> {
        self.affine.map_or(v, |a| a.isometry.rotation * v)
    }
    pub(super) fn mesh(&self, m: TriMesh) -> TriMesh {
        match &self.affine {
            Some(a) => m.similar(a),
            None => m,
        }
    }
}
