//! Image scorers looking at a given image (`--view VIEWS.json --view-index K` on score and
//! search, `eval --scorer-views`): the files `mpao render` writes, read back, are the very input
//! the scorer renders for itself; images of another size are fitted to the model's; bad image
//! files are refused by name.

use std::path::Path;

use crate::common;
use common::{embedded, mpao, s};

const DRAWER: &str = "kitchen_000_02_drawer";

fn json(p: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap()
}

fn ok(o: &std::process::Output) {
    assert!(o.status.success(), "{}{}", String::from_utf8_lossy(&o.stdout), String::from_utf8_lossy(&o.stderr));
}

/// `mpao score --scorer onnx` of the embedded drawer with extra flags: its input tensor and
/// scores.
fn score(dir: &Path, tag: &str, extra: &[&str]) -> (Vec<u64>, Vec<f32>, Vec<f64>) {
    score_of(DRAWER, "onnx", dir, tag, extra)
}

fn score_of(object: &str, scorer: &str, dir: &Path, tag: &str, extra: &[&str]) -> (Vec<u64>, Vec<f32>, Vec<f64>) {
    let root = embedded();
    let (scene, obj) = (root.join("kitchen_000/scene.obj"), root.join(format!("kitchen_000/objects/{object}.json")));
    let (inp, out) = (dir.join(format!("{tag}.npy")), dir.join(format!("{tag}.json")));
    let mut a = vec!["score", "--scene", s(&scene), "--object", s(&obj), "--scorer", scorer];
    a.extend(["--save-input", s(&inp), "--out", s(&out)]);
    a.extend(extra);
    ok(&mpao(&a));
    let (shape, x) = mpao::io::npy::read_npy_f32(&inp).unwrap();
    let scores = json(&out)["scores"].as_array().unwrap().iter().map(|v| v.as_f64().unwrap()).collect();
    (shape, x, scores)
}

fn render(dir: &Path, size: &str) -> std::path::PathBuf {
    render_of(DRAWER, dir, size)
}

fn render_of(object: &str, dir: &Path, size: &str) -> std::path::PathBuf {
    let root = embedded();
    let (scene, obj) = (root.join("kitchen_000/scene.obj"), root.join(format!("kitchen_000/objects/{object}.json")));
    let out = dir.join(format!("views{size}"));
    ok(&mpao(&["render", "--scene", s(&scene), "--object", s(&obj), "--out", s(&out), "--size", size, "--views", "3"]));
    out.join(format!("{object}.views.json"))
}

#[test]
fn a_given_image_is_what_the_scorer_sees() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let side = mpao::search::learned::LearnedScorer::shipped().unwrap().size;
    let views = render(d, &side.to_string());
    // View 0 read back from its PNG and .npy is the input the scorer renders itself.
    let (shape, own, own_scores) = score(d, "own", &[]);
    assert_eq!(shape, [1, 4, side as u64, side as u64]);
    let (_, given, given_scores) = score(d, "given0", &["--view", s(&views), "--view-index", "0"]);
    assert!(own == given, "view 0 from its files differs from view 0 rendered");
    assert!(own_scores == given_scores, "the scores differ");
    // View 2 is another image, and it is view 2 as the library renders it.
    let (_, v2, v2_scores) = score(d, "given2", &["--view", s(&views), "--view-index", "2"]);
    let root = embedded();
    let (scene, _) =
        mpao::io::scene_mesh::load_scene(&root.join("kitchen_000/scene.obj"), mpao::io::scene_mesh::Up::Z).unwrap();
    let obj = mpao::io::object::load_object(&root.join(format!("kitchen_000/objects/{DRAWER}.json"))).unwrap();
    let want = mpao::render::input_tensor(&mpao::render::render_view(&scene, &obj, 2, 0, side).1);
    assert!(v2 == want, "view 2 from its files differs from view 2 rendered");
    assert!(v2 != own, "view 2 is view 0");
    assert!(v2_scores != own_scores, "view 2 scored as view 0");

    // A 224 px image is fitted to the model's side: close to the image rendered at that side
    // (depth by nearest pixel, colours filtered), not shifted or flipped.
    let big = render(d, "224");
    let (shape, fitted, _) = score(d, "fitted", &["--view", s(&big), "--view-index", "0"]);
    assert_eq!(shape, [1, 4, side as u64, side as u64]);
    let n = (side * side) as usize;
    let mut dd: Vec<f32> = fitted[3 * n..].iter().zip(&own[3 * n..]).map(|(a, b)| (a - b).abs() * 5.0).collect();
    dd.sort_by(f32::total_cmp);
    assert!(dd[n / 2] < 0.01, "median depth difference {} m", dd[n / 2]);
    let mean_rgb = fitted[..3 * n].iter().zip(&own[..3 * n]).map(|(a, b)| (a - b).abs()).sum::<f32>() / (3 * n) as f32;
    assert!(mean_rgb < 0.05, "mean colour difference {mean_rgb}");
    let cam = |f: &Path| mpao::io::annotation::load_camera(f, 0).unwrap().0;
    let fit = mpao::render::fit_view(&mpao::io::annotation::load_view(&big, 0).unwrap(), side);
    let small = cam(&views);
    for (a, b) in [(fit.camera.fx, small.fx), (fit.camera.cx, small.cx), (fit.camera.cy, small.cy)] {
        assert!((a - b).abs() < 1e-9, "{a} vs {b}");
    }

    // Bad image files are refused, naming the file.
    let mut v = json(&views);
    v["views"][0]["rgb"] = "missing.png".into();
    let bad = d.join("bad.views.json");
    std::fs::write(&bad, v.to_string()).unwrap();
    let root = embedded();
    let (sc, ob) = (root.join("kitchen_000/scene.obj"), root.join(format!("kitchen_000/objects/{DRAWER}.json")));
    let base = ["score", "--scene", s(&sc), "--object", s(&ob), "--scorer", "onnx", "--out", "x.json", "--view"];
    let o = mpao(&[&base[..], &[s(&bad)]].concat());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success() && err.contains("missing.png"), "{err}");
    // The 224 px colour image with the small view's camera and depth.
    let mut v = json(&views);
    v["views"][0]["rgb"] = format!("../views224/{}", json(&big)["views"][0]["rgb"].as_str().unwrap()).into();
    let wrong = views.parent().unwrap().join("wrong.views.json");
    std::fs::write(&wrong, v.to_string()).unwrap();
    let o = mpao(&[&base[..], &[s(&wrong)]].concat());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success() && err.contains("224 × 224 px"), "{err}");
}

#[test]
fn eval_scores_each_view_on_its_own() {
    // A door, and a random model (the oracle's, `onnx` package) that ranks it differently from
    // views 0 and 2 (the shipped one needs 1 try from both).
    const DOOR: &str = "kitchen_000_03_cabinet_door";
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let model = d.join("random.onnx");
    common::onnx_oracle("onnx_scorer.py", &["make", s(&model), "64", "--no-bias"]);
    let scorer = format!("onnx:{}", model.display());
    let ds = common::kitchen_000_dataset(d, &[DOOR]);
    let labels = d.join("labels");
    ok(&mpao(&["label", "--dataset", s(&ds), "--format", "json", "--out", s(&labels)]));
    let out = d.join("eval");
    let a = ["eval", "--dataset", s(&ds), "--labels", s(&labels), "--scorer", &scorer, "--scorer", "random"];
    ok(&mpao(&[&a[..], &["--scorer-views", "0,2", "--out", s(&out)]].concat()));
    let e = json(&out.join("eval.json"));
    let scorers: Vec<&str> = e["objects"].as_array().unwrap().iter().map(|o| o["scorer"].as_str().unwrap()).collect();
    assert_eq!(scorers, ["onnx@v0", "onnx@v2", "random"]);
    // Each row's tries are those of the scores `mpao score` gives from that view's files.
    let views = render_of(DOOR, d, "64");
    let l = json(&labels.join(format!("kitchen_000/{DOOR}.labels.json")));
    let feasible: Vec<bool> =
        l["candidates"].as_array().unwrap().iter().map(|c| c["success"].as_bool().unwrap()).collect();
    let mut seen = Vec::new();
    for (k, row) in [(0, 0), (2, 1)] {
        let (_, _, scores) =
            score_of(DOOR, &scorer, d, &format!("v{k}"), &["--view", s(&views), "--view-index", &k.to_string()]);
        let want = mpao::search::tries_from_labels(&scores, &feasible);
        let got = e["objects"][row]["results"][0]["tries"].as_u64().map(|t| t as usize);
        assert_eq!(got, want, "view {k}");
        seen.push(want);
    }
    assert_ne!(seen[0], seen[1], "the views must differ for this test to tell them apart");
    for bad in ["0,0", "x"] {
        let o = mpao(&[&a[..], &["--scorer-views", bad, "--out", s(&out)]].concat());
        assert_eq!(o.status.code(), Some(2), "{bad}: {}", String::from_utf8_lossy(&o.stderr));
    }
    // Shifted views: the image scorer sees another image (other tries from some shift), the
    // random scorer is untouched, and the file says how the views were moved.
    let tries = |e: &serde_json::Value, row: usize| e["objects"][row]["results"][0]["tries"].as_u64();
    let mut shifted = Vec::new();
    for shift in ["15,0.3", "-15,-0.3", "30,0"] {
        let out = d.join(format!("eval{shift}"));
        ok(&mpao(&[&a[..], &[&format!("--view-shift={shift}"), "--out", s(&out)]].concat()));
        let f = json(&out.join("eval.json"));
        let want: Vec<f64> = shift.split(',').map(|x| x.parse().unwrap()).collect();
        assert_eq!(f["view_shift"], serde_json::json!(want), "{shift}");
        assert_eq!(tries(&f, 1), tries(&e, 2), "{shift}: random does not look at the image");
        shifted.push(tries(&f, 0));
    }
    assert!(shifted.iter().any(|&t| t != tries(&e, 0)), "no shift changed the model's tries: {shifted:?}");
    assert!(json(&out.join("eval.json")).get("view_shift").is_none(), "unshifted runs say nothing of a shift");
    for bad in ["15", "x,0", "91,0", "0,1.5", "nan,0"] {
        let o = mpao(&[&a[..], &[&format!("--view-shift={bad}"), "--out", s(&out)]].concat());
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(o.status.code() == Some(2) && err.contains("--view-shift"), "{bad}: {err}");
    }
}
