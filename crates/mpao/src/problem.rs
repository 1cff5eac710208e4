//! One object's planning problem, owned: the object, the static scene its plans collide with
//! (the scene without the part), the obstacles (that scene, or depth voxels of views of the full
//! scene), the robots at every column height and the decoding — and its `Checker`, built once
//! from them. A `Problem` has no lifetime, so a caller (a search, a recording, the Python
//! module) keeps it as long as it likes instead of holding the pieces the checker borrows.
//!
//! ```
//! use mpao::pipeline::{Decode, prepare};
//! use mpao::problem::Problem;
//! let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/dataset/kitchen_000");
//! let p = prepare(&dir.join("scene.obj"), &dir.join("objects/kitchen_000_02_drawer.json"), Default::default())?;
//! let d = Decode::preset(Default::default());
//! let problem = Problem::new(&d, &p.scene, p.stat, p.obj, d.robots()?.into())?;
//! let plan = problem.checker().decode_full(1234);
//! assert_eq!((plan.candidate.index, problem.obj().id.as_str()), (1234, "kitchen_000_02_drawer"));
//! # Ok::<(), mpao::Error>(())
//! ```

use crate::collide::Obstacles;
use crate::depth::{DepthDrawing, DepthObstacles};
use crate::error::Result;
use crate::feasibility::{Checker, RobotAtHeight};
use crate::object::ArticulatedObject;
use crate::pipeline::{Decode, Static};
use crate::scene::Scene;
use std::sync::Arc;

/// What a `Problem` owns and its checker borrows.
pub struct Parts {
    pub decode: Decode,
    pub obj: ArticulatedObject,
    /// The scene without the part.
    pub stat: Scene,
    /// The robot at every column height of the grid (shared by the problems of a dataset).
    pub robots: Arc<[RobotAtHeight]>,
    /// The depth voxels with `--obstacles depth`; None: `stat` itself.
    depth: Option<DepthObstacles>,
}

impl Parts {
    /// What plans collide with: the static scene, or the depth voxels.
    pub fn obstacles(&self) -> &dyn Obstacles {
        match &self.depth {
            Some(d) => d,
            None => &self.stat,
        }
    }
}

/// The checker of each grasp of the handle (`Decode::grasps`), the paper's first.
type Checkers<'a> = Vec<Checker<'a>>;

self_cell::self_cell!(
    struct Cell {
        owner: Parts,
        #[covariant]
        dependent: Checkers,
    }
);

/// One object's planning problem with its checker (module docs).
pub struct Problem(Cell);

impl std::fmt::Debug for Problem {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Problem").field("object", &self.obj().id).finish_non_exhaustive()
    }
}

impl Problem {
    /// The problem of `obj` in `full` (the scene with the part in place, what a camera sees),
    /// `stat` being `full` without the part: its obstacles as `decode` says (depth voxels are
    /// made from views of `full`) and its checker.
    pub fn new(
        decode: &Decode,
        full: &Scene,
        stat: Scene,
        obj: ArticulatedObject,
        robots: Arc<[RobotAtHeight]>,
    ) -> Result<Problem> {
        let depth = match decode.obstacles(full, &stat, &obj)? {
            Static::Full(_) => None,
            Static::Depth(d) => Some(d),
        };
        let parts = Parts { decode: decode.clone(), obj, stat, robots, depth };
        Cell::try_new(parts, |p| {
            let d = &p.decode;
            Checker::new(&p.obj, p.obstacles(), &p.robots, &d.arms, &d.grid, d.opts.clone())?.grasps(d.grasps)
        })
        .map(Problem)
    }

    /// The checker of the paper's grasp.
    pub fn checker(&self) -> &Checker<'_> {
        &self.0.borrow_dependent()[0]
    }

    /// The checkers of every grasp (`Decode::grasps`), in grasp order.
    pub fn checkers(&self) -> &[Checker<'_>] {
        self.0.borrow_dependent()
    }

    pub fn parts(&self) -> &Parts {
        self.0.borrow_owner()
    }

    pub fn obj(&self) -> &ArticulatedObject {
        &self.parts().obj
    }

    pub fn decode(&self) -> &Decode {
        &self.parts().decode
    }

    /// The depth obstacles as recordings draw them; None against the full scene.
    pub fn depth_drawing(&self) -> Option<DepthDrawing> {
        self.parts().depth.as_ref().map(DepthObstacles::drawing)
    }
}
