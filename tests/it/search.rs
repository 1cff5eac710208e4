//! The search's parts checked by hand: the prior on a constructed label set, the evaluation
//! table of a constructed case, the order, the random scorer, and the search against the labels
//! on a constructed drawer.

use mpao::candidates::{ArmConfigs, GridSpec};
use mpao::feasibility::{CheckOptions, Checker, RobotAtHeight};
use mpao::generate::builder::MeshBuilder;
use mpao::io::robot::panda_robots;
use mpao::labels::label_all;
use mpao::object::{ArticulationType, Family, Group};
use mpao::scene::Scene;
use mpao::search::eval::{ObjectResult, curve, rows, tries_at};
use mpao::search::ik_init::{IkInitOptions, search_ik_init};
use mpao::search::{LabelsScorer, Prior, RandomScorer, ScoreInput, Scorer, order, search, tries_from_labels};
use std::sync::OnceLock;

use crate::common;

fn robots() -> &'static [RobotAtHeight] {
    static R: OnceLock<Vec<RobotAtHeight>> = OnceLock::new();
    R.get_or_init(|| panda_robots(&GridSpec::default().heights).unwrap())
}

/// A grid of 1 height × 1 row × 2 columns: 2 candidates per arm configuration.
fn tiny_grid() -> GridSpec {
    GridSpec { rows: 1, cols: 2, heights: vec![0.5], ..GridSpec::default() }
}

#[test]
fn prior_is_the_per_type_success_rate_computed_by_hand() {
    let g = tiny_grid();
    let arms = vec![vec![0.0; 7]; 2]; // 2 arm configurations: 4 candidates
    let (a, b, c, d) = ([true, false, true, false], [true, true, false, false], [false, true, false, true], [false; 4]);
    let objects: Vec<(ArticulationType, &[bool])> = vec![
        (ArticulationType::Prismatic, &a),
        (ArticulationType::Prismatic, &b),
        (ArticulationType::VerticalHingeLeft, &c),
        (ArticulationType::Prismatic, &d),
    ];
    let p = Prior::from_labels(&g, &arms, objects, "test".into()).unwrap();
    assert_eq!(p.types.len(), 2);
    let pr = &p.types["prismatic"];
    assert_eq!(pr.objects, 3);
    // Candidate 0 feasible for 2 of 3 drawers, 1 for 1 of 3, 2 for 1 of 3, 3 for none.
    assert_eq!(pr.rates, vec![2.0 / 3.0, 1.0 / 3.0, 1.0 / 3.0, 0.0]);
    assert_eq!(p.types["vertical_hinge_left"].rates, vec![0.0, 1.0, 0.0, 1.0]);
    // A right hinge has no rates of its own: its family's (the left hinge's) pooled.
    let (r, n, from) = p.rates_for(ArticulationType::VerticalHingeRight).unwrap();
    assert_eq!((r, n, from.as_str()), (vec![0.0, 1.0, 0.0, 1.0], 1, "vertical_hinge pooled"));
    // No hinge of the family at all: all types pooled, weighted by objects (3 drawers, 1 door).
    let (r, n, from) = p.rates_for(ArticulationType::DownHinge).unwrap();
    assert_eq!((n, from.as_str()), (4, "all types pooled"));
    let want = [2.0 / 4.0, 2.0 / 4.0, 1.0 / 4.0, 1.0 / 4.0];
    for (x, w) in r.iter().zip(want) {
        assert!((x - w).abs() < 1e-12, "{r:?}");
    }
    assert!(p.validate().is_ok());
    // Labels of the wrong length are refused.
    let short = [true];
    assert!(Prior::from_labels(&g, &arms, [(ArticulationType::Prismatic, &short[..])], String::new()).is_err());
}

fn res(articulation: ArticulationType, solvable: bool, tries: Option<usize>) -> ObjectResult {
    ObjectResult {
        object: format!("{articulation}-{tries:?}"),
        scene: "s".into(),
        articulation,
        family: articulation.family(),
        solvable,
        tries,
        tried: tries.unwrap_or(10),
        seconds: None,
        ik_attempts: None,
    }
}

#[test]
fn eval_table_of_a_constructed_case_is_what_hand_counting_gives() {
    // Prismatic: 4 objects, 3 solvable, solved in 1, 4 and 10 tries; one hinge solved in 7.
    let rs = vec![
        res(ArticulationType::Prismatic, true, Some(4)),
        res(ArticulationType::Prismatic, true, Some(1)),
        res(ArticulationType::Prismatic, false, None),
        res(ArticulationType::Prismatic, true, Some(10)),
        res(ArticulationType::VerticalHingeLeft, true, Some(7)),
    ];
    let t = rows("prior", &rs);
    assert_eq!(t.len(), 3, "prismatic, vertical_hinge, all");
    let p = &t[0];
    assert_eq!((p.family.name(), p.objects, p.solvable, p.solved), ("prismatic", 4, 3, 3));
    assert_eq!(p.solved_percent, 75.0);
    assert_eq!(p.median_tries, Some(4.0));
    assert_eq!(p.mean_tries, Some(5.0));
    // 50 % of 3 solvable = 2 objects: within 4 tries; 90 % = 3 objects: within 10.
    assert_eq!((p.tries_at_50, p.tries_at_90), (Some(4), Some(10)));
    let all = &t[2];
    assert_eq!((all.family.name(), all.objects, all.solved), ("all", 5, 4));
    assert_eq!(all.median_tries, Some(5.5), "tries 1, 4, 7, 10");
    // Curve: fraction of the 4 prismatic objects solved within k tries.
    let c = curve(&rs, Group::Family(Family::Prismatic), 12);
    assert_eq!(c.len(), 12);
    assert_eq!((c[0], c[2], c[3], c[8], c[9], c[11]), (0.25, 0.25, 0.5, 0.5, 0.75, 0.75));
    // A scorer that never gets to 90 %: None.
    let few = [res(ArticulationType::UpHinge, true, Some(3)), res(ArticulationType::UpHinge, true, None)];
    let refs: Vec<&ObjectResult> = few.iter().collect();
    assert_eq!((tries_at(&refs, 2, 0.5), tries_at(&refs, 2, 0.9)), (Some(3), None));
}

#[test]
fn order_is_by_score_then_index_with_nan_last() {
    assert_eq!(order(&[0.5, 0.9, 0.5, f64::NAN, 1.0, 0.9]), vec![4, 1, 5, 0, 2, 3]);
    assert_eq!(tries_from_labels(&[0.1, 0.3, 0.2], &[true, false, true]), Some(2));
    assert_eq!(tries_from_labels(&[0.1, 0.3, 0.2], &[false; 3]), None);
}

fn drawer_scene(obj: &mpao::object::ArticulatedObject) -> Scene {
    let mut b = MeshBuilder::new();
    b.cuboid([-3.0, -3.0, -0.05], [3.0, 4.0, 0.0], [150, 120, 90]);
    let back = 1.0 + obj.thickness + 0.03;
    b.cuboid([-0.6, back, 0.0], [0.6, back + 0.3, 1.0], [200, 200, 200]);
    Scene::new(b.finish()).unwrap()
}

#[test]
fn random_scorer_is_a_permutation_fixed_by_seed_and_object() {
    let obj = common::drawer();
    let scene = drawer_scene(&obj);
    let (g, arms) = (GridSpec::default(), ArmConfigs::embedded().configs);
    let input =
        ScoreInput { obj: &obj, scene: &scene, grid: &g, arm_configs: &arms, labels: None, view: Default::default() };
    let a = RandomScorer { seed: 7 }.score(&input).unwrap();
    assert_eq!(a, RandomScorer { seed: 7 }.score(&input).unwrap(), "same seed, same scores");
    let mut ranks: Vec<usize> = a.iter().map(|s| (s * 7040.0).round() as usize).collect();
    ranks.sort_unstable();
    assert_eq!(ranks, (1..=7040).collect::<Vec<_>>(), "one distinct score per candidate");
    let b = RandomScorer { seed: 8 }.score(&input).unwrap();
    assert_ne!(order(&a)[..20], order(&b)[..20], "another seed, another order");
    let mut other = obj.clone();
    other.id = "another drawer".into();
    let input2 = ScoreInput { obj: &other, ..input };
    assert_ne!(order(&a)[..20], order(&RandomScorer { seed: 7 }.score(&input2).unwrap())[..20]);
    // The labels scorer refuses to score without labels.
    assert!(LabelsScorer.score(&input).is_err());
}

#[test]
fn search_stops_at_the_first_feasible_candidate_the_labels_predict() {
    let obj = common::drawer();
    let scene = drawer_scene(&obj);
    let (g, arms) = (GridSpec::default(), ArmConfigs::embedded().configs);
    let checker = Checker::new(&obj, &scene, robots(), &arms, &g, CheckOptions::dense()).unwrap();
    let labels = label_all(&checker);
    let feasible: Vec<bool> = labels.iter().map(|o| o.success).collect();
    let input = ScoreInput {
        obj: &obj,
        scene: &scene,
        grid: &g,
        arm_configs: &arms,
        labels: Some(&labels),
        view: Default::default(),
    };
    for seed in [1, 2, 3] {
        let scores = RandomScorer { seed }.score(&input).unwrap();
        let want = tries_from_labels(&scores, &feasible).unwrap();
        let r = search(&checker, &scores, 7040);
        assert_eq!(r.tries_to_success(), Some(want), "seed {seed}");
        assert_eq!(r.tries.len(), want);
        for t in &r.tries {
            assert_eq!(&t.outcome, &labels[t.index.unwrap()], "a try decodes as its label");
        }
        // A budget below the answer finds nothing and stops there.
        if want > 1 {
            let r = search(&checker, &scores, want - 1);
            assert_eq!((r.found, r.tries.len()), (None, want - 1));
        }
    }
    let r = search(&checker, &LabelsScorer.score(&input).unwrap(), 7040);
    assert_eq!(r.tries_to_success(), Some(1), "the labels scorer needs one try");
}

#[test]
fn ik_init_candidates_reach_the_first_waypoint_and_open_the_drawer() {
    let obj = common::drawer();
    let scene = drawer_scene(&obj);
    let (g, arms) = (GridSpec::default(), ArmConfigs::embedded().configs);
    let checker = Checker::new(&obj, &scene, robots(), &arms, &g, CheckOptions::dense()).unwrap();
    let opts = IkInitOptions::new(200, 0, checker.opts.ik_first.clone());
    let r = search_ik_init(&checker, &opts, 200);
    let k = r.found.expect("ik-init opens a free-standing drawer");
    assert!(r.ik_attempts >= r.tries.len());
    // Every candidate stands in the grid's region, and θ₀ puts the tool on the first waypoint.
    for t in &r.tries {
        let kin = &robots()[t.height].robot.kin;
        let (dp, dr) = mpao::math::pose_distance(&(t.base * kin.fk_tip(&t.theta0)), &checker.targets[0]);
        assert!(dp < 1e-3 && dr < 1e-3, "tool {dp} m / {dr} rad from the first waypoint");
        assert!(t.base.translation.z.abs() < 1e-12);
    }
    // Same seeds, same candidates: deterministic.
    let again = search_ik_init(&checker, &opts, 200);
    assert_eq!(again.found, Some(k));
    assert_eq!(again.tries[k].theta0, r.tries[k].theta0);
}

#[test]
fn ik_init_jacobian_matches_finite_differences_of_the_tool_pose() {
    use mpao::search::ik_init::{BaseArm, base_arm_jacobian, tip_and_arm_jacobian};
    let obj = common::drawer();
    let scene = drawer_scene(&obj);
    let (g, arms) = (GridSpec::default(), ArmConfigs::embedded().configs);
    let checker = Checker::new(&obj, &scene, robots(), &arms, &g, CheckOptions::dense()).unwrap();
    let kin = &robots()[1].robot.kin;
    let s0 = BaseArm { height: 1, row: 3.3, col: 6.7, yaw: 0.2, q: arms[2].clone() };
    let mut ja = nalgebra::Matrix6xX::zeros(kin.dof());
    let (base, tip) = tip_and_arm_jacobian(&checker, kin, &s0, &mut ja);
    let j = base_arm_jacobian(&checker, &base, &tip, &ja);
    let h = 1e-6;
    for c in 0..3 + kin.dof() {
        let mut s = s0.clone();
        match c {
            0 => s.row += h,
            1 => s.col += h,
            2 => s.yaw += h,
            _ => s.q[c - 3] += h,
        }
        let (_, t2) = tip_and_arm_jacobian(&checker, kin, &s, &mut ja);
        let lin = (t2.translation.vector - tip.translation.vector) / h;
        let ang = mpao::math::rotation_vector(&(t2.rotation * tip.rotation.inverse())) / h;
        for k in 0..3 {
            assert!((j[(k, c)] - lin[k]).abs() < 1e-4, "column {c}, linear {k}: {} vs {}", j[(k, c)], lin[k]);
            assert!((j[(k + 3, c)] - ang[k]).abs() < 1e-4, "column {c}, angular {k}: {} vs {}", j[(k + 3, c)], ang[k]);
        }
    }
}

#[test]
fn blend_adds_each_candidates_logit_to_every_grasp_of_it() {
    use mpao::search::blend::combine;
    let logits = [1.0, -2.0, 0.5];
    // One grasp: logit + W · log-odds, candidate by candidate.
    assert_eq!(combine(&logits, &[0.0, 1.0, -1.0], 2.0), Some(vec![1.0, 0.0, -1.5]));
    // Two grasps (pairs g · 3 + i): candidate i's logit goes to both of its pairs.
    let lo = [0.0, 0.0, 0.0, 1.0, 1.0, 1.0];
    assert_eq!(combine(&logits, &lo, 0.5), Some(vec![1.0, -2.0, 0.5, 1.5, -1.5, 1.0]));
    // Weight 0 orders as the model does; a weight that dwarfs the logits as the prior does.
    assert_eq!(order(&combine(&logits, &[0.0; 3], 0.0).unwrap()), order(&logits));
    let lo = [-1.0, 2.0, 0.0];
    assert_eq!(order(&combine(&logits, &lo, 1e6).unwrap()), order(&lo));
    // Lengths that do not fit.
    assert_eq!(combine(&logits, &[0.0; 4], 1.0), None);
    assert_eq!(combine(&[], &[], 1.0), None);
}
