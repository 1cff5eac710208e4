//! Every kind of recording mpao writes, opened by path in the official Rerun viewers a user has
//! today — 0.36.3 (the SDK mpao writes with), 0.41.0 and the newest one pip brings — headless on
//! Mesa's software Vulkan driver (`tests/oracles/viewer_check.py` drives each viewer: the control
//! API where the viewer has one, `--screenshot-to` before). A recording fails a viewer when the
//! viewer shows no recording, logs a warning or an error, reports a problem in a view, or draws
//! a blank picture. The table (kind × viewer) is written to `target/tmp/viewer-matrix.md` and
//! printed; docs/recordings.md lists the same kinds. (The Python module's recording is checked
//! the same way by `python/tests/test_viewers.py`.)

use crate::common;

use common::{embedded, s};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;

/// The viewers checked besides the newest: the SDK's own version and the first with a control API.
const PINNED: [&str; 2] = ["0.36.3", "0.41.0"];

/// The newest rerun-sdk on the package registry (pip's answer).
fn newest_viewer() -> String {
    let o = Command::new("python3").args(["-m", "pip", "index", "versions", "rerun-sdk"]).output().unwrap();
    let text = String::from_utf8_lossy(&o.stdout);
    text.lines()
        .find_map(|l| l.strip_prefix("rerun-sdk (").and_then(|r| r.strip_suffix(')')))
        .map(str::to_string)
        .unwrap_or_else(|| panic!("{}", common::install_failure("rerun-sdk (its newest version)", &o)))
}

/// A venv with viewer `version` (shared with the recording tests' 0.36.3).
fn viewer(version: &str) -> PathBuf {
    let runs = |v: &Path| Command::new(v.join("bin/rerun")).arg("--version").output().is_ok_and(|o| o.status.success());
    common::venv(&format!("rerun-sdk-{version}"), &[&format!("rerun-sdk=={version}")], runs)
}

/// Mesa's software Vulkan driver (lavapipe): the viewers draw on the CPU, no GPU or display.
fn software_vulkan() -> PathBuf {
    let dir = Path::new("/usr/share/vulkan/icd.d");
    let found = std::fs::read_dir(dir)
        .into_iter()
        .flatten()
        .flatten()
        .map(|e| e.path())
        .find(|p| p.file_name().is_some_and(|n| n.to_string_lossy().starts_with("lvp_icd")));
    found.unwrap_or_else(|| {
        panic!("this test's oracle is missing: Mesa's software Vulkan driver (Debian: apt-get install mesa-vulkan-drivers; .ci/run installs it where it is root)")
    })
}

fn run_ok(args: &[&str], cwd: &Path) {
    let o = Command::new(env!("CARGO_BIN_EXE_mpao")).args(args).current_dir(cwd).output().unwrap();
    assert!(o.status.success(), "mpao {}: {}", args.join(" "), String::from_utf8_lossy(&o.stderr));
}

/// One recording of each kind, made from the embedded dataset: kind → file.
fn recordings(dir: &Path) -> BTreeMap<&'static str, PathBuf> {
    let ds = embedded();
    let d = s(&ds);
    let scene = ds.join("kitchen_006/scene.obj");
    let drawer = ds.join("kitchen_006/objects/kitchen_006_02_drawer.json");
    let door = ds.join("kitchen_006/objects/kitchen_006_06_cabinet_door.json");
    let (scene, drawer, door) = (s(&scene), s(&drawer), s(&door));
    let r = |name: &str| dir.join(format!("{name}.rrd"));
    let mut m = BTreeMap::new();
    run_ok(&["demo", "-o", s(&r("demo"))], dir);
    m.insert("demo", r("demo"));
    run_ok(&["inspect", "--scene", scene, "--object", drawer, "-o", s(&r("inspect"))], dir);
    m.insert("inspect", r("inspect"));
    run_ok(&["inspect", "--scene", scene, "--object", door, "--scorer", "onnx", "-o", s(&r("inspect-scorer"))], dir);
    m.insert("inspect --scorer onnx (search played back)", r("inspect-scorer"));
    run_ok(
        &["inspect", "--scene", scene, "--object", drawer, "--obstacles", "depth", "-o", s(&r("inspect-depth"))],
        dir,
    );
    m.insert("inspect --obstacles depth (depth voxels)", r("inspect-depth"));
    // A view rendered and the drawer's true corners as its 2D annotation (what `lift` reads).
    let views = dir.join("views");
    run_ok(&["render", "--scene", scene, "--object", drawer, "--out", s(&views), "--views", "1"], dir);
    let index = views.join("kitchen_006_02_drawer.views.json");
    let obj = mpao::io::object::load_object(Path::new(drawer)).unwrap();
    let (cam, _) = mpao::io::annotation::load_camera(&index, 0).unwrap();
    let (face, handle) = mpao::lift::project_annotation(&cam, &obj).unwrap();
    let ann = dir.join("ann.json");
    let a = serde_json::json!({"format": "mpao.annotation", "version": 1, "width": cam.width, "height": cam.height,
        "id": "d", "scene": "kitchen_006", "face": face, "handle": handle});
    std::fs::write(&ann, a.to_string()).unwrap();
    let with_view = r("inspect-annotation");
    run_ok(
        &[
            "inspect",
            "--scene",
            scene,
            "--object",
            drawer,
            "--view",
            s(&index),
            "--annotation",
            s(&ann),
            "-o",
            s(&with_view),
        ],
        dir,
    );
    m.insert("inspect --view --annotation (a 2D annotation lifted)", with_view);
    // An imported real kitchen: its environment drawn link by link beside the scene mesh.
    let fixture = crate::common::root().join("tests/fixtures/iai_cabinets");
    let iai = dir.join("iai");
    let urdf = fixture.join("iai_apartment/urdf/cabinets.urdf");
    run_ok(&["import-urdf", s(&urdf), "--package-path", s(&fixture), "--out", s(&iai)], dir);
    let (iai_scene, iai_drawer) = (
        iai.join("iai_cabinets/scene.obj"),
        iai.join("iai_cabinets/objects/iai_cabinets_01_cabinet1_drawer_middle_joint.json"),
    );
    run_ok(&["inspect", "--scene", s(&iai_scene), "--object", s(&iai_drawer), "-o", s(&r("inspect-imported"))], dir);
    m.insert("inspect of an imported environment (its URDF tree)", r("inspect-imported"));
    run_ok(&["search", "--scene", scene, "--object", door, "--scorer", "random:1", "-o", s(&r("search"))], dir);
    m.insert("search", r("search"));
    let labels = dir.join("labels");
    run_ok(&["label", "--dataset", d, "--split", "test", "--out", s(&labels)], dir);
    let failures = dir.join("failures");
    run_ok(&["failures", "--dataset", d, "--split", "test", "--out", s(&failures)], dir);
    m.insert("failures (one object's)", first_recording(&failures, "failures writes a recording per object"));
    run_ok(&["overview", "--dataset", d, "--labels", s(&labels), "-o", s(&r("overview"))], dir);
    m.insert("overview", r("overview"));
    let eval = dir.join("eval");
    run_ok(
        &["eval", "--dataset", d, "--split", "test", "--labels", s(&labels), "--scorer", "random", "--out", s(&eval)],
        dir,
    );
    m.insert("eval (curves)", first_recording(&eval, "eval writes its curves as a recording"));
    m
}

/// The first `.rrd` file in `dir` (`why`: what should have written one).
fn first_recording(dir: &Path, why: &str) -> PathBuf {
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir).unwrap().flatten().map(|e| e.path()).collect();
    files.sort();
    files.into_iter().find(|p| p.extension().is_some_and(|x| x == "rrd")).expect(why)
}

/// `viewer_check.py` in `venv` on `recs`: one JSON report per recording.
fn check(venv: &Path, icd: &Path, out: &Path, recs: &[&PathBuf]) -> Vec<serde_json::Value> {
    let script = crate::common::root().join("tests/oracles/viewer_check.py");
    let path = format!("{}:{}", venv.join("bin").display(), std::env::var("PATH").unwrap_or_default());
    let runtime = out.join("xdg");
    std::fs::create_dir_all(&runtime).unwrap();
    let o = Command::new(venv.join("bin/python"))
        .arg(&script)
        .arg(out)
        .args(recs)
        .env("PATH", path)
        .env("VK_ICD_FILENAMES", icd)
        .env("XDG_RUNTIME_DIR", &runtime)
        .env("RUST_LOG", "warn")
        .output()
        .unwrap();
    let reports: Vec<serde_json::Value> =
        String::from_utf8_lossy(&o.stdout).lines().filter_map(|l| serde_json::from_str(l).ok()).collect();
    assert!(
        o.status.success() && reports.len() == recs.len(),
        "viewer_check.py in {}: exit {:?}, {} of {} reports:\n{}",
        venv.display(),
        o.status.code(),
        reports.len(),
        recs.len(),
        String::from_utf8_lossy(&o.stderr)
    );
    reports
}

#[test]
fn every_recording_kind_opens_in_every_current_viewer() {
    let icd = software_vulkan();
    let mut versions: Vec<String> = PINNED.iter().map(|v| v.to_string()).collect();
    let newest = newest_viewer();
    if !versions.contains(&newest) {
        versions.push(newest);
    }
    let dir = tempfile::tempdir().unwrap();
    let recs = recordings(dir.path());
    // The check itself must see a file a viewer cannot show: a truncated recording, last.
    let truncated = dir.path().join("truncated.rrd");
    let demo = std::fs::read(&recs["demo"]).unwrap();
    std::fs::write(&truncated, &demo[..200]).unwrap();
    let files: Vec<&PathBuf> = recs.values().chain([&truncated]).collect();
    let mut cells: BTreeMap<(&str, &str), String> = BTreeMap::new();
    let mut failed = Vec::new();
    for v in &versions {
        let out = dir.path().join(format!("shots-{v}"));
        let reports = check(&viewer(v), &icd, &out, &files);
        let (last, reports) = reports.split_last().unwrap();
        assert!(
            !last["problems"].as_array().unwrap().is_empty(),
            "viewer {v}: the check found nothing wrong with a truncated recording: {last}"
        );
        for (rep, kind) in reports.iter().zip(recs.keys()) {
            let problems: Vec<&str> = rep["problems"].as_array().unwrap().iter().filter_map(|p| p.as_str()).collect();
            let cell = if problems.is_empty() {
                "✓".to_string()
            } else {
                failed.push(format!("{kind} in {v}: {}", problems.join("; ")));
                format!("✗ {}", problems.join("; "))
            };
            cells.insert((kind, v.as_str()), cell);
        }
    }
    let mut table = format!("| recording | {} |\n|---|{}\n", versions.join(" | "), "---|".repeat(versions.len()));
    for kind in recs.keys() {
        let row: Vec<&str> = versions.iter().map(|v| cells[&(*kind, v.as_str())].as_str()).collect();
        table += &format!("| {kind} | {} |\n", row.join(" | "));
    }
    let matrix = Path::new(env!("CARGO_TARGET_TMPDIR")).join("viewer-matrix.md");
    std::fs::write(&matrix, &table).unwrap();
    println!("{table}");
    assert!(failed.is_empty(), "recordings a viewer does not show as it should:\n{}", failed.join("\n"));
    // The book's table names the same kinds.
    let book = std::fs::read_to_string(crate::common::root().join("docs/recordings.md")).unwrap();
    for kind in recs.keys() {
        assert!(book.contains(&format!("| {kind} |")), "docs/recordings.md's viewer table lacks '{kind}'");
    }
}
