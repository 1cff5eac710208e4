//! The paper's Table 2 and Fig. 5 from labels (`mpao stats --table2`, `--fig5`).
//!
//! Table 2: per articulation type, the share of objects with a feasible plan, the deviation of
//! the successful plans, the number of initializations a random order needs, and the time —
//! beside the paper's own figures. Fig. 5: for the plans that get through IK and collisions,
//! the share within each deviation tolerance.
//!
//! From labels alone (no second decode): the tries of a uniformly random order are its exact
//! expectation, (N + 1) / (k + 1) for k feasible of N candidates (the first success of a random
//! permutation without replacement), and its time that expectation times the object's mean
//! labelling time per candidate.

use crate::labels::LabelFile;
use crate::object::Family;
use std::collections::BTreeMap;

/// The paper's Table 2 (its SeqIK + θ₀ search over ArtObjSim): objects solved (%), median
/// initializations, time (s) per object. Its deviations are given as means over all types:
/// 0.0005–0.0029 m and 0.0006–0.0028 rad.
pub fn paper(f: Family) -> (f64, f64, f64) {
    match f {
        Family::Prismatic => (99.1, 38.0, 9.8),
        Family::VerticalHinge => (63.3, 1118.0, 434.0),
        Family::DownHinge => (71.8, 896.0, 517.0),
        Family::UpHinge => (44.7, 1221.0, 13154.0),
    }
}

/// One type's row.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Row {
    pub family: Family,
    pub objects: usize,
    pub solved: usize,
    /// Successful plans (candidates) over all objects of the type.
    pub plans: usize,
    /// Each successful plan's largest deviation from the path: median and mean (m, rad).
    pub translation_median: f64,
    pub translation_mean: f64,
    pub rotation_median: f64,
    pub rotation_mean: f64,
    /// Median over solved objects of the expected tries of a random order.
    pub tries_median: f64,
    /// Median over solved objects of the expected time of a random order to its first
    /// feasible plan (s), and of the time to label all of Θ.
    pub seconds_median: f64,
    pub label_seconds_median: f64,
}

impl Row {
    pub fn success_rate(&self) -> f64 {
        100.0 * self.solved as f64 / self.objects.max(1) as f64
    }
}

/// The expected position of the first of `k` feasible candidates among `n` in a uniformly
/// random order (1-based; k ≥ 1).
pub fn expected_random_tries(n: usize, k: usize) -> f64 {
    (n as f64 + 1.0) / (k as f64 + 1.0)
}

fn median(v: &[f64]) -> f64 {
    crate::math::median(v).unwrap_or(f64::NAN)
}

fn mean(v: &[f64]) -> f64 {
    if v.is_empty() { f64::NAN } else { v.iter().sum::<f64>() / v.len() as f64 }
}

/// What one object adds to its type's row.
#[derive(Debug, Default, Clone)]
pub struct Acc {
    objects: usize,
    solved: usize,
    translation: Vec<f64>,
    rotation: Vec<f64>,
    tries: Vec<f64>,
    seconds: Vec<f64>,
    label_seconds: Vec<f64>,
}

impl Acc {
    pub fn add(&mut self, l: &LabelFile) {
        let n = l.candidates.len();
        let k = l.candidates.iter().filter(|c| c.outcome.success).count();
        self.objects += 1;
        self.label_seconds.push(l.seconds);
        for c in l.candidates.iter().filter(|c| c.outcome.success) {
            self.translation.push(c.outcome.max_translation);
            self.rotation.push(c.outcome.max_rotation);
        }
        if k > 0 {
            self.solved += 1;
            let tries = expected_random_tries(n, k);
            self.tries.push(tries);
            self.seconds.push(tries * l.seconds / n as f64);
        }
    }

    pub fn row(&self, family: Family) -> Row {
        Row {
            family,
            objects: self.objects,
            solved: self.solved,
            plans: self.translation.len(),
            translation_median: median(&self.translation),
            translation_mean: mean(&self.translation),
            rotation_median: median(&self.rotation),
            rotation_mean: mean(&self.rotation),
            tries_median: median(&self.tries),
            seconds_median: median(&self.seconds),
            label_seconds_median: median(&self.label_seconds),
        }
    }
}

/// Table 2's rows of a set of label files, in the paper's order of the types.
#[derive(Debug, Default)]
pub struct Table2 {
    by: BTreeMap<Family, Acc>,
}

impl Table2 {
    pub fn add(&mut self, l: &LabelFile) {
        self.by.entry(l.family).or_default().add(l);
    }

    pub fn rows(&self) -> Vec<Row> {
        self.by.iter().map(|(f, a)| a.row(*f)).collect()
    }
}

fn fmt(v: f64, digits: usize) -> String {
    if v.is_finite() { format!("{v:.digits$}") } else { "—".into() }
}

/// The table as Markdown, each of mpao's figures beside the paper's.
pub fn markdown(rows: &[Row], source: &str) -> String {
    let mut s = format!(
        "Table 2 from {source}: objects with a feasible plan; each successful plan's largest deviation from the handle's path (median, mean in brackets); initializations a random order needs (median over solved objects of the exact expectation (N + 1) / (k + 1)); time to the first feasible plan in that order (expectation × the mean labelling time per candidate) and to label all of Θ. The paper's figures in the columns marked *paper* (its deviations are means over all types: 0.0005–0.0029 m, 0.0006–0.0028 rad).\n\n"
    );
    s += "| type | objects | success | *paper* | translation (m) | rotation (rad) | initializations | *paper* | time (s) | *paper* | full Θ (s) |\n";
    s += "|---|---|---|---|---|---|---|---|---|---|---|\n";
    for r in rows {
        let (ps, pt, pz) = paper(r.family);
        s += &format!(
            "| {} | {} | {:.1} % | {ps:.1} % | {} ({}) | {} ({}) | {} | {pt:.0} | {} | {pz:.1} | {} |\n",
            r.family,
            r.objects,
            r.success_rate(),
            fmt(r.translation_median, 4),
            fmt(r.translation_mean, 4),
            fmt(r.rotation_median, 4),
            fmt(r.rotation_mean, 4),
            fmt(r.tries_median, 1),
            fmt(r.seconds_median, 3),
            fmt(r.label_seconds_median, 2),
        );
    }
    s
}

/// The table as CSV rows (header first): mpao's and the paper's figures per type.
pub fn csv_records(rows: &[Row]) -> Vec<Vec<String>> {
    let mut out = vec![
        [
            "type",
            "objects",
            "solved",
            "success_pct",
            "paper_success_pct",
            "plans",
            "translation_median_m",
            "translation_mean_m",
            "rotation_median_rad",
            "rotation_mean_rad",
            "initializations_median",
            "paper_initializations_median",
            "seconds_median",
            "paper_seconds",
            "label_seconds_median",
        ]
        .map(String::from)
        .to_vec(),
    ];
    for r in rows {
        let (ps, pt, pz) = paper(r.family);
        out.push(vec![
            r.family.to_string(),
            r.objects.to_string(),
            r.solved.to_string(),
            r.success_rate().to_string(),
            ps.to_string(),
            r.plans.to_string(),
            r.translation_median.to_string(),
            r.translation_mean.to_string(),
            r.rotation_median.to_string(),
            r.rotation_mean.to_string(),
            r.tries_median.to_string(),
            pt.to_string(),
            r.seconds_median.to_string(),
            pz.to_string(),
            r.label_seconds_median.to_string(),
        ]);
    }
    out
}

/// Fig. 5's tolerances: 21 steps, evenly on a log scale from 0.001 to 0.1 (m for translation,
/// rad for rotation); the method's 0.01 is the middle one.
pub fn fig5_tolerances() -> Vec<f64> {
    (0..=20).map(|i| 10f64.powf(-3.0 + 0.1 * i as f64)).collect()
}

/// One type's plans that get through IK, the goal and collisions: each plan's largest deviation
/// over its whole path (m, rad), grouped by object.
#[derive(Debug, Default, Clone)]
pub struct Fig5 {
    /// Per type: objects, and per object its plans' (translation, rotation).
    by: BTreeMap<Family, Vec<Vec<(f64, f64)>>>,
    /// Deviation failures in files made before the whole path was recorded (left out).
    pub unmeasured: usize,
}

/// One point of a type's curves.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Fig5Point {
    pub family: Family,
    pub tolerance: f64,
    /// Plans through IK, goal and collisions, over all objects of the type.
    pub plans: usize,
    /// Shares of those plans within the tolerance: in translation, in rotation, in both.
    pub translation: f64,
    pub rotation: f64,
    pub both: f64,
    /// Share of the type's objects with a plan within the tolerance in both.
    pub objects_solved: f64,
}

impl Fig5 {
    pub fn add(&mut self, l: &LabelFile) {
        let mut plans = Vec::new();
        for c in &l.candidates {
            match &c.outcome.failure {
                // A success's deviation is measured over every state.
                None => plans.push((c.outcome.max_translation, c.outcome.max_rotation)),
                Some(crate::feasibility::Failure::Deviation { whole, .. }) => match whole {
                    Some(w) if w.collision_free => plans.push((w.max_translation, w.max_rotation)),
                    Some(_) => {}
                    None => self.unmeasured += 1,
                },
                Some(_) => {}
            }
        }
        self.by.entry(l.family).or_default().push(plans);
    }

    pub fn points(&self) -> Vec<Fig5Point> {
        let mut out = Vec::new();
        for (f, objects) in &self.by {
            let all: Vec<(f64, f64)> = objects.iter().flatten().copied().collect();
            let share = |ok: &dyn Fn(&(f64, f64)) -> bool| {
                if all.is_empty() { f64::NAN } else { all.iter().filter(|p| ok(p)).count() as f64 / all.len() as f64 }
            };
            for t in fig5_tolerances() {
                // Within the tolerance as the checker counts it: strictly below.
                let solved = objects.iter().filter(|o| o.iter().any(|p| p.0 < t && p.1 < t)).count();
                out.push(Fig5Point {
                    family: *f,
                    tolerance: t,
                    plans: all.len(),
                    translation: share(&|p| p.0 < t),
                    rotation: share(&|p| p.1 < t),
                    both: share(&|p| p.0 < t && p.1 < t),
                    objects_solved: solved as f64 / objects.len() as f64,
                });
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn medians_and_means() {
        assert_eq!(median(&[3.0, 1.0, 2.0]), 2.0);
        assert_eq!(median(&[4.0, 1.0, 2.0, 3.0]), 2.5);
        assert!(median(&[]).is_nan());
        assert_eq!(mean(&[1.0, 2.0, 6.0]), 3.0);
    }

    /// Every order of n candidates, k of them feasible: the mean position of the first feasible
    /// one, counted over all n! permutations.
    fn brute_force(n: usize, k: usize) -> f64 {
        fn perms(items: &mut Vec<bool>, at: usize, out: &mut Vec<usize>) {
            if at == items.len() {
                out.push(items.iter().position(|&f| f).unwrap() + 1);
                return;
            }
            for i in at..items.len() {
                items.swap(at, i);
                perms(items, at + 1, out);
                items.swap(at, i);
            }
        }
        let mut items: Vec<bool> = (0..n).map(|i| i < k).collect();
        let mut firsts = Vec::new();
        perms(&mut items, 0, &mut firsts);
        firsts.iter().sum::<usize>() as f64 / firsts.len() as f64
    }

    #[test]
    fn the_expected_tries_of_a_random_order_are_those_of_every_permutation() {
        for (n, k) in [(1, 1), (5, 1), (5, 2), (6, 3), (7, 7), (8, 2)] {
            let (e, b) = (expected_random_tries(n, k), brute_force(n, k));
            assert!((e - b).abs() < 1e-12, "n {n} k {k}: {e} vs {b}");
        }
    }
}
