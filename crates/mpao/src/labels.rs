//! Ground-truth labels: every candidate of Θ decoded and checked, in parallel over candidates.
//! Results are in index order and each candidate is decoded independently and
//! deterministically, so labels do not depend on the thread count.

use crate::candidates::{CandidateIndex, GridSpec};
use crate::depth::ObstacleSource;
use crate::error::Deadline;
use crate::feasibility::{Checker, FailureReason, Outcome, SUCCESS};
use crate::object::{ArticulationType, Category, Family};
use crate::robot::ik::IkWorkspace;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

pub const FORMAT: &str = "mpao.labels";
pub const VERSION: u32 = 1;

/// All candidates of one object, in index order.
pub fn label_all(checker: &Checker) -> Vec<Outcome> {
    label_all_until(checker, None).expect("no deadline")
}

/// All candidates of one object, in index order; None when `deadline` passes first (checked
/// before each candidate, whose own work is bounded), so one pathological object cannot stall
/// a batch.
pub fn label_all_until(checker: &Checker, deadline: Option<Deadline>) -> Option<Vec<Outcome>> {
    let dof = checker.robots[0].robot.kin.dof();
    checker
        .indices()
        .into_par_iter()
        .map_init(
            || IkWorkspace::new(dof),
            |ws, i| match deadline {
                Some(d) if d.passed() => None,
                _ => Some(checker.decode(i, ws)),
            },
        )
        .collect()
}

/// `label_all`, or `Error::TimedOut` naming `object` once `deadline` has passed.
pub fn label_all_within(
    checker: &Checker,
    deadline: Option<Deadline>,
    object: &str,
) -> crate::error::Result<Vec<Outcome>> {
    match deadline {
        None => Ok(label_all(checker)),
        Some(d) => label_all_until(checker, Some(d)).ok_or_else(|| d.error(&format!("labelling {object}"))),
    }
}

/// The candidates of every grasp (`Checker::grasps`), grasp after grasp: index `g · |Θ| + i` is
/// Θ's candidate i held with grasp g (`GridSpec::with_grasp`).
pub fn label_grasps_within(
    checkers: &[Checker],
    deadline: Option<Deadline>,
    object: &str,
) -> crate::error::Result<Vec<Outcome>> {
    let mut all = Vec::with_capacity(checkers.iter().map(Checker::count).sum());
    for c in checkers {
        all.extend(label_all_within(c, deadline, object)?);
    }
    Ok(all)
}

/// The label of Θ's candidate `i` with its best grasp, from the labels of every grasp (`n` =
/// |Θ| candidates per grasp, grasp after grasp): its first feasible grasp's, else the one that
/// got furthest (the first of equals).
pub fn best_grasp(outcomes: &[Outcome], n: usize, i: usize) -> &Outcome {
    let rank = |o: &Outcome| if o.success { f64::INFINITY } else { o.progress };
    outcomes.iter().skip(i).step_by(n.max(1)).fold(&outcomes[i], |best, o| if rank(o) > rank(best) { o } else { best })
}

/// Θ's labels from those of every grasp: each candidate's best grasp's (`best_grasp`). One
/// grasp's labels are themselves.
pub fn best_of_grasps(outcomes: &[Outcome], n: usize) -> Vec<Outcome> {
    if n == 0 || outcomes.len() <= n {
        return outcomes.to_vec();
    }
    (0..n).map(|i| best_grasp(outcomes, n, i).clone()).collect()
}

/// One candidate's label as stored.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct CandidateLabel {
    #[serde(flatten)]
    pub index: CandidateIndex,
    /// Base position on the floor and yaw (x, y, yaw).
    pub base: [f64; 3],
    #[serde(flatten)]
    pub outcome: Outcome,
}

/// The labels file of one object (format `mpao.labels` v1, docs/formats.md).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct LabelFile {
    pub format: String,
    pub version: u32,
    pub object: String,
    pub scene: String,
    pub category: Category,
    pub articulation: ArticulationType,
    pub family: Family,
    pub grid: GridSpec,
    pub arm_configs: Vec<Vec<f64>>,
    pub successes: usize,
    /// Candidates per failure reason (and "success").
    pub counts: BTreeMap<String, usize>,
    pub seconds: f64,
    /// What plans were checked against (`full`, or `depth:…`); files without it are `full`.
    #[serde(default, skip_serializing_if = "ObstacleSource::is_full")]
    pub obstacles: ObstacleSource,
    /// Grasps per handle (`--grasps`, `object::grasp`): the candidates are Θ once per grasp,
    /// grasp after grasp, each labelled with its `grasp`. Files without it have the paper's one.
    #[serde(default = "one", skip_serializing_if = "is_one")]
    pub grasps: usize,
    pub candidates: Vec<CandidateLabel>,
}

pub(crate) fn one() -> usize {
    1
}

pub(crate) fn is_one(k: &usize) -> bool {
    *k == 1
}

impl LabelFile {
    /// The outcomes of all candidates, in index order.
    pub fn into_outcomes(self) -> Vec<Outcome> {
        self.candidates.into_iter().map(|c| c.outcome).collect()
    }
}

pub fn counts(outcomes: &[Outcome]) -> BTreeMap<String, usize> {
    let mut m: BTreeMap<String, usize> = FailureReason::ALL.iter().map(|r| (r.name().to_string(), 0)).collect();
    m.insert(SUCCESS.into(), 0);
    for o in outcomes {
        *m.entry(o.reason_name().to_string()).or_default() += 1;
    }
    m
}

/// The labels file of `outcomes`: Θ's candidates of `checker`, or of every grasp in turn
/// (`label_grasps_within`), indexed as `GridSpec::unpack` reads them.
pub fn label_file(checker: &Checker, outcomes: Vec<Outcome>, seconds: f64) -> LabelFile {
    let arms = checker.arms.len();
    let candidates = outcomes
        .into_iter()
        .enumerate()
        .map(|(i, outcome)| {
            let index = checker.grid.unpack(arms, i);
            let b = checker.grid.base_pose(checker.obj, index.row, index.col);
            let yaw = b.rotation.euler_angles().2;
            CandidateLabel { index, base: [b.translation.x, b.translation.y, yaw], outcome }
        })
        .collect::<Vec<_>>();
    let outs: Vec<Outcome> = candidates.iter().map(|c| c.outcome.clone()).collect();
    let counts = counts(&outs);
    LabelFile {
        format: FORMAT.into(),
        version: VERSION,
        object: checker.obj.id.clone(),
        scene: checker.obj.scene.clone(),
        category: checker.obj.category,
        articulation: checker.obj.articulation,
        family: checker.obj.articulation.family(),
        grid: checker.grid.clone(),
        arm_configs: checker.arms.to_vec(),
        successes: counts[SUCCESS],
        counts,
        seconds,
        obstacles: ObstacleSource::Full,
        grasps: (outs.len() / checker.count().max(1)).max(1),
        candidates,
    }
}
