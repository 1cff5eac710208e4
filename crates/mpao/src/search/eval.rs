//! The evaluation: per object and scorer, the tries the search needed; per articulation type
//! (the paper's four) and scorer, the table of its Table 2 and the success-vs-tries curve of its
//! figure.
//!
//! Definitions. An object is *solvable* when at least one candidate of Θ is feasible (its
//! labels); *solved* when the search found a plan within the budget. Median and mean tries are
//! over solved objects. "Tries at p %" is the smallest k such that at least p % of the type's
//! solvable objects are solved within k tries (None when the scorer never gets there). Seconds:
//! wall time to the first feasible plan, over solved objects (when the search was timed). The
//! curve at k is the fraction of all the type's objects solved within k tries.

use crate::feasibility::Outcome;
use crate::math::median;
use crate::object::{ArticulationType, Family, Group};
use serde::{Deserialize, Serialize};

/// One object under one scorer.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct ObjectResult {
    pub object: String,
    pub scene: String,
    pub articulation: ArticulationType,
    pub family: Family,
    /// At least one feasible candidate in its labels.
    pub solvable: bool,
    /// Tries to the first feasible plan (None: not found within the budget).
    pub tries: Option<usize>,
    /// Candidates decoded (or, from labels, ranked through) before stopping.
    pub tried: usize,
    /// Wall time of the search (only when it really decoded: `--decode`, `ik-init`).
    pub seconds: Option<f64>,
    /// IK attempts made (`ik-init` only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub ik_attempts: Option<usize>,
}

/// One line of the table.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct Row {
    /// Articulation family (`prismatic`, `vertical_hinge`, `down_hinge`, `up_hinge`) or `all`.
    pub family: Group,
    pub scorer: String,
    pub objects: usize,
    pub solvable: usize,
    pub solved: usize,
    /// solved / objects, in %.
    pub solved_percent: f64,
    pub median_tries: Option<f64>,
    pub mean_tries: Option<f64>,
    pub tries_at_50: Option<usize>,
    pub tries_at_90: Option<usize>,
    /// Wall time to the first feasible plan (s), over the solved objects whose search was timed.
    pub median_seconds: Option<f64>,
    pub mean_seconds: Option<f64>,
}

fn mean(v: &[f64]) -> Option<f64> {
    (!v.is_empty()).then(|| v.iter().sum::<f64>() / v.len() as f64)
}

/// The smallest k with at least `p` of `solvable` objects solved within k tries.
pub fn tries_at(results: &[&ObjectResult], solvable: usize, p: f64) -> Option<usize> {
    if solvable == 0 {
        return None;
    }
    let need = (p * solvable as f64).ceil().max(1.0) as usize;
    let mut t: Vec<usize> = results.iter().filter_map(|r| r.tries).collect();
    t.sort_unstable();
    t.get(need - 1).copied()
}

fn in_group(results: &[ObjectResult], group: Group) -> Vec<&ObjectResult> {
    results.iter().filter(|r| group.contains(r.family)).collect()
}

/// The table rows of one scorer: one per family present, then `all`.
pub fn rows(scorer: &str, results: &[ObjectResult]) -> Vec<Row> {
    Group::ALL
        .into_iter()
        .filter_map(|f| {
            let rs = in_group(results, f);
            if rs.is_empty() {
                return None;
            }
            let solvable = rs.iter().filter(|r| r.solvable).count();
            let tries: Vec<f64> = rs.iter().filter_map(|r| r.tries.map(|t| t as f64)).collect();
            let secs: Vec<f64> = rs.iter().filter(|r| r.tries.is_some()).filter_map(|r| r.seconds).collect();
            Some(Row {
                family: f,
                scorer: scorer.into(),
                objects: rs.len(),
                solvable,
                solved: tries.len(),
                solved_percent: 100.0 * tries.len() as f64 / rs.len() as f64,
                median_tries: median(&tries),
                mean_tries: mean(&tries),
                tries_at_50: tries_at(&rs, solvable, 0.5),
                tries_at_90: tries_at(&rs, solvable, 0.9),
                median_seconds: median(&secs),
                mean_seconds: mean(&secs),
            })
        })
        .collect()
}

/// The success curve of one row: at k = 1 ..= `max_k`, the fraction of its objects solved
/// within k tries.
pub fn curve(results: &[ObjectResult], group: Group, max_k: usize) -> Vec<f64> {
    let rs = in_group(results, group);
    let mut at = vec![0usize; max_k + 1];
    for t in rs.iter().filter_map(|r| r.tries) {
        if t <= max_k {
            at[t] += 1;
        }
    }
    let mut acc = 0;
    (1..=max_k)
        .map(|k| {
            acc += at[k];
            if rs.is_empty() { 0.0 } else { acc as f64 / rs.len() as f64 }
        })
        .collect()
}

/// Two labellings of one object's Θ compared candidate by candidate: `reference` (e.g. checked
/// against the full scene) and `test` (e.g. against depth obstacles only).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct LabelDiff {
    pub candidates: usize,
    pub reference_feasible: usize,
    pub test_feasible: usize,
    /// Feasible in `test`, infeasible in `reference`: the dangerous kind.
    pub false_feasible: usize,
    /// Infeasible in `test`, feasible in `reference`.
    pub false_infeasible: usize,
    /// Reference failure reasons of the false feasible candidates.
    pub false_feasible_reasons: std::collections::BTreeMap<String, usize>,
}

impl LabelDiff {
    pub fn new(reference: &[Outcome], test: &[Outcome]) -> LabelDiff {
        let mut d = LabelDiff { candidates: reference.len(), ..Default::default() };
        for (r, t) in reference.iter().zip(test) {
            d.reference_feasible += r.success as usize;
            d.test_feasible += t.success as usize;
            if t.success && !r.success {
                d.false_feasible += 1;
                *d.false_feasible_reasons.entry(r.reason_name().to_string()).or_default() += 1;
            }
            d.false_infeasible += (r.success && !t.success) as usize;
        }
        d
    }

    pub fn add(&mut self, o: &LabelDiff) {
        self.candidates += o.candidates;
        self.reference_feasible += o.reference_feasible;
        self.test_feasible += o.test_feasible;
        self.false_feasible += o.false_feasible;
        self.false_infeasible += o.false_infeasible;
        for (k, v) in &o.false_feasible_reasons {
            *self.false_feasible_reasons.entry(k.clone()).or_default() += v;
        }
    }
}

/// A search that trusts the `test` labels, re-checked against the `reference`: the candidate it
/// stops at (the first `test`-feasible one in score order, within `max_tries`), and whether
/// that plan is feasible in the reference.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct Rechecked {
    /// Tries to the plan the search returns.
    pub tries: Option<usize>,
    /// That plan passes the reference check.
    pub valid: bool,
    /// Tries a search with the reference labels needs.
    pub reference_tries: Option<usize>,
}

pub fn recheck(scores: &[f64], reference: &[bool], test: &[bool], max_tries: usize) -> Rechecked {
    let ord = crate::search::order(scores);
    let found = ord.iter().take(max_tries).position(|&i| test[i]);
    Rechecked {
        tries: found.map(|k| k + 1),
        valid: found.is_some_and(|k| reference[ord[k]]),
        reference_tries: ord.iter().take(max_tries).position(|&i| reference[i]).map(|k| k + 1),
    }
}
