//! The typed `mpao.*` formats (`mpao::io::format`): their JSON Schemas are the committed files
//! in docs/schemas/, every field is in docs/formats.md, every format the docs name is typed,
//! and real outputs of the commands validate against the schemas with the reference validator
//! (Python's `jsonschema`) and read back as their types to the same JSON.

use crate::common::{mpao, root, s};
use mpao::io::format::{self, Format};
use serde_json::Value;
use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::process::Command;

/// Formats the docs name that are not JSON documents of a type here: the Parquet labels' header
/// (its JSON twin is typed as `mpao.labels`), the Python baseline's output and the model card.
const NOT_TYPED: &[&str] = &["mpao.constrained", "mpao.model_card"];

fn schema_file(name: &str, version: u32) -> PathBuf {
    root().join(format!("docs/schemas/{name}.v{version}.json"))
}

/// The `##` sections of docs/formats.md that name `format` in backticks.
fn sections_naming<'a>(docs: &'a str, format: &str) -> Vec<&'a str> {
    let tag = format!("`{format}`");
    docs.split("\n## ").filter(|s| s.contains(&tag) || s.contains(&format!("\"{format}\""))).collect()
}

/// Every property name in a schema (top level, nested objects, `$defs`).
fn property_names(v: &Value, out: &mut BTreeSet<String>) {
    match v {
        Value::Object(m) => {
            if let Some(Value::Object(p)) = m.get("properties") {
                out.extend(p.keys().cloned());
            }
            m.values().for_each(|x| property_names(x, out));
        }
        Value::Array(a) => a.iter().for_each(|x| property_names(x, out)),
        _ => {}
    }
}

#[test]
fn schemas_are_committed_and_documented() {
    let docs = std::fs::read_to_string(root().join("docs/formats.md")).unwrap();
    let bless = std::env::var_os("MPAO_BLESS").is_some();
    let mut problems = Vec::new();
    for f in format::schemas() {
        let text = serde_json::to_string_pretty(&f.schema).unwrap() + "\n";
        let file = schema_file(f.name, f.version);
        if bless {
            std::fs::create_dir_all(file.parent().unwrap()).unwrap();
            std::fs::write(&file, &text).unwrap();
        } else if std::fs::read_to_string(&file).ok().as_deref() != Some(text.as_str()) {
            problems.push(format!("{} differs from the type (MPAO_BLESS=1 writes it)", file.display()));
        }
        let sections = sections_naming(&docs, f.name);
        if sections.is_empty() {
            problems.push(format!("{}: no section of docs/formats.md names it", f.name));
        }
        // The format's own fields in its sections; those of the types formats share (`$defs`:
        // an outcome, a failure, a contact) anywhere in the file.
        let (mut own, mut shared) = (BTreeSet::new(), BTreeSet::new());
        let mut top = f.schema.clone();
        let defs = top.as_object_mut().unwrap().remove("$defs").unwrap_or_default();
        property_names(&top, &mut own);
        property_names(&defs, &mut shared);
        // As `key`, "key" (in a JSON example) or `parent.key`.
        let named = |text: &str, k: &str| {
            text.contains(&format!("`{k}`")) || text.contains(&format!("\"{k}\"")) || text.contains(&format!(".{k}`"))
        };
        // The header, `format` and `version`, is documented once for all.
        let missing: Vec<_> = own
            .iter()
            .filter(|k| !matches!(k.as_str(), "format" | "version"))
            .filter(|k| !sections.iter().any(|s| named(s, k)))
            .chain(shared.iter().filter(|k| !named(&docs, k)))
            .collect();
        if !missing.is_empty() {
            problems.push(format!("{}: fields not in its docs/formats.md sections: {missing:?}", f.name));
        }
    }
    assert!(problems.is_empty(), "{}", problems.join("\n"));
}

#[test]
fn every_documented_format_is_typed() {
    let docs = std::fs::read_to_string(root().join("docs/formats.md")).unwrap();
    let re = regex::Regex::new(r"`(mpao\.[a-z_]+)`").unwrap();
    let named: BTreeSet<&str> = re.captures_iter(&docs).map(|c| c.get(1).unwrap().as_str()).collect();
    let typed: BTreeSet<&str> = format::schemas().iter().map(|f| f.name).collect();
    let untyped: Vec<_> = named.iter().filter(|n| !typed.contains(**n) && !NOT_TYPED.contains(n)).collect();
    assert!(untyped.is_empty(), "formats in docs/formats.md without a type in io::format::schemas: {untyped:?}");
    // No stale schema files either.
    let files: BTreeSet<String> = std::fs::read_dir(root().join("docs/schemas"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    let expected: BTreeSet<String> = format::schemas()
        .iter()
        .map(|f| schema_file(f.name, f.version).file_name().unwrap().to_string_lossy().into_owned())
        .collect();
    assert_eq!(files, expected, "docs/schemas/ holds exactly one schema per typed format");
}

/// A venv with the reference JSON Schema validator.
fn validator() -> PathBuf {
    let ok = |v: &Path| {
        Command::new(v.join("bin/python")).args(["-c", "import jsonschema"]).output().is_ok_and(|o| o.status.success())
    };
    crate::common::venv("jsonschema-venv", &["jsonschema==4.23.0"], ok).join("bin/python")
}

/// Validates each document against its committed schema with `jsonschema`; returns its errors.
fn validate(docs: &[(&str, PathBuf)]) -> String {
    let script = r#"
import json, sys, jsonschema
bad = []
for schema, doc in zip(sys.argv[1::2], sys.argv[2::2]):
    s = json.load(open(schema))
    jsonschema.Draft202012Validator.check_schema(s)
    for e in jsonschema.Draft202012Validator(s).iter_errors(json.load(open(doc))):
        bad.append(f"{doc}: {list(e.absolute_path)}: {e.message}")
print("\n".join(bad))
"#;
    let mut c = Command::new(validator());
    c.args(["-c", script]);
    let current = format::schemas();
    for (name, doc) in docs {
        // The current version's schema, which names every version it reads.
        let version = current.iter().find(|f| f.name == *name).map(|f| f.version).expect("a typed format");
        c.arg(schema_file(name, version)).arg(doc);
    }
    let o = c.output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    String::from_utf8_lossy(&o.stdout).trim().to_string()
}

/// Runs mpao with `args`, which must succeed.
fn ok(args: &[&str]) {
    let o = mpao(args);
    assert!(o.status.success(), "{args:?}: {}", String::from_utf8_lossy(&o.stderr));
}

/// The document at `path` reads as `T` and writes back as the same JSON.
fn round_trip<T: Format>(path: &Path) -> T {
    let v: Value = serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    let t: T = format::read(path).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(format::to_value(&t).unwrap(), v, "{} does not write back as read", path.display());
    t
}

#[test]
fn outputs_validate_and_round_trip() {
    use mpao::io::trajectory::{PlanFile, TrajectoryCheckFile};
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let data = crate::common::embedded().join("kitchen_000");
    let (scene, obj) = (data.join("scene.obj"), data.join("objects/kitchen_000_02_drawer.json"));
    let plan = d.join("plan.json");
    ok(&["plan", "--scene", s(&scene), "--object", s(&obj), "--candidate", "1234", "--out", s(&plan)]);
    let search = d.join("search.json");
    ok(&["search", "--scene", s(&scene), "--object", s(&obj), "--scorer", "random:3", "--out", s(&search)]);
    // Feasible (0) or not (3): a report either way.
    let check = d.join("check.json");
    let a = ["check-trajectory", "--scene", s(&scene), "--object", s(&obj), "--trajectory", s(&search)];
    let o = mpao(&[&a[..], &["--out", s(&check)]].concat());
    assert!(o.status.code().is_some_and(|c| c == 0 || c == 3), "{}", String::from_utf8_lossy(&o.stderr));

    let p: PlanFile = round_trip(&plan);
    assert_eq!((p.candidate.map(|c| c.index), p.search.is_none()), (Some(1234), true));
    let p: PlanFile = round_trip(&search);
    assert!(p.search.as_ref().is_some_and(|s| s.scorer.starts_with("random") && s.try_ >= 1));
    let c: TrajectoryCheckFile = round_trip(&check);
    assert_eq!(c.configurations, p.target_q.len());

    let errors = validate(&[
        (PlanFile::NAME, plan.clone()),
        (PlanFile::NAME, search.clone()),
        (TrajectoryCheckFile::NAME, check.clone()),
    ]);
    assert!(errors.is_empty(), "{errors}");
    // The validator is not vacuous: a plan without its outcome, or with a string for a number, fails.
    let mut v: Value = serde_json::from_str(&std::fs::read_to_string(&plan).unwrap()).unwrap();
    v.as_object_mut().unwrap().remove("outcome");
    v["column_height"] = "high".into();
    let bad = d.join("bad_plan.json");
    std::fs::write(&bad, v.to_string()).unwrap();
    let errors = validate(&[(PlanFile::NAME, bad.clone())]);
    assert!(errors.contains("'outcome' is a required property") && errors.contains("column_height"), "{errors}");
    // And the type says the same, naming the file.
    let e = format::read::<PlanFile>(&bad).unwrap_err().to_string();
    assert!(e.contains("bad_plan.json"), "{e}");
}

#[test]
fn headers_are_checked() {
    use mpao::io::trajectory::TrajectoryFile;
    let dir = tempfile::tempdir().unwrap();
    let f = dir.path().join("t.json");
    let body = r#""base_pose": [[1,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,0,1]], "column_height": 0.5, "q": [[0.0]]"#;
    for (head, msg) in [
        (r#""format": "mpao.plan", "version": 1"#, "expected \"mpao.trajectory\", got \"mpao.plan\""),
        (r#""version": 1"#, "got none"),
        (r#""format": "mpao.trajectory""#, "version: missing"),
        (r#""format": "mpao.trajectory", "version": 7"#, "version 7 is not supported (this mpao reads 1)"),
        (r#""format": "mpao.trajectory", "version": 1, "extra": 1"#, "unknown field `extra`"),
    ] {
        std::fs::write(&f, format!("{{{head}, {body}}}")).unwrap();
        let e = format::read::<TrajectoryFile>(&f).unwrap_err().to_string();
        assert!(e.contains(msg) && e.contains("t.json"), "{head}: {e}");
    }
    std::fs::write(&f, format!(r#"{{"format": "mpao.trajectory", "version": 1, {body}}}"#)).unwrap();
    let t = format::read::<TrajectoryFile>(&f).unwrap();
    assert_eq!((t.q.len(), t.object), (1, None));
}

/// The batch commands' reports on the embedded test split (4 objects), an imported
/// PartNet-Mobility-like fixture and the embedded files: each validates against its schema and
/// reads back as its type to the same JSON.
/// The loaders of the formats that carry their own header fields (objects, datasets, labels,
/// priors, arm configurations, annotations) check the header before the fields: another
/// format's file is named as such, not as a missing field.
#[test]
fn self_headed_loaders_check_the_header_first() {
    let dir = tempfile::tempdir().unwrap();
    let other = r#"{"format": "mpao.eval", "version": 1, "objects": []}"#;
    let f = |name: &str| {
        let p = dir.path().join(name);
        std::fs::write(&p, other).unwrap();
        p
    };
    let (o, d, l, p, a, n) =
        (f("o.json"), f("dataset.json"), f("l.labels.json"), f("p.json"), f("a.json"), f("n.json"));
    let errors = [
        ("mpao.object", mpao::io::object::load_object(&o).map(|_| ()).unwrap_err(), "o.json"),
        ("mpao.dataset", mpao::io::dataset::load_manifest(&d).map(|_| ()).unwrap_err(), "dataset.json"),
        ("mpao.labels", mpao::io::labels::read_labels(&l).map(|_| ()).unwrap_err(), "l.labels.json"),
        ("mpao.prior", mpao::io::prior::read_prior(&p).map(|_| ()).unwrap_err(), "p.json"),
        ("mpao.arm_configs", mpao::io::arm_configs::load_arm_configs(Some(&a), 7).map(|_| ()).unwrap_err(), "a.json"),
    ];
    for (name, e, file) in errors {
        let e = e.to_string();
        assert!(e.contains(&format!("expected \"{name}\", got \"mpao.eval\"")) && e.contains(file), "{name}: {e}");
    }
    // An annotation names its polygons first (they are checked before the fields), then the header.
    std::fs::write(
        &n,
        r#"{"format": "mpao.eval", "version": 1, "face": [[0,0],[1,0],[1,1],[0,1]], "handle": [[0,0],[1,1]]}"#,
    )
    .unwrap();
    let e = mpao::io::annotation::load_annotation(&n).unwrap_err().to_string();
    assert!(e.contains("expected \"mpao.annotation\", got \"mpao.eval\"") && e.contains("n.json"), "{e}");
    // A version this mpao does not read, in an object file.
    std::fs::write(&o, r#"{"format": "mpao.object", "version": 9}"#).unwrap();
    let e = mpao::io::object::load_object(&o).unwrap_err().to_string();
    assert!(e.contains("version 9 is not supported (this mpao reads 1 and 2)"), "{e}");
}

#[test]
fn batch_reports_validate_and_round_trip() {
    use mpao::io::reports::*;
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let data = crate::common::embedded();
    let ds = s(&data);
    let labels = d.join("labels");
    ok(&["label", "--dataset", ds, "--split", "test", "--format", "json", "--out", s(&labels)]);
    ok(&["merge", s(&labels), "--dataset", ds, "--split", "test", "--format", "json"]);
    let ev = d.join("eval");
    ok(&["eval", "--dataset", ds, "--split", "test", "--labels", s(&labels), "--scorer", "random", "--out", s(&ev)]);
    let cmp = d.join("compare.json");
    let a = ["compare", "--dataset", ds, "--split", "test", "--reference", s(&labels), "--labels", s(&labels)];
    ok(&[&a[..], &["--out", s(&cmp)]].concat());
    let prior = d.join("prior.json");
    ok(&["prior", "--dataset", ds, "--split", "test", "--labels", s(&labels), "--out", s(&prior)]);
    let (scene, obj) =
        (data.join("kitchen_000/scene.obj"), data.join("kitchen_000/objects/kitchen_000_02_drawer.json"));
    let scores = d.join("scores.json");
    ok(&["score", "--scene", s(&scene), "--object", s(&obj), "--scorer", "random:3", "--out", s(&scores)]);
    let views = d.join("views");
    ok(&["render", "--scene", s(&scene), "--object", s(&obj), "--size", "48", "--views", "1", "--out", s(&views)]);
    let imported = d.join("imported");
    let fixture = root().join("tests/fixtures/partnet_like/9001");
    ok(&["import-urdf", s(&fixture), "--out", s(&imported)]);
    let label_file = crate::common::label_files(&labels).into_iter().next().unwrap();
    let environment = mpao::io::files_below(&imported).into_iter().find(|p| p.ends_with("environment.json")).unwrap();

    let docs: Vec<(&str, PathBuf)> = vec![
        (mpao::labels::FORMAT, labels.join(label_file)),
        (LabelsIndex::NAME, labels.join("index.json")),
        (EvalFile::NAME, ev.join("eval.json")),
        (EvalCurves::NAME, ev.join("curves.json")),
        (CompareFile::NAME, cmp.clone()),
        (mpao::search::prior::FORMAT, prior.clone()),
        (mpao::io::scorer::ScoresFile::NAME, scores.clone()),
        (mpao::io::annotation::VIEWS_FORMAT, views.join("kitchen_000_02_drawer.views.json")),
        (ImportReport::NAME, imported.join("import.json")),
        (mpao::io::environment::EnvironmentFile::NAME, environment.clone()),
        (mpao::io::dataset::FORMAT, imported.join("dataset.json")),
        (mpao::io::dataset::FORMAT, data.join("dataset.json")),
        (mpao::io::object::FORMAT, obj.clone()),
        (mpao::candidates::ARM_CONFIGS_FORMAT, root().join("assets/arm_configs.json")),
    ];
    let errors = validate(&docs);
    assert!(errors.is_empty(), "{errors}");

    let index: LabelsIndex = round_trip(&labels.join("index.json"));
    assert_eq!((index.objects.len(), index.missing.len()), (4, 0));
    let e: EvalFile = round_trip(&ev.join("eval.json"));
    assert_eq!(e.objects[0].results.len(), 4);
    let curves: EvalCurves = round_trip(&ev.join("curves.json"));
    assert!(curves.series.iter().all(|c| c.solved_fraction.len() == curves.k_max));
    let c: CompareFile = round_trip(&cmp);
    assert!(c.objects.iter().all(|o| o.diff.false_feasible == 0 && o.diff.false_infeasible == 0));
    let sc: mpao::io::scorer::ScoresFile = round_trip(&scores);
    assert_eq!(sc.values().len(), 7040);
    let r: ImportReport = round_trip(&imported.join("import.json"));
    assert!(!r.imported.is_empty() && r.source == "partnet_mobility");
    let env: mpao::io::environment::EnvironmentFile = round_trip(&environment);
    assert_eq!(env.objects.len(), r.imported.len());
    let _: mpao::labels::LabelFile = round_trip(&labels.join(crate::common::label_files(&labels)[0].clone()));
    let _: mpao::search::prior::Prior = round_trip(&prior);
    let _: mpao::io::annotation::ViewsFile = round_trip(&views.join("kitchen_000_02_drawer.views.json"));
}
