//! The learned scorer against onnxruntime: a small random ONNX model (made by the oracle script
//! with the `onnx` package) scores rendered inputs in tract exactly as onnxruntime does; bad
//! models are refused with clear errors. numpy, onnx and onnxruntime are installed by the test
//! into its own venv under the target directory.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use crate::common;
use common::mpao;

fn python() -> PathBuf {
    common::onnx_python()
}

fn oracle(args: &[&str]) -> Output {
    common::onnx_oracle("onnx_scorer.py", args)
}

fn object(name: &str) -> (String, String) {
    let ds = crate::common::root().join("assets/dataset");
    let scene = name.split('_').take(2).collect::<Vec<_>>().join("_"); // kitchen_000_02_drawer -> kitchen_000
    (
        ds.join(&scene).join("scene.obj").to_str().unwrap().to_string(),
        ds.join(&scene).join("objects").join(format!("{name}.json")).to_str().unwrap().to_string(),
    )
}

/// Scores three rendered objects (one per family) with `mpao score --scorer SCORER`, runs the
/// same saved inputs through onnxruntime, and checks they agree to 1e-4. Returns the input side,
/// the scorer name in the score files and every output.
fn compare_with_onnxruntime(dir: &Path, scorer: &str, model: &Path) -> (Vec<u64>, Vec<String>, Vec<Vec<f64>>) {
    let (mut shapes, mut names, mut outs) = (Vec::new(), Vec::new(), Vec::new());
    for name in ["kitchen_000_02_drawer", "bathroom_002_02_vanity_door", "bathroom_002_00_toilet_lid"] {
        let (scene, obj) = object(name);
        let (inp, out) = (dir.join(format!("{name}.npy")), dir.join(format!("{name}.json")));
        let args = ["score", "--scene", &scene, "--object", &obj, "--scorer", scorer];
        let o = mpao(&[&args[..], &["--save-input", inp.to_str().unwrap(), "--out", out.to_str().unwrap()]].concat());
        assert!(o.status.success(), "{name}: {}", String::from_utf8_lossy(&o.stderr));
        let (shape, x) = mpao::io::npy::read_npy_f32(&inp).unwrap();
        assert!(x.iter().any(|&v| v > 0.0), "{name}: the input is an image");
        assert_eq!(shape[..2], [1, 4], "{name}");
        shapes.push(shape[2]);
        let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
        names.push(v["scorer"].as_str().unwrap().to_string());
        let ours: Vec<f64> = v["scores"].as_array().unwrap().iter().map(|s| s.as_f64().unwrap()).collect();
        let theirs: Vec<f64> =
            String::from_utf8(oracle(&["run", model.to_str().unwrap(), inp.to_str().unwrap()]).stdout)
                .unwrap()
                .lines()
                .map(|l| l.parse().unwrap())
                .collect();
        assert_eq!((ours.len(), theirs.len()), (7040, 7040));
        let worst = ours.iter().zip(&theirs).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
        assert!(worst <= 1e-4, "{name}: tract and onnxruntime differ by {worst}");
        outs.push(theirs);
    }
    (shapes, names, outs)
}

#[test]
fn tract_scores_equal_onnxruntime_on_rendered_inputs() {
    let dir = tempfile::tempdir().unwrap();
    let model = dir.path().join("scorer.onnx");
    oracle(&["make", model.to_str().unwrap(), "64"]);
    let scorer = format!("onnx:{}", model.display());
    let (sides, _, outs) = compare_with_onnxruntime(dir.path(), &scorer, &model);
    assert_eq!(sides, [64, 64, 64]);
    assert!(outs.iter().all(|o| o.iter().any(|v| v.abs() > 0.01)), "the outputs are not all zero");
    // The scorer drives a search like any other.
    let (scene, obj) = object("kitchen_000_02_drawer");
    let o = mpao(&["search", "--scene", &scene, "--object", &obj, "--scorer", &scorer]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(String::from_utf8_lossy(&o.stdout).contains("found a feasible plan"));
}

#[test]
fn malformed_and_wrong_shape_models_are_refused_by_name() {
    let dir = tempfile::tempdir().unwrap();
    let (scene, obj) = object("kitchen_000_02_drawer");
    let out = dir.path().join("s.json");
    let score = |model: &Path| {
        mpao(&[
            "score",
            "--scene",
            &scene,
            "--object",
            &obj,
            "--scorer",
            &format!("onnx:{}", model.display()),
            "--out",
            out.to_str().unwrap(),
        ])
    };
    let err = |o: &Output| String::from_utf8_lossy(&o.stderr).into_owned();
    let garbage = dir.path().join("garbage.onnx");
    std::fs::write(&garbage, b"this is not a protobuf").unwrap();
    let o = score(&garbage);
    assert_eq!(o.status.code(), Some(1));
    assert!(err(&o).contains("garbage.onnx") && err(&o).contains("not a readable ONNX model"), "{}", err(&o));
    let o = score(&dir.path().join("missing.onnx"));
    assert_eq!(o.status.code(), Some(1));
    assert!(err(&o).contains("missing.onnx"), "{}", err(&o));
    let bad = dir.path().join("three_channels.onnx");
    oracle(&["make", bad.to_str().unwrap(), "64", "--bad-input"]);
    let o = score(&bad);
    assert_eq!(o.status.code(), Some(1));
    assert!(err(&o).contains("three_channels.onnx") && err(&o).contains("expected [1, 4, S, S]"), "{}", err(&o));
    assert!(!err(&o).contains("panicked"));
    // Scorers without an image have no input to save.
    let o = mpao(&[
        "score",
        "--scene",
        &scene,
        "--object",
        &obj,
        "--scorer",
        "random",
        "--save-input",
        "x.npy",
        "--out",
        out.to_str().unwrap(),
    ]);
    // A flag that does not go with the scorer: a command-line mistake.
    assert_eq!(o.status.code(), Some(2));
    assert!(err(&o).contains("takes no image"));
}

/// The shipped model (`onnx` without a file) is the one its card describes, and tract runs it
/// as onnxruntime does on rendered views of objects of each family.
#[test]
fn shipped_model_matches_its_card_and_onnxruntime() {
    let root = crate::common::root();
    let model = root.join("assets/models/scorer.onnx");
    let card: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(root.join("assets/models/scorer.json")).unwrap()).unwrap();
    let bytes = std::fs::read(&model).unwrap();
    assert!(bytes.len() <= 50 << 20, "the shipped model is {} bytes", bytes.len());
    assert_eq!(card["bytes"].as_u64(), Some(bytes.len() as u64), "card and model differ in size");
    let sha = Command::new(python())
        .args(["-c", "import hashlib, sys; print(hashlib.sha256(open(sys.argv[1], 'rb').read()).hexdigest())"])
        .arg(&model)
        .output()
        .unwrap();
    assert_eq!(String::from_utf8_lossy(&sha.stdout).trim(), card["sha256"].as_str().unwrap(), "card's sha256");
    let side = card["input"]["shape"][2].as_u64().unwrap();
    for k in ["train_loss", "val_loss", "val_ap"] {
        assert!(card["final"][k].is_f64(), "card lacks final.{k}");
    }
    let dir = tempfile::tempdir().unwrap();
    let (sides, names, _) = compare_with_onnxruntime(dir.path(), "onnx", &model);
    assert_eq!(sides, [side; 3], "the input the card names");
    assert!(names.iter().all(|n| n == "onnx"), "{names:?}");
}

#[test]
fn shipped_prior_is_the_shipped_models_train_split() {
    // `blend` anchors the shipped model to the success rates of the split it was trained on:
    // the same dataset, as many objects, the default grid and arm configurations.
    let root = crate::common::root();
    let card: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(root.join("assets/models/scorer.json")).unwrap()).unwrap();
    let p = mpao::io::prior::shipped_prior().unwrap().prior;
    let objects: usize = p.types.values().map(|t| t.objects).sum();
    assert_eq!(Some(objects as u64), card["training"]["data"]["train_objects"].as_u64());
    let data = "--scenes 186 --seed 2027 --variety varied";
    assert!(card["training"]["data"]["dataset"].as_str().unwrap().contains(data));
    assert!(p.provenance.contains(data) && p.provenance.contains("--split train"), "{}", p.provenance);
    assert_eq!(p.grid, mpao::candidates::GridSpec::default());
    assert_eq!(p.arm_configs, mpao::candidates::ArmConfigs::embedded().configs);
    assert_eq!(p.grasps, 1);
    let names: Vec<&str> = p.types.keys().map(|k| k.as_str()).collect();
    assert_eq!(names, ["down_hinge", "prismatic", "up_hinge", "vertical_hinge_left", "vertical_hinge_right"]);
    assert_eq!(
        std::fs::read_to_string(root.join(mpao::search::blend::SHIPPED_PRIOR_NAME)).unwrap(),
        mpao::search::blend::SHIPPED_PRIOR
    );
}
