//! The MPAO search: a scorer ranks the candidates of Θ, they are decoded in that order, and the
//! first plan that passes every check is the answer. The evaluation (`eval`) counts the tries
//! each scorer needs.
//!
//! Scorers share one interface ([`Scorer`]: 7040 scores for one object, from a [`ScoreInput`]
//! that carries the object, its scene and — for checking the evaluation — its labels; a learned
//! scorer renders its image from the same input). The paper's IK baseline (`ik_init`) does not
//! rank Θ: it makes its own candidates, so the search has a second entry point for it.

#[cfg(feature = "onnx")]
pub mod blend;
pub mod eval;
pub mod ik_init;
#[cfg(feature = "onnx")]
pub mod imitation;
#[cfg(feature = "onnx")]
pub mod learned;
pub mod prior;
pub mod spec;

use crate::candidates::GridSpec;
use crate::error::{Error, Result};
use crate::feasibility::{Checker, FirstFailure, Outcome, checker_for};
use crate::math::Pose;
use crate::object::ArticulatedObject;
use crate::robot::ik::IkWorkspace;
use crate::scene::Scene;
pub use prior::Prior;
use rand::SeedableRng;
use rand::seq::SliceRandom;
use rayon::prelude::*;
pub use spec::{
    Budget, GRID_SCORER_NAMES, ScorerSpec, SearchRun, reason_counts, run_search, run_search_grasps, score_input,
};
use std::time::Instant;

/// What a scorer may look at for one object.
pub struct ScoreInput<'a> {
    pub obj: &'a ArticulatedObject,
    /// The scene as a camera sees it (closed part in place), for scorers that look at the
    /// object in its scene.
    pub scene: &'a Scene,
    pub grid: &'a GridSpec,
    pub arm_configs: &'a [Vec<f64>],
    /// The object's ground-truth labels, where known (only the `labels` scorer needs them).
    pub labels: Option<&'a [Outcome]>,
    /// The image image scorers look at (default: view 0 rendered in `scene`).
    pub view: crate::render::ImageSource<'a>,
}

/// A scorer: one score per candidate of Θ, in index order; higher is tried first.
pub trait Scorer: Sync {
    /// Its name as given on the command line (`random:7`, `prior:FILE`, …).
    fn name(&self) -> String;
    /// The kind alone, for tables and file names (`random`, `prior`, …).
    fn short(&self) -> String {
        self.name().split(':').next().unwrap_or_default().to_string()
    }
    /// What the scores of this object were made from (recorded in score files).
    fn inputs(&self, obj: &ArticulatedObject) -> serde_json::Value;
    fn score(&self, input: &ScoreInput) -> Result<Vec<f64>>;
    /// The exact image tensor (shape, values) the scorer is given, for scorers that take one
    /// (`score --save-input`).
    fn image_input(&self, _input: &ScoreInput) -> Option<(Vec<u64>, Vec<f32>)> {
        None
    }
    /// Whether its scores depend on the image (`ScoreInput::view`).
    fn looks_at_image(&self) -> bool {
        false
    }
}

/// A seeded random order. Each object gets its own permutation, drawn from a generator seeded
/// with the seed and the object's id (FNV-1a), so objects do not share one lucky order and
/// every run with the same seed gives the same orders.
#[derive(Debug, Clone)]
pub struct RandomScorer {
    pub seed: u64,
}

/// FNV-1a of a string: a stable hash (std's is not guaranteed stable across releases).
pub fn fnv1a(s: &str) -> u64 {
    s.bytes().fold(0xcbf2_9ce4_8422_2325u64, |h, b| (h ^ b as u64).wrapping_mul(0x0100_0000_01b3))
}

impl RandomScorer {
    /// The generator seed used for one object.
    pub fn object_seed(&self, obj: &ArticulatedObject) -> u64 {
        self.seed ^ fnv1a(&obj.id)
    }
}

impl Scorer for RandomScorer {
    fn name(&self) -> String {
        format!("random:{}", self.seed)
    }
    fn inputs(&self, obj: &ArticulatedObject) -> serde_json::Value {
        serde_json::json!({"seed": self.seed, "object_seed": self.object_seed(obj)})
    }
    fn score(&self, input: &ScoreInput) -> Result<Vec<f64>> {
        let n = input.grid.count(input.arm_configs.len());
        let mut perm: Vec<usize> = (0..n).collect();
        perm.shuffle(&mut rand_chacha::ChaCha8Rng::seed_from_u64(self.object_seed(input.obj)));
        // perm[k] is tried k-th: score falls with k.
        let mut scores = vec![0.0; n];
        for (k, &i) in perm.iter().enumerate() {
            scores[i] = (n - k) as f64 / n as f64;
        }
        Ok(scores)
    }
}

/// The ground truth as a scorer: feasible candidates first (the lower bound of tries).
#[derive(Debug, Clone)]
pub struct LabelsScorer;

impl Scorer for LabelsScorer {
    fn name(&self) -> String {
        "labels".into()
    }
    fn inputs(&self, _: &ArticulatedObject) -> serde_json::Value {
        serde_json::json!({"labels": "the object's ground-truth labels"})
    }
    fn score(&self, input: &ScoreInput) -> Result<Vec<f64>> {
        let labels = input
            .labels
            .ok_or_else(|| Error::flag(format!("the labels scorer needs the labels of {} (--labels)", input.obj.id)))?;
        let n = input.grid.count(input.arm_configs.len());
        if labels.len() != n {
            return Err(Error::mismatch(format!(
                "labels of {} have {} candidates, the grid has {n}",
                input.obj.id,
                labels.len()
            )));
        }
        Ok(labels.iter().map(|o| if o.success { 1.0 } else { 0.0 }).collect())
    }
}

/// Candidate indices in the order the search tries them: by score, highest first, ties (and
/// NaN scores, which go last) by index.
pub fn order(scores: &[f64]) -> Vec<usize> {
    let key = |s: f64| if s.is_nan() { f64::NEG_INFINITY } else { s };
    let mut idx: Vec<usize> = (0..scores.len()).collect();
    idx.sort_by(|&a, &b| key(scores[b]).total_cmp(&key(scores[a])).then(a.cmp(&b)));
    idx
}

/// One decoded candidate of a search.
#[derive(Debug, Clone)]
pub struct Try {
    /// Index in Θ (None: a candidate made off the grid, by `ik-init`).
    pub index: Option<usize>,
    pub height: usize,
    /// Arm configuration of Θ (None for `ik-init`, whose θ₀ is its own IK solution).
    pub arm: Option<usize>,
    pub base: Pose,
    pub theta0: Vec<f64>,
    pub score: f64,
    pub outcome: Outcome,
    /// The configurations checked as given, not decoded (`imitation`'s trajectories).
    pub given: Option<Vec<Vec<f64>>>,
}

/// What a search did.
#[derive(Debug, Clone)]
pub struct SearchResult {
    /// Every decoded candidate, in order; the search stops at the first success.
    pub tries: Vec<Try>,
    /// Position in `tries` of the plan found.
    pub found: Option<usize>,
    /// IK attempts made to produce the candidates (`ik-init` only; 0 otherwise).
    pub ik_attempts: usize,
    pub seconds: f64,
}

impl SearchResult {
    /// Tries up to and including the plan found (None: not found within the budget).
    pub fn tries_to_success(&self) -> Option<usize> {
        self.found.map(|k| k + 1)
    }
}

/// Decodes candidates in score order until the first success or `max_tries`. Candidates are
/// decoded a few at a time in parallel (one per thread), and the first success in order wins,
/// so the answer and the tries counted are those of a one-by-one search.
///
/// ```
/// use mpao::candidates::{ArmConfigs, GridSpec};
/// use mpao::feasibility::{CheckOptions, Checker};
/// let kitchen = mpao::generate::generate_scene_with(mpao::generate::DEFAULT_SEED, 0, Default::default());
/// let scene = mpao::scene::Scene::new(kitchen.mesh).unwrap();
/// let obj = kitchen.objects.iter().find(|o| o.id == "kitchen_000_04_drawer").unwrap();
/// let obstacles = scene.without_part(obj).unwrap();
/// let (grid, arms) = (GridSpec::default(), ArmConfigs::embedded().configs);
/// let robots = mpao::io::robot::panda_robots(&grid.heights).unwrap();
/// let checker = Checker::new(obj, &obstacles, &robots, &arms, &grid, CheckOptions::default()).unwrap();
/// // Any scores over Θ (7040 candidates): here a fixed pseudo-random order, with ties.
/// let scores: Vec<f64> = (0..7040).map(|i| (mpao::search::fnv1a(&i.to_string()) % 1000) as f64).collect();
/// let r = mpao::search::search(&checker, &scores, 7040);
/// // What decoding one candidate after another in score order finds, with the same tries.
/// let feasible: Vec<bool> = mpao::labels::label_all(&checker).iter().map(|o| o.success).collect();
/// assert!(r.tries_to_success().is_some());
/// assert_eq!(r.tries_to_success(), mpao::search::tries_from_labels(&scores, &feasible));
/// ```
///
/// Panics when `scores` has fewer entries than Θ has candidates (a scorer gives one each).
pub fn search(checker: &Checker, scores: &[f64], max_tries: usize) -> SearchResult {
    let n = checker.count();
    // One grasp: Θ's scores, or the paper grasp's of a pair prior (the first n).
    search_grasps(std::slice::from_ref(checker), &scores[..n.min(scores.len())], max_tries)
        .expect("scores: one per candidate of Θ (documented)")
}

/// The order in which (candidate, grasp) pairs are tried with `k` grasps per handle, as
/// indices `g · |Θ| + i` (`GridSpec::with_grasp`): candidates by score as [`order`], each
/// with its grasps in table order (the paper's first) before the next candidate. With one
/// grasp, `order` itself.
///
/// ```
/// let scores = [0.1, 0.9, 0.5];
/// assert_eq!(mpao::search::grasp_order(&scores, 1), mpao::search::order(&scores));
/// assert_eq!(mpao::search::grasp_order(&scores, 2), vec![1, 4, 2, 5, 0, 3]);
/// ```
pub fn grasp_order(scores: &[f64], k: usize) -> Vec<usize> {
    let n = scores.len();
    order(scores).into_iter().flat_map(|i| (0..k).map(move |g| g * n + i)).collect()
}

/// The order in which a search with `k` grasps per handle tries the (candidate, grasp) pairs,
/// `n` = |Θ| candidates per grasp: scores of Θ (`n` of them) in [`grasp_order`]; scores of
/// pairs (a prior made from labels of K ≥ `k` grasps: K · n of them, grasp after grasp) by the
/// pairs' own scores, those of the first `k` grasps. An error for scores of neither length.
///
/// ```
/// let theta = [0.1, 0.9, 0.5];
/// assert_eq!(mpao::search::pair_order(&theta, 3, 2).unwrap(), mpao::search::grasp_order(&theta, 2));
/// // Rates of 3 grasps' pairs, searched with 2: grasp 1 of candidate 0 first.
/// let pairs = [0.1, 0.6, 0.5, 0.8, 0.0, 0.2, 1.0, 1.0, 1.0];
/// assert_eq!(mpao::search::pair_order(&pairs, 3, 2).unwrap(), vec![3, 1, 2, 5, 0, 4]);
/// assert!(mpao::search::pair_order(&pairs[..6], 3, 3).is_err());
/// ```
pub fn pair_order(scores: &[f64], n: usize, k: usize) -> Result<Vec<usize>> {
    if scores.len() == n {
        return Ok(grasp_order(scores, k));
    }
    if n == 0 || !scores.len().is_multiple_of(n) || scores.len() < k * n {
        return Err(Error::mismatch(format!(
            "{} scores: neither {n} (one per candidate) nor one per (candidate, grasp) pair of {k} grasps ({})",
            scores.len(),
            k * n
        )));
    }
    Ok(order(&scores[..k * n]))
}

/// Tries up to and including the first feasible entry of `order` (None: none is).
pub fn tries_in(order: &[usize], feasible: &[bool]) -> Option<usize> {
    order.iter().position(|&i| feasible.get(i).copied().unwrap_or(false)).map(|k| k + 1)
}

/// `search` over the candidates of every grasp (`Checker::grasps`, one checker per grasp in
/// order), in [`pair_order`]: `scores` rank Θ or its (candidate, grasp) pairs, and a try's
/// index names its grasp.
pub fn search_grasps(checkers: &[Checker], scores: &[f64], max_tries: usize) -> Result<SearchResult> {
    let t = Instant::now();
    let checker = &checkers[0];
    let arms = checker.arms.len();
    let n = checker.count();
    let ord = pair_order(scores, n, checkers.len())?;
    let theta_scores = scores.len() == n;
    let dof = checker.robots[0].robot.kin.dof();
    let batch = rayon::current_num_threads().max(1);
    let mut tries = Vec::new();
    let mut found = None;
    for chunk in ord[..max_tries.min(ord.len())].chunks(batch) {
        let outs: Vec<Outcome> = chunk
            .par_iter()
            .map_init(|| IkWorkspace::new(dof), |ws, &i| checker_for(checkers, i).decode(i, ws))
            .collect();
        for (&i, outcome) in chunk.iter().zip(outs) {
            let c = checker.grid.unpack(arms, i);
            let ok = outcome.success;
            tries.push(Try {
                index: Some(i),
                height: c.height,
                arm: Some(c.arm),
                base: checker.grid.base_pose(checker.obj, c.row, c.col),
                theta0: checker.arms[c.arm].clone(),
                score: if theta_scores { scores[i % n] } else { scores[i] },
                outcome,
                given: None,
            });
            if ok {
                found = Some(tries.len() - 1);
                break;
            }
        }
        if found.is_some() {
            break;
        }
    }
    Ok(SearchResult { tries, found, ik_attempts: 0, seconds: t.elapsed().as_secs_f64() })
}

/// Decodes one off-grid candidate (fast path).
pub fn decode_strategy(checker: &Checker, height: usize, base: &Pose, theta0: &[f64], ws: &mut IkWorkspace) -> Outcome {
    checker.decode_at(height, base, theta0, ws, &mut FirstFailure).0
}

/// Tries a grid scorer needs on an object whose labels are known, without decoding: one more
/// than the rank of the first feasible candidate (None: the object has none). Labels of K
/// grasps per handle (K × |Θ| of them) are tried in [`grasp_order`].
pub fn tries_from_labels(scores: &[f64], feasible: &[bool]) -> Option<usize> {
    let k = (feasible.len() / scores.len().max(1)).max(1);
    tries_in(&grasp_order(scores, k), feasible)
}
