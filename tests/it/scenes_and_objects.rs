//! The procedural dataset, the object format and scene loading, as files on disk.

use mpao::generate::generate_scene;
use mpao::io::dataset::{load_manifest, write_dataset};
use mpao::io::object::load_object;
use mpao::io::scene_mesh::{Up, load_scene, load_scene_mesh};
use mpao::object::{ArticulationType, Category};
use mpao::quality::{Verdict, check_object};
use std::collections::BTreeSet;
use std::path::Path;

use crate::common;
use common::mpao;

#[test]
fn generator_is_deterministic_and_every_object_passes_its_checks() {
    let dir = tempfile::tempdir().unwrap();
    let (a, b) = (dir.path().join("a"), dir.path().join("b"));
    let scenes: Vec<_> = (0..6).map(|i| generate_scene(21, i)).collect();
    write_dataset(&a, &scenes, "test").unwrap();
    write_dataset(&b, &(0..6).map(|i| generate_scene(21, i)).collect::<Vec<_>>(), "test").unwrap();
    for e in walk(&a) {
        let rel = e.strip_prefix(&a).unwrap();
        assert_eq!(
            std::fs::read(&e).unwrap(),
            std::fs::read(b.join(rel)).unwrap(),
            "{} differs between runs",
            rel.display()
        );
    }
    let (m, root) = load_manifest(&a).unwrap();
    assert_eq!(m.scenes.len(), 6);
    let splits: BTreeSet<_> = m.scenes.iter().map(|s| s.split.name()).collect();
    assert_eq!(splits, BTreeSet::from(["test", "train", "val"]));
    let mut types = BTreeSet::new();
    let mut cats = BTreeSet::new();
    let mut n = 0;
    for s in &m.scenes {
        let (scene, rep) = load_scene(&root.join(&s.mesh), Up::Z).unwrap();
        assert_eq!(rep.degenerate_triangles_dropped, 0);
        assert!(scene.mesh.vertex_colors.is_some(), "MTL colours survive the round trip");
        for o in &s.objects {
            let obj = load_object(&root.join(o)).unwrap();
            types.insert(obj.articulation.family());
            cats.insert(obj.category);
            let stat = scene.without_part(&obj).unwrap();
            assert!(stat.mesh.num_triangles() < scene.mesh.num_triangles(), "{o}: the part was removed");
            let checks = check_object(&obj, &scene, &stat);
            let bad: Vec<_> = checks.iter().filter(|c| c.verdict != Verdict::Pass).collect();
            assert!(bad.is_empty(), "{o}: {bad:#?}");
            n += 1;
        }
    }
    assert!(n > 50, "{n} objects");
    assert_eq!(types.len(), 4, "{types:?}");
    assert!(cats.len() >= 8, "{cats:?}");
}

/// What `--variety` promises: varied and shifted scenes pass every annotation check, their
/// counter tops and lid thicknesses lie in their own ranges (shifted outside varied's), differ
/// from the classic scene, and two runs give the same meshes.
#[test]
fn varied_and_shifted_scenes_pass_every_check_in_their_own_ranges() {
    use mpao::generate::{Variety, generate_scene_with};
    let dir = tempfile::tempdir().unwrap();
    let mut tops = std::collections::BTreeMap::<&str, Vec<f64>>::new();
    let mut lids = std::collections::BTreeMap::<&str, Vec<f64>>::new();
    for variety in [Variety::Varied, Variety::Shifted] {
        let scenes: Vec<_> = (0..9).map(|i| generate_scene_with(41, i, variety)).collect();
        let again: Vec<_> = (0..9).map(|i| generate_scene_with(41, i, variety)).collect();
        let classic: Vec<_> = (0..9).map(|i| generate_scene(41, i)).collect();
        let root = dir.path().join(variety.name());
        write_dataset(&root, &scenes, "test").unwrap();
        let (m, root) = load_manifest(&root).unwrap();
        for (k, s) in m.scenes.iter().enumerate() {
            assert_eq!(scenes[k].mesh.positions, again[k].mesh.positions, "{}: deterministic", s.name);
            assert_ne!(scenes[k].mesh.positions, classic[k].mesh.positions, "{}: not the classic scene", s.name);
            let (scene, _) = load_scene(&root.join(&s.mesh), Up::Z).unwrap();
            let mut top = f64::MIN;
            for o in &s.objects {
                let obj = load_object(&root.join(o)).unwrap();
                let stat = scene.without_part(&obj).unwrap();
                let bad: Vec<_> =
                    check_object(&obj, &scene, &stat).into_iter().filter(|c| c.verdict != Verdict::Pass).collect();
                assert!(bad.is_empty(), "{} {o}: {bad:#?}", variety.name());
                if obj.category == Category::Drawer {
                    // The top drawer's face ends a reveal and a panel below the carcass top.
                    top = top.max(obj.face.iter().map(|p| p.z).fold(f64::MIN, f64::max) + 0.03);
                }
                if obj.category == Category::ToiletLid {
                    lids.entry(variety.name()).or_default().push(obj.thickness);
                }
            }
            if s.name.starts_with("kitchen") && top > 0.5 {
                tops.entry(variety.name()).or_default().push(top);
            }
        }
    }
    let span = |v: &[f64]| (v.iter().copied().fold(f64::MAX, f64::min), v.iter().copied().fold(f64::MIN, f64::max));
    let (vt, st) = (span(&tops["varied"]), span(&tops["shifted"]));
    assert!(vt.0 >= 0.80 - 1e-9 && vt.1 <= 0.92 + 1e-9 && vt.1 - vt.0 > 0.02, "varied counter tops {vt:?}");
    assert!(st.0 >= 0.95 - 1e-9 && st.1 <= 1.0 + 1e-9, "shifted counter tops {st:?}");
    let (vl, sl) = (span(&lids["varied"]), span(&lids["shifted"]));
    assert!(vl.0 >= 0.015 - 1e-9 && vl.1 <= 0.03 + 1e-9 && sl.0 >= 0.035 - 1e-9, "lid thickness {vl:?} {sl:?}");
    // The classic generator is untouched by the others (also: the embedded dataset's test).
    assert_eq!(generate_scene(41, 0).mesh.positions, generate_scene_with(41, 0, Variety::Classic).mesh.positions);
}

/// What `--variety wide` promises: every object passes its checks; the furniture's fronts are
/// opened by bars and knobs, by finger grooves (the groove's middle, half a groove inside the free
/// edge) or by nothing (the importer's synthesized point, 2 cm inside), each point on the face
/// at the middle of its free edge; bars stand 2–5 cm off the front; appliances keep their bars;
/// two runs give the same meshes; the command line takes the name.
#[test]
fn wide_scenes_vary_how_fronts_open_and_pass_every_check() {
    use mpao::environment::synthesized_handle;
    use mpao::generate::{Variety, generate_scene_with};
    use mpao::object::HandleKind;
    let dir = tempfile::tempdir().unwrap();
    let scenes: Vec<_> = (0..18).map(|i| generate_scene_with(43, i, Variety::Wide)).collect();
    assert_eq!(scenes[4].mesh.positions, generate_scene_with(43, 4, Variety::Wide).mesh.positions);
    let varied = generate_scene_with(43, 4, Variety::Varied);
    assert_ne!(scenes[4].mesh.positions, varied.mesh.positions, "not the varied scene");
    write_dataset(dir.path(), &scenes, "test").unwrap();
    let (m, root) = load_manifest(dir.path()).unwrap();
    let (mut grooves, mut plain, mut bars, mut scenes_with_points) = (0, 0, 0, 0);
    for s in &m.scenes {
        let (scene, _) = load_scene(&root.join(&s.mesh), Up::Z).unwrap();
        let mut points = false;
        for o in &s.objects {
            let obj = load_object(&root.join(o)).unwrap();
            let stat = scene.without_part(&obj).unwrap();
            let bad: Vec<_> =
                check_object(&obj, &scene, &stat).into_iter().filter(|c| c.verdict != Verdict::Pass).collect();
            assert!(bad.is_empty(), "{o}: {bad:#?}");
            let furniture = matches!(
                obj.category,
                Category::Drawer | Category::CabinetDoor | Category::WallCabinet | Category::VanityDoor
            );
            let h = &obj.handle;
            let n = obj.normal().into_inner();
            if h.synthesized {
                assert!(furniture, "{o}: an appliance without its handle");
                points = true;
                // On the face, on the line from the free edge's middle to the face's centre.
                assert!((h.point - obj.face[0]).dot(&n).abs() < 1e-9, "{o}: point off the face");
                let (rule, inward) = synthesized_handle(&obj.face, obj.edge_axis().as_ref());
                let edge_mid = rule - inward * 0.02;
                let d = h.point - edge_mid;
                assert!((d - inward * d.dot(&inward)).norm() < 1e-9, "{o}: not at the free edge's middle");
                let inset = d.dot(&inward);
                if (inset - 0.02).abs() < 1e-9 {
                    plain += 1;
                } else {
                    assert!(inset > 0.005 && inset <= 0.0125 + 1e-9, "{o}: inset {inset}");
                    grooves += 1;
                }
            } else if h.kind == HandleKind::Bar {
                let standoff = (h.point - obj.face[0]).dot(&n);
                assert!((0.02 - 1e-9..0.05).contains(&standoff), "{o}: bar {standoff} m off the front");
                bars += 1;
            }
        }
        scenes_with_points += points as usize;
    }
    assert!(grooves > 5 && plain > 5 && bars > 20, "grooves {grooves}, plain {plain}, bars {bars}");
    assert!((3..18).contains(&scenes_with_points), "{scenes_with_points} scenes with points");
    let out = dir.path().join("cli");
    let o = mpao(&["generate", "--scenes", "2", "--seed", "43", "--variety", "wide", "--out", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let (m, _) = load_manifest(&out).unwrap();
    assert_eq!(m.generator, "mpao generate --scenes 2 --seed 43 --variety wide");
}

#[test]
fn proportions_follow_the_paper_dataset() {
    let mut count = std::collections::BTreeMap::new();
    for i in 0..12 {
        for o in generate_scene(5, i).objects {
            *count.entry(o.articulation.family()).or_insert(0) += 1;
        }
    }
    use mpao::object::Family as F;
    let (v, p, d, u) = (count[&F::VerticalHinge], count[&F::Prismatic], count[&F::DownHinge], count[&F::UpHinge]);
    assert!(v > p && p > d && p > u && d > 0 && u > 0, "{count:?}");
}

fn walk(d: &Path) -> Vec<std::path::PathBuf> {
    let mut out = Vec::new();
    for e in std::fs::read_dir(d).unwrap().flatten() {
        let p = e.path();
        if p.is_dir() { out.extend(walk(&p)) } else { out.push(p) }
    }
    out.sort();
    out
}

#[test]
fn shipped_default_dataset_is_what_the_generator_makes() {
    let root = crate::common::root().join("assets/dataset");
    let (m, _) = load_manifest(&root).unwrap();
    let seed: u64 = m.generator.rsplit(' ').next().unwrap().parse().unwrap();
    let n = m.scenes.len();
    assert_eq!(
        (seed, n),
        (mpao::generate::DEFAULT_SEED, mpao::generate::DEFAULT_SCENES),
        "the demo generates the same dataset"
    );
    let dir = tempfile::tempdir().unwrap();
    let scenes: Vec<_> = (0..n).map(|i| generate_scene(seed, i)).collect();
    write_dataset(dir.path(), &scenes, &m.generator).unwrap();
    for e in walk(dir.path()) {
        let rel = e.strip_prefix(dir.path()).unwrap();
        assert_eq!(
            std::fs::read(&e).unwrap(),
            std::fs::read(root.join(rel)).unwrap(),
            "{} is stale: regenerate (docs/data.md)",
            rel.display()
        );
    }
    let kinds: BTreeSet<_> = scenes.iter().flat_map(|s| s.objects.iter().map(|o| o.articulation)).collect();
    for k in ArticulationType::ALL {
        assert!(kinds.contains(&k), "the default dataset lacks {k:?}");
    }
    // Every type has a real sample: at least 3 toilet lids and 4 down-hinged doors.
    let count = |k| scenes.iter().flat_map(|s| &s.objects).filter(|o| o.articulation == k).count();
    assert!(count(ArticulationType::UpHinge) >= 3 && count(ArticulationType::DownHinge) >= 4);
}

#[test]
fn down_hinged_doors_open_as_far_as_the_held_hand_clears_the_floor() {
    // Re-derived with the articulation code, not the generator's formula: at full opening the
    // point 0.30 m behind the grasp along the approach axis (Franka's hand and wrist) is at
    // least 5 cm above the floor, and opening 2° further would bring it below that (unless the
    // door already opens 90°).
    use mpao::object::articulation::Articulation;
    let mut seen = 0;
    for i in 0..12 {
        for obj in generate_scene(3, i).objects.iter().filter(|o| o.articulation == ArticulationType::DownHinge) {
            let lowest = |range: f64| {
                let mut o = obj.clone();
                o.range = range;
                let w = Articulation::new(&o).path(1.0);
                (w * nalgebra::Point3::new(0.0, 0.0, -0.30)).z
            };
            assert!(lowest(obj.range) >= 0.05 - 1e-9, "{}: hand {} m above the floor", obj.id, lowest(obj.range));
            if obj.range < std::f64::consts::FRAC_PI_2 - 1e-9 {
                assert!(lowest(obj.range + 2f64.to_radians()) < 0.05, "{}: could open further", obj.id);
            }
            assert!(obj.range > 1.0, "{}: opens only {:.0}°", obj.id, obj.range.to_degrees());
            seen += 1;
        }
    }
    assert!(seen >= 8, "{seen} down-hinged doors");
}

const GOOD: &str = r#"{
  "format": "mpao.object", "version": 1, "id": "o1", "scene": "s",
  "category": "cabinet_door", "articulation": "vertical_hinge_left",
  "face": [[0, 1, 0.2], [0.5, 1, 0.2], [0.5, 1, 0.9], [0, 1, 0.9]],
  "handle": {"point": [0.45, 0.96, 0.6], "kind": "bar", "direction": [0, 0, 1]}
}"#;

fn object_error(text: &str) -> String {
    let dir = tempfile::tempdir().unwrap();
    let f = dir.path().join("door.json");
    std::fs::write(&f, text).unwrap();
    let e = load_object(&f).expect_err("must fail").to_string();
    assert!(e.contains("door.json"), "names the file: {e}");
    // The CLI: non-zero exit, one line, no panic.
    let scene = dir.path().join("s.obj");
    std::fs::write(&scene, "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n").unwrap();
    let o = mpao(&["check", "--scene", scene.to_str().unwrap(), "--object", f.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("door.json") && !err.contains("panicked"), "{err}");
    e
}

#[test]
fn good_object_loads_with_defaults() {
    let dir = tempfile::tempdir().unwrap();
    let f = dir.path().join("door.json");
    std::fs::write(&f, GOOD).unwrap();
    let o = load_object(&f).unwrap();
    assert_eq!(o.category, Category::CabinetDoor);
    assert!((o.range - std::f64::consts::FRAC_PI_2).abs() < 1e-12 && (o.thickness - 0.02).abs() < 1e-12);
    assert!((o.normal().into_inner() - nalgebra::Vector3::new(0.0, -1.0, 0.0)).norm() < 1e-12);
}

#[test]
fn invalid_objects_name_file_and_field() {
    assert!(object_error(&GOOD[..GOOD.len() - 20]).contains("json"));
    assert!(object_error(&GOOD.replace("0.45, 0.96", "NaN, 0.96")).contains("json"));
    let e = object_error(&GOOD.replace(r#""scene": "s","#, ""));
    assert!(e.contains("missing field `scene`"), "{e}");
    let e = object_error(&GOOD.replace("[0.5, 1, 0.9], [0, 1, 0.9]", "[0.5, 1, 0.2], [0, 1, 0.2]"));
    assert!(e.contains("face") && e.contains("degenerate"), "{e}");
    let e = object_error(&GOOD.replace("cabinet_door", "bookshelf"));
    assert!(e.contains("bookshelf"), "{e}");
    let e = object_error(&GOOD.replace("vertical_hinge_left", "up_hinge"));
    assert!(e.contains("axis") && e.contains("needs an annotated axis"), "{e}");
    let e = object_error(&GOOD.replace(r#""version": 1"#, r#""version": 7"#));
    assert!(e.contains("version"), "{e}");
    let e = object_error(&GOOD.replace(r#""direction": [0, 0, 1]"#, r#""direction": [0, 0, 0]"#));
    assert!(e.contains("handle.direction"), "{e}");
    let e = object_error(&GOOD.replace(r#""id": "o1","#, r#""id": "o1", "range": -2,"#));
    assert!(e.contains("range"), "{e}");
    let e = object_error(&GOOD.replace(r#""id": "o1","#, r#""id": "o1", "thickness": 20,"#));
    assert!(e.contains("thickness") && e.contains("metres"), "{e}");
    let e = object_error(&GOOD.replace(r#"[0.45, 0.96, 0.6]"#, r#"[0.0, 1.0, 0.6]"#));
    assert!(e.contains("handle.point") && e.contains("axis"), "{e}");
}

#[test]
fn scene_mesh_errors_name_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let cases: [(&str, &[u8], &str); 5] = [
        ("nan.obj", b"v 0 0 0\nv 1 0 nan\nv 0 1 0\nf 1 2 3\n", "NaN"),
        ("empty.obj", b"", "no triangles"),
        ("flat.obj", b"v 0 0 0\nv 1 0 0\nv 2 0 0\nf 1 2 3\n", "degenerate"),
        ("short.stl", &[1u8; 100], "stl"),
        ("junk.glb", b"glTF\x02\x00\x00\x00junk", "gltf"),
    ];
    for (name, bytes, want) in cases {
        let p = dir.path().join(name);
        std::fs::write(&p, bytes).unwrap();
        let e = match load_scene_mesh(&p, Up::Z) {
            Ok(_) => panic!("{name} loaded"),
            Err(e) => e.to_string(),
        };
        assert!(e.contains(name) && e.to_lowercase().contains(&want.to_lowercase()), "{name}: {e}");
    }
    let e = load_scene_mesh(&dir.path().join("missing.obj"), Up::Z).unwrap_err().to_string();
    assert!(e.contains("missing.obj"), "{e}");
}

#[test]
fn a_scene_without_triangles_is_refused_when_made_not_when_queried() {
    // The collision BVH is built on first use; the one mesh parry refuses is refused up front.
    let empty = mpao::geometry::TriMesh { positions: vec![[0.0; 3]; 3], triangles: vec![], vertex_colors: None };
    let e = mpao::scene::Scene::new(empty).err().expect("an empty scene was made").to_string();
    assert!(e.contains("no triangles"), "{e}");
}

#[test]
fn degenerate_triangles_are_dropped_and_counted() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("s.obj");
    std::fs::write(&p, "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 2 0 0\nf 1 2 3\nf 1 2 4\n").unwrap();
    let (m, rep) = load_scene_mesh(&p, Up::Z).unwrap();
    assert_eq!((m.num_triangles(), rep.degenerate_triangles_dropped), (1, 1));
}

/// A minimal binary glTF: one triangle, a node translated by (0, 0, 1), y-up source.
fn glb() -> Vec<u8> {
    let mut bin = Vec::new();
    for v in [[0.0f32, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]] {
        for c in v {
            bin.extend_from_slice(&c.to_le_bytes());
        }
    }
    for i in [0u16, 1, 2] {
        bin.extend_from_slice(&i.to_le_bytes());
    }
    while bin.len() % 4 != 0 {
        bin.push(0);
    }
    let json = format!(
        r#"{{"asset":{{"version":"2.0"}},"scene":0,"scenes":[{{"nodes":[0]}}],"nodes":[{{"mesh":0,"translation":[0,0,1]}}],
"meshes":[{{"primitives":[{{"attributes":{{"POSITION":0}},"indices":1,"material":0}}]}}],
"materials":[{{"pbrMetallicRoughness":{{"baseColorFactor":[1,0,0,1]}}}}],
"buffers":[{{"byteLength":{}}}],
"bufferViews":[{{"buffer":0,"byteOffset":0,"byteLength":36}},{{"buffer":0,"byteOffset":36,"byteLength":6}}],
"accessors":[{{"bufferView":0,"componentType":5126,"count":3,"type":"VEC3","min":[0,0,0],"max":[1,1,0]}},
{{"bufferView":1,"componentType":5123,"count":3,"type":"SCALAR"}}]}}"#,
        bin.len()
    );
    common::glb_container(json.as_bytes(), &bin)
}

#[test]
fn glb_loads_with_node_transforms_colours_and_y_up_conversion() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("room.glb");
    std::fs::write(&p, glb()).unwrap();
    let (m, _) = load_scene_mesh(&p, Up::Z).unwrap();
    assert_eq!(m.num_triangles(), 1);
    assert_eq!(m.positions[1], [1.0, 0.0, 1.0], "node translation applied");
    assert_eq!(m.vertex_colors.as_ref().unwrap()[0], [255, 0, 0]);
    // y-up: (x, y, z) -> (x, -z, y); the source's up (y) becomes z.
    let (m, _) = load_scene_mesh(&p, Up::Y).unwrap();
    assert_eq!(m.positions[2], [0.0, -1.0, 1.0]);
}

#[test]
fn check_command_prints_a_table_and_json() {
    let root = crate::common::root().join("assets/dataset");
    let (m, _) = load_manifest(&root).unwrap();
    let s = &m.scenes[0];
    let scene = root.join(&s.mesh);
    let obj = root.join(&s.objects[0]);
    let o = mpao(&["check", "--scene", scene.to_str().unwrap(), "--object", obj.to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let t = String::from_utf8_lossy(&o.stdout);
    for name in ["corner_angles", "surface_fit", "handle_inside_face", "swept_volume", "size"] {
        assert!(t.contains(name), "{t}");
    }
    let o = mpao(&["check", "--scene", scene.to_str().unwrap(), "--object", obj.to_str().unwrap(), "--json"]);
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["verdict"], "pass");
    assert!(v["checks"].as_array().unwrap().iter().all(|c| c["threshold"].is_string() && c["value"].is_number()));
}

#[test]
fn a_door_blocked_by_a_wall_fails_the_swept_volume_check() {
    let dir = tempfile::tempdir().unwrap();
    let f = dir.path().join("door.json");
    std::fs::write(&f, GOOD).unwrap();
    let obj = load_object(&f).unwrap();
    // Wall behind the door plane plus a post 20 cm in front of the door's free edge.
    let mut b = mpao::generate::builder::MeshBuilder::new();
    b.cuboid([-1.0, 1.04, 0.0], [2.0, 1.2, 2.0], [200, 200, 200]);
    b.cuboid([0.3, 0.7, 0.0], [0.4, 0.8, 2.0], [200, 0, 0]);
    let scene = mpao::scene::Scene::new(b.finish()).unwrap();
    let stat = scene.without_part(&obj).unwrap();
    let checks = check_object(&obj, &scene, &stat);
    let sweep = checks.iter().find(|c| c.name == "swept_volume").unwrap();
    assert_eq!(sweep.verdict, Verdict::Fail);
    let p = sweep.location.unwrap();
    assert!(p[0] > 0.25 && p[0] < 0.45 && p[1] > 0.65 && p[1] < 0.85, "contact at the post: {p:?}");
}
