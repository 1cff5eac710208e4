//! The `mpao robot` commands as a user runs them: outputs, JSON shapes and exit codes.

use std::process::Output;

use crate::common;
use common::mpao;

fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

#[test]
fn info_works_without_arguments() {
    let o = mpao(&["robot", "info"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let s = stdout(&o);
    assert!(s.contains("panda_joint7") && s.contains("capsule") && s.contains("excluded"), "{s}");
    let o = mpao(&["robot", "info", "--json"]);
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["dof"], 7);
    assert_eq!(v["joints"][3]["name"], "panda_joint4");
    assert_eq!(v["joints"][3]["upper"], -0.0698);
    assert_eq!(v["tip"], "panda_hand_tcp");
    assert!(v["collision_shapes"].as_array().unwrap().len() >= 17);
}

#[test]
fn fk_many_configurations_as_json() {
    let dir = tempfile::tempdir().unwrap();
    let f = dir.path().join("qs.txt");
    std::fs::write(&f, "# ready\n0,-0.7853981633974483,0,-2.356194490192345,0,1.5707963267948966,0.7853981633974483\n\n0.1,0.2,0.3,-1.5,0.5,1.0,0.2\n").unwrap();
    let o = mpao(&["robot", "fk", "--q-file", f.to_str().unwrap(), "--json"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let lines: Vec<serde_json::Value> = stdout(&o).lines().map(|l| serde_json::from_str(l).unwrap()).collect();
    assert_eq!(lines.len(), 2);
    let ready = &lines[0];
    assert_eq!(ready["frame"], "panda_hand_tcp");
    let t = ready["translation"].as_array().unwrap();
    assert!((t[0].as_f64().unwrap() - 0.3069).abs() < 1e-3 && (t[2].as_f64().unwrap() - 0.9869).abs() < 1e-3);
    let m = ready["matrix"].as_array().unwrap();
    assert_eq!(m.len(), 4);
    assert_eq!(m[0][3], t[0], "row-major: translation in the last column");
    assert_eq!(m[3], serde_json::json!([0.0, 0.0, 0.0, 1.0]));
    let q = ready["quaternion_xyzw"].as_array().unwrap();
    assert!((q[0].as_f64().unwrap().abs() - 1.0).abs() < 1e-9, "pointing down: {q:?}");

    let o = mpao(&["robot", "fk", "--q", "0,0,0,-1,0,1,0", "--frame", "panda_link4"]);
    assert!(o.status.success() && stdout(&o).starts_with("panda_link4:"), "{}", stdout(&o));
}

#[test]
fn ik_round_trip_and_failure_exit_code() {
    let o = mpao(&["robot", "ik", "--target", "0.4,0.1,0.8,1,0,0,0", "--json"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["converged"], true);
    assert!(v["position_error"].as_f64().unwrap() < 1e-4);
    let q: Vec<String> = v["q"].as_array().unwrap().iter().map(|x| x.to_string()).collect();
    let o = mpao(&["robot", "fk", "--q", &q.join(","), "--json"]);
    let f: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let t = f["translation"].as_array().unwrap();
    assert!((t[0].as_f64().unwrap() - 0.4).abs() < 1e-4 && (t[2].as_f64().unwrap() - 0.8).abs() < 1e-4);

    // Out of reach: a clear failure, exit code 3.
    let o = mpao(&["robot", "ik", "--target", "3,0,0.5,0,0,0,1", "--restarts", "3"]);
    assert_eq!(o.status.code(), Some(3));
    assert!(stdout(&o).contains("no solution"), "{}", stdout(&o));
}

#[test]
fn bad_input_gives_a_message_and_exit_code_1() {
    // Values that do not fit the robot: 1.
    let o = mpao(&["robot", "fk", "--q", "1,2,3"]);
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("3 values given, the chain has 7 joints"), "{}", stderr(&o));
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("broken.urdf");
    std::fs::write(&bad, "<robot name='x'><link name='a'/><joint name='j' type='revolute'><parent link='a'/>").unwrap();
    let o = mpao(&["robot", "info", "--urdf", bad.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1));
    let e = stderr(&o);
    assert!(e.contains("broken.urdf") && e.contains("malformed XML") && !e.contains("panicked"), "{e}");
    let o = mpao(&["robot", "fk", "--q", "0,0,0,-1,0,1,0", "--frame", "nope"]);
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("'nope'"));
}

/// Every mistake on the command line itself exits 2 with one line naming the flag, whether
/// clap or the command's own checks find it.
#[test]
fn command_line_mistakes_exit_2() {
    let obj = common::root().join("assets/dataset/kitchen_000/objects/kitchen_000_04_drawer.json");
    let obj = common::s(&obj);
    let scene = common::root().join("assets/dataset/kitchen_000/scene.obj");
    let scene = common::s(&scene);
    let decode = |extra: &[&str]| {
        let mut a = vec!["plan", "--scene", scene, "--object", obj, "--out", "/nonexistent/p.json"];
        if !extra.contains(&"--candidate") {
            a.extend(["--candidate", "0"]);
        }
        a.extend_from_slice(extra);
        mpao(&a)
    };
    let cases: Vec<(Output, &str)> = vec![
        (mpao(&["robot", "fk", "--q", "0,0,0,-1,0,1,nan"]), "not a finite number"),
        (mpao(&["robot", "ik", "--target", "0.4,0,0.8,0,0,0,0"]), "quaternion"),
        (mpao(&["robot", "ik", "--target", "0.4,0,0.8"]), "7 values"),
        (mpao(&["robot", "info", "--base-height", "0.01"]), "column height"),
        (decode(&["--obstacles", "bogus"]), "--obstacles"),
        (decode(&["--decoder", "bogus"]), "--decoder"),
        (decode(&["--lid-grid-offset", "nan"]), "--lid-grid-offset"),
        (decode(&["--grid-spacing", "0"]), "--grid-spacing"),
        (decode(&["--heights", "0.25,x"]), "--heights"),
        (decode(&["--heights", "0.01"]), "--heights 0.01"),
        (decode(&["--goal-tol-m=-1"]), "--goal-tol-m"),
        (decode(&["--candidate", "7040"]), "--candidate 7040"),
        (decode(&["--best"]), "--best"),
        (mpao(&["search", "--scene", scene, "--object", obj, "--scorer", "bogus"]), "unknown scorer"),
        (mpao(&["search", "--scene", scene, "--object", obj, "--scorer", "random", "--max-tries", "0"]), "--max-tries"),
        (mpao(&["label", "--dataset", "/x", "--split", "tset", "--out", "/y"]), "--split"),
        (mpao(&["label", "--dataset", "/x", "--shard", "3/2", "--out", "/y"]), "--shard"),
        (mpao(&["inspect", "--scene", scene, "--object", obj]), "-o FILE"),
        (mpao(&["inspect", "--scene", scene, "--object", obj, "-o", "/tmp/x.rrd", "--tiles", "9,0"]), "--tiles"),
        (
            mpao(&[
                "eval",
                "--dataset",
                "/x",
                "--labels",
                "/y",
                "--out",
                "/z",
                "--scorer",
                "random",
                "--scorer",
                "random:2",
            ]),
            "each scorer",
        ),
        (mpao(&["arm-configs", "--dataset", "/x", "--keep", "30", "--out", "/y"]), "--keep"),
        (mpao(&["lift-eval", "--dataset", "/x", "--noise=-1"]), "--noise"),
        // Flags a command would ignore: decode flags without --decode, IK attempts without ik-init.
        (mpao(&["lift-eval", "--dataset", "/x", "--substeps", "2"]), "with --decode only"),
        (mpao(&["lift-eval", "--dataset", "/x", "--decoder", "paper"]), "with --decode only"),
        (
            mpao(&["compare", "--dataset", "/x", "--reference", "/y", "--labels", "/z", "--ik-attempts", "5"]),
            "--ik-attempts",
        ),
        (mpao(&["label", "--scene", scene, "--object", obj, "--out", "/tmp/y.txt"]), ".labels.json"),
        (mpao(&["generate", "--out", "/x", "--scenes", "0"]), "--scenes"),
    ];
    for (k, (o, want)) in cases.iter().enumerate() {
        let e = stderr(o);
        assert_eq!(o.status.code(), Some(2), "case {k}: {e}");
        assert!(e.contains(want) && !e.contains("panicked"), "case {k}: wanted '{want}' in: {e}");
    }
}

#[test]
fn urdf_command_writes_the_shipped_file_and_heights_differ() {
    let o = mpao(&["robot", "urdf"]);
    let shipped = std::fs::read_to_string(common::root().join("assets/robots/panda/panda.urdf")).unwrap();
    assert_eq!(stdout(&o), shipped);
    let hi = mpao(&["robot", "fk", "--q", "0,0,0,-1,0,1,0", "--base-height", "1.5", "--json"]);
    let lo = mpao(&["robot", "fk", "--q", "0,0,0,-1,0,1,0", "--base-height", "0.25", "--json"]);
    let z = |o: &Output| {
        serde_json::from_slice::<serde_json::Value>(&o.stdout).unwrap()["translation"][2].as_f64().unwrap()
    };
    assert!((z(&hi) - z(&lo) - 1.25).abs() < 1e-12);
    // A URDF robot's root raised onto a pedestal: the same chain, 0.3 m higher.
    let urdf = common::root().join("assets/robots/panda/panda.urdf");
    let urdf = common::s(&urdf);
    let flat = mpao(&["robot", "fk", "--urdf", urdf, "--q", "0,0,0,-1,0,1,0", "--json"]);
    let raised = mpao(&["robot", "fk", "--urdf", urdf, "--base-height", "0.3", "--q", "0,0,0,-1,0,1,0", "--json"]);
    assert!(raised.status.success(), "{}", stderr(&raised));
    assert!((z(&raised) - z(&flat) - 0.3).abs() < 1e-12);
    let o = mpao(&["robot", "fk", "--urdf", urdf, "--base-height=-1", "--q", "0,0,0,-1,0,1,0"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("mount height"), "{}", stderr(&o));
}

#[test]
fn demo_writes_its_recording() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("demo.rrd");
    let o = mpao(&["demo", "-o", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let s = stdout(&o);
    // A successful plan of every articulation type (the embedded dataset has one of each).
    for family in ["prismatic", "vertical_hinge", "down_hinge", "up_hinge"] {
        let line = s.lines().find(|l| l.starts_with(family)).unwrap_or_else(|| panic!("no {family} in {s}"));
        assert!(line.split_whitespace().any(|w| w == "success"), "{line}");
    }
    assert!(s.contains("recording ->") && s.contains("rerun "), "{s}");
    assert!(std::fs::metadata(&out).unwrap().len() > 100_000);
}

/// A labels folder with nothing for the split: one line naming the folder, exit 1 (not an
/// empty table).
#[test]
fn a_labels_folder_without_the_splits_labels_is_named() {
    let dir = tempfile::tempdir().unwrap();
    let ds = common::root().join("assets/dataset");
    let ds = common::s(&ds);
    let none = dir.path().join("no-labels");
    let out = dir.path().join("out");
    let (none, out) = (none.to_str().unwrap(), out.to_str().unwrap());
    let runs = [
        mpao(&["eval", "--dataset", ds, "--split", "val", "--labels", none, "--scorer", "random", "--out", out]),
        mpao(&["export-training", "--dataset", ds, "--split", "val", "--labels", none, "--out", out]),
        mpao(&["compare", "--dataset", ds, "--split", "val", "--reference", none, "--labels", none]),
        mpao(&["prior", "--dataset", ds, "--split", "val", "--labels", none, "--out", out]),
    ];
    for o in &runs {
        let e = stderr(o);
        assert_eq!(o.status.code(), Some(1), "{e}");
        assert_eq!(e.lines().count(), 1, "{e}");
        assert!(e.contains(none) && e.contains("has no labels of this split's 45 objects"), "{e}");
    }
}

/// A negative number where a count is expected is an invalid value, named as one (exit 2),
/// not an unknown argument `-2`.
#[test]
fn negative_counts_are_invalid_values() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("x");
    let ds = common::embedded();
    for args in [
        vec!["label", "--dataset", common::s(&ds), "--threads", "-2", "--out", common::s(&out)],
        vec!["generate", "--scenes", "-3", "--out", common::s(&out)],
    ] {
        let o = common::mpao(&args);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{err}");
        assert!(err.contains("invalid value '-"), "{}: {err}", args.join(" "));
    }
    assert!(!out.exists());
}

/// `failures` and `eval` write their recordings as files and their reports on stdout: they
/// offer a viewer to stream to, not `--stdout` (their help listed it and then refused it).
#[test]
fn file_writing_commands_offer_no_stdout_sink() {
    for cmd in ["failures", "eval"] {
        let help = stdout(&mpao(&[cmd, "--help"]));
        assert!(help.contains("--connect") && help.contains("--spawn"), "{cmd}: {help}");
        assert!(!help.contains("--stdout"), "{cmd} --help lists --stdout");
    }
    let dir = tempfile::tempdir().unwrap();
    let ds = common::embedded();
    let out = dir.path().join("f");
    let o = mpao(&["failures", "--dataset", common::s(&ds), "--out", common::s(&out), "--connect", "--spawn"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("give one of --connect [URL], --spawn"), "{}", stderr(&o));
}

/// The scorers each command's help lists are the ones it takes: every name the parser takes in
/// `search`, the ones that rank Θ in `inspect`, and the refusal of another names those.
#[test]
fn scorer_lists_agree_with_the_parser() {
    let names = |list: &str| list.split(", ").map(str::to_string).collect::<Vec<_>>();
    let help = |cmd: &str| {
        let o = mpao(&[cmd, "--help"]);
        stdout(&o).split_whitespace().collect::<Vec<_>>().join(" ")
    };
    let (search, inspect) = (help("search"), help("inspect"));
    for n in names(mpao::io::scorer::SCORER_NAMES) {
        assert!(search.contains(&n), "search --help lacks {n}");
    }
    for n in names(mpao::io::scorer::GRID_SCORER_NAMES) {
        assert!(inspect.contains(&n), "inspect --help lacks {n}");
    }
    assert!(!inspect.contains("ik-init[:SEED]") && !inspect.contains("imitation[:MODEL"));
    let d = common::root().join("assets/dataset/kitchen_000");
    let d = common::s(&d);
    let (scene, obj) = (format!("{d}/scene.obj"), format!("{d}/objects/kitchen_000_02_drawer.json"));
    let o = mpao(&["inspect", "--scene", &scene, "--object", &obj, "--scorer", "ik-init", "-o", "/tmp/never.rrd"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains(mpao::io::scorer::GRID_SCORER_NAMES), "{}", stderr(&o));
}

/// One name for the recording: every command that writes one takes `-o` and `--recording`
/// (search's `--out` is its plan), as its help says.
#[test]
fn the_recording_is_minus_o_and_recording_everywhere() {
    for cmd in ["inspect", "demo", "overview", "search"] {
        let help = stdout(&mpao(&[cmd, "--help"]));
        // The -o entry: its line and its description (where clap lists the aliases).
        let lines: Vec<&str> = help.lines().collect();
        let at =
            lines.iter().position(|l| l.trim_start().starts_with("-o, ")).unwrap_or_else(|| panic!("{cmd}: no -o"));
        let next_flag = |l: &&&str| l.trim_start().starts_with('-') && l.trim_start().len() < l.len() - 1;
        let rest = lines[at + 1..].iter().take_while(|l| !next_flag(l)).take(8);
        let entry: Vec<&str> = std::iter::once(lines[at]).chain(rest.copied()).collect();
        let names_it =
            entry[0].contains("--recording") || entry.iter().any(|l| l.contains("alias") && l.contains("--recording"));
        assert!(names_it, "{cmd}: {entry:?}");
    }
    let dir = tempfile::tempdir().unwrap();
    let rec = dir.path().join("a.rrd");
    let d = common::root().join("assets/dataset/kitchen_000");
    let (scene, obj) = (d.join("scene.obj"), d.join("objects/kitchen_000_02_drawer.json"));
    let o =
        mpao(&["inspect", "--scene", common::s(&scene), "--object", common::s(&obj), "--recording", common::s(&rec)]);
    assert!(o.status.success() && rec.is_file(), "{}", stderr(&o));
}

/// A file given as an object that is not JSON at all is named as not being one.
#[test]
fn a_file_that_is_not_an_object_says_so() {
    let d = common::root().join("assets/dataset/kitchen_000");
    let scene = d.join("scene.obj");
    let o = mpao(&["check", "--scene", common::s(&scene), "--object", common::s(&scene)]);
    assert_eq!(o.status.code(), Some(1));
    let e = stderr(&o);
    assert!(e.contains("scene.obj") && e.contains("not an mpao.object file (not JSON)"), "{e}");
}
