//! The paper's "No NN" baseline: each candidate's success rate over the training split, per
//! articulation type. The base grid lives in the object's frame (rows away from the face,
//! columns across the handle), so a candidate means the same relative strategy on every object
//! and its success rate transfers.
//!
//! Rates are kept per articulation type of mpao (left and right vertical hinges apart: their
//! maps are mirror images, and pooling them would blur both). An object whose type the training
//! split lacks is scored with its family's pooled rates, else with all types pooled.
//!
//! A prior made from labels of K grasps per handle (`label --grasps K`) has a rate for every
//! (candidate, grasp) pair, index `g · |Θ| + i`: the search then tries the pairs in the order of
//! their own rates (`search::pair_order`), with up to K grasps.

use super::{ScoreInput, Scorer};
use crate::candidates::GridSpec;
use crate::error::{Error, Result};
use crate::object::{ArticulatedObject, ArticulationType, Family};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

pub const FORMAT: &str = "mpao.prior";
pub const VERSION: u32 = 1;

/// Success rates of one articulation type.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct TypeRates {
    pub family: Family,
    /// Training objects of this type.
    pub objects: usize,
    /// Per candidate (index order, heights × arms × rows × cols; with several grasps, Θ once
    /// per grasp): feasible objects / objects.
    pub rates: Vec<f64>,
}

/// The prior file (`mpao.prior` v1, docs/formats.md).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct Prior {
    pub format: String,
    pub version: u32,
    /// How it was made (command, labels, dataset, split).
    pub provenance: String,
    pub grid: GridSpec,
    pub arm_configs: Vec<Vec<f64>>,
    /// Keyed by articulation type name (`prismatic`, `vertical_hinge_left`, …).
    pub types: BTreeMap<String, TypeRates>,
    /// Grasps per handle of the labels it was made from (`--grasps`): rates are per
    /// (candidate, grasp) pair. Files without it have the paper's one grasp.
    #[serde(default = "crate::labels::one", skip_serializing_if = "crate::labels::is_one")]
    pub grasps: usize,
}

impl Prior {
    /// Counts successes per candidate over labelled objects, given as (type, feasible per
    /// candidate). Fails when an object's labels do not have one entry per candidate — or per
    /// (candidate, grasp) pair, the same number of grasps for every object.
    pub fn from_labels<'a>(
        grid: &GridSpec,
        arm_configs: &[Vec<f64>],
        objects: impl IntoIterator<Item = (ArticulationType, &'a [bool])>,
        provenance: String,
    ) -> Result<Prior> {
        let theta = grid.count(arm_configs.len());
        let mut sums: BTreeMap<String, (Family, usize, Vec<f64>)> = BTreeMap::new();
        let mut grasps = None;
        for (t, feasible) in objects {
            let k = *grasps.get_or_insert(feasible.len() / theta.max(1));
            let n = k * theta;
            if feasible.len() != n || k == 0 {
                return Err(Error::mismatch(format!(
                    "labels with {} candidates, the grid and arm configurations make {theta} per grasp ({k} grasps in the first)",
                    feasible.len()
                )));
            }
            let e = sums.entry(t.name().into()).or_insert_with(|| (t.family(), 0, vec![0.0; n]));
            e.1 += 1;
            for (s, &f) in e.2.iter_mut().zip(feasible) {
                *s += f as u8 as f64;
            }
        }
        let types = sums
            .into_iter()
            .map(|(k, (family, objects, s))| {
                (k, TypeRates { family, objects, rates: s.into_iter().map(|v| v / objects as f64).collect() })
            })
            .collect();
        Ok(Prior {
            format: FORMAT.into(),
            version: VERSION,
            provenance,
            grid: grid.clone(),
            arm_configs: arm_configs.to_vec(),
            types,
            grasps: grasps.unwrap_or(1),
        })
    }

    /// The rates an object of type `t` is scored with, the training objects behind them, and
    /// where they come from (its type, its family pooled, or all types pooled — weighted by
    /// object counts).
    pub fn rates_for(&self, t: ArticulationType) -> Option<(Vec<f64>, usize, String)> {
        if let Some(r) = self.types.get(t.name()) {
            return Some((r.rates.clone(), r.objects, t.name().into()));
        }
        let pool = |keep: &dyn Fn(&TypeRates) -> bool| {
            let sel: Vec<&TypeRates> = self.types.values().filter(|r| keep(r) && r.objects > 0).collect();
            let total: usize = sel.iter().map(|r| r.objects).sum();
            (total > 0).then(|| {
                let n = sel[0].rates.len();
                let rates =
                    (0..n).map(|i| sel.iter().map(|r| r.rates[i] * r.objects as f64).sum::<f64>() / total as f64);
                (rates.collect(), total)
            })
        };
        if let Some((r, n)) = pool(&|r| r.family == t.family()) {
            return Some((r, n, format!("{} pooled", t.family())));
        }
        pool(&|_| true).map(|(r, n)| (r, n, "all types pooled".into()))
    }

    /// Checks the file's own consistency (after reading it).
    pub fn validate(&self) -> std::result::Result<(), String> {
        if self.format != FORMAT || self.version != VERSION {
            return Err(format!("expected {FORMAT} v{VERSION}, found {} v{}", self.format, self.version));
        }
        let n = self.grid.count(self.arm_configs.len()) * self.grasps;
        if self.grasps == 0 {
            return Err("0 grasps per handle".into());
        }
        for (k, r) in &self.types {
            if r.rates.len() != n {
                return Err(format!(
                    "type {k}: {} rates, the grid has {n} candidates ({} grasps per handle)",
                    r.rates.len(),
                    self.grasps
                ));
            }
            if let Some(v) = r.rates.iter().find(|v| !(0.0..=1.0).contains(*v)) {
                return Err(format!("type {k}: rate {v} outside [0, 1]"));
            }
        }
        if self.types.is_empty() {
            return Err("no articulation type has rates".into());
        }
        Ok(())
    }
}

/// A prior as a scorer (`prior:FILE`).
#[derive(Debug, Clone)]
pub struct PriorScorer {
    pub prior: Prior,
    /// The file it was read from, for names and records.
    pub file: String,
}

impl Scorer for PriorScorer {
    fn name(&self) -> String {
        format!("prior:{}", self.file)
    }
    fn inputs(&self, obj: &ArticulatedObject) -> serde_json::Value {
        let from = self.prior.rates_for(obj.articulation).map(|(_, _, f)| f);
        serde_json::json!({"prior": self.file, "provenance": self.prior.provenance, "rates_of": from})
    }
    fn score(&self, input: &ScoreInput) -> Result<Vec<f64>> {
        Ok(self.rates(input)?.0)
    }
}

impl PriorScorer {
    /// The rates of the input's object and the training objects behind them; an error when the
    /// prior was made for another grid or set of arm configurations.
    pub fn rates(&self, input: &ScoreInput) -> Result<(Vec<f64>, usize)> {
        if input.grid != &self.prior.grid || input.arm_configs != self.prior.arm_configs.as_slice() {
            return Err(Error::mismatch(format!(
                "prior {} was made for another grid or set of arm configurations than the one decoding {}",
                self.file, input.obj.id
            )));
        }
        let (rates, objects, _) = self
            .prior
            .rates_for(input.obj.articulation)
            .ok_or_else(|| Error::mismatch(format!("prior {} has no rates", self.file)))?;
        Ok((rates, objects))
    }

    /// The rates as log-odds, each smoothed as (successes + ½) / (objects + 1) (Jeffreys): a
    /// candidate no training object solved is unlikely, not impossible, and finite.
    pub fn log_odds(&self, input: &ScoreInput) -> Result<Vec<f64>> {
        let (rates, n) = self.rates(input)?;
        let n = n as f64;
        Ok(rates.iter().map(|r| ((r * n + 0.5) / ((1.0 - r) * n + 0.5)).ln()).collect())
    }
}
