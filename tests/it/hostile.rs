//! Hostile and huge input, built here (nothing large is vendored): each case is a clear error
//! naming the file and a non-zero exit, never an abort (exit 134), a panic or a hang; names
//! taken from input files never write outside `--out`. Timings of the large cases are in
//! `benches/import_urdf.rs`, not here.

use crate::common;

use common::{mpao, s};
use std::path::{Path, PathBuf};
use std::process::Output;

fn write(dir: &Path, name: &str, bytes: impl AsRef<[u8]>) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, bytes).unwrap();
    p
}

/// Exit 1 (an error, not an abort or a panic) and a message naming `file` and saying `what`.
fn refused(o: &Output, file: &Path, what: &str) {
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(!err.contains("panicked") && !err.contains("overflow"), "{err}");
    let name = file.file_name().unwrap().to_str().unwrap();
    assert!(err.contains(name) && err.contains(what), "wanted '{name}' and '{what}' in: {err}");
}

fn box_link(name: &str) -> String {
    format!(r#"<link name="{name}"><visual><geometry><box size="0.1 0.1 0.1"/></geometry></visual></link>"#)
}

/// A robot of `n` + 1 links: a chain (each link below the last) or a star (all below the root).
fn tree_urdf(n: usize, star: bool) -> String {
    let mut u = String::from(r#"<robot name="tree">"#);
    for i in 0..=n {
        u += &box_link(&format!("l{i}"));
    }
    for i in 0..n {
        let parent = if star { 0 } else { i };
        u += &format!(
            r#"<joint name="j{i}" type="revolute"><parent link="l{parent}"/><child link="l{}"/><origin xyz="0 0 0.1"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>"#,
            i + 1
        );
    }
    u + "</robot>"
}

/// A one-joint robot (`robot info` wants a chain) whose first link is `mesh`.
fn mesh_urdf(mesh: &Path) -> String {
    format!(
        r#"<robot name="m"><link name="a"><collision><geometry><mesh filename="{}"/></geometry></collision></link>{}{JOINT}</robot>"#,
        mesh.display(),
        box_link("b")
    )
}

const JOINT: &str = r#"<joint name="j" type="revolute"><parent link="a"/><child link="b"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>"#;

#[test]
fn deeply_nested_xml_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let nest = |n: usize| "<x>".repeat(n) + &"</x>".repeat(n);
    let urdf = write(dir.path(), "deep.urdf", format!(r#"<robot name="r">{}</robot>"#, nest(100_000)));
    refused(&mpao(&["robot", "info", "--urdf", s(&urdf)]), &urdf, "nested more than 256 levels");
    let out = dir.path().join("out");
    refused(&mpao(&["import-urdf", s(&urdf), "--out", s(&out)]), &urdf, "nested more than 256 levels");
    // SRDF and COLLADA are XML too.
    let panda = crate::common::root().join("assets/robots/panda/panda.urdf");
    let srdf = write(dir.path(), "deep.srdf", format!(r#"<robot name="panda">{}</robot>"#, nest(100_000)));
    refused(&mpao(&["robot", "info", "--urdf", s(&panda), "--srdf", s(&srdf)]), &srdf, "nested more than 256 levels");
    // An SRDF entry naming a link the robot lacks is named by its line.
    let bad = write(
        dir.path(),
        "bad.srdf",
        "<robot name=\"panda\">\n\n<disable_collisions link1=\"panda_link0\" link2=\"nowhere\"/></robot>",
    );
    refused(
        &mpao(&["robot", "info", "--urdf", s(&panda), "--srdf", s(&bad)]),
        &bad,
        "line 3: disable_collisions: link 'nowhere'",
    );
    let dae = write(dir.path(), "deep.dae", format!("<COLLADA>{}</COLLADA>", nest(100_000)));
    let u = write(dir.path(), "dae.urdf", mesh_urdf(&dae));
    refused(&mpao(&["robot", "info", "--urdf", s(&u)]), &dae, "nested more than 256 levels");
    // Just inside the limit is not refused for its depth.
    let ok = write(
        dir.path(),
        "ok.urdf",
        format!(r#"<robot name="r">{}{}{JOINT}{}</robot>"#, box_link("a"), box_link("b"), nest(250)),
    );
    let o = mpao(&["robot", "info", "--urdf", s(&ok)]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

/// NumPy's `.npy` header for one pickled object, then `pickle`.
fn npy_object(pickle: &[u8]) -> Vec<u8> {
    let mut h = String::from("{'descr': '|O', 'fortran_order': False, 'shape': (), }");
    while (10 + h.len() + 1) % 64 != 0 {
        h.push(' ');
    }
    h.push('\n');
    let mut out = b"\x93NUMPY\x01\x00".to_vec();
    out.extend_from_slice(&(h.len() as u16).to_le_bytes());
    out.extend_from_slice(h.as_bytes());
    out.extend_from_slice(pickle);
    out
}

#[test]
fn hostile_pickles_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let scale = write(dir.path(), "scale_annotations_x.json", "[]");
    let scenes = dir.path().join("scenes");
    std::fs::create_dir_all(&scenes).unwrap();
    let import = |npy: &Path| {
        let out = dir.path().join("out");
        mpao(&["import-scale", s(&scale), "--scenes-dict", s(npy), "--scene-dir", s(&scenes), "--out", s(&out)])
    };
    // Lists nested 200 000 deep: protocol 2, EMPTY_LIST × n, APPEND × (n − 1), STOP.
    let n = 200_000;
    let mut p = vec![0x80, 2];
    p.extend(std::iter::repeat_n(b']', n));
    p.extend(std::iter::repeat_n(b'a', n - 1));
    p.push(b'.');
    let deep = write(dir.path(), "deep.npy", npy_object(&p));
    refused(&import(&deep), &deep, "nested more than 256 levels");
    // A pickle bomb: l = [0], then 64 times l = [l, l] through the memo (2^64 values in 600
    // bytes): EMPTY_LIST, MARK, BINGET i, BINGET i, APPENDS, BINPUT i + 1.
    let mut p = vec![0x80, 2, b']', b'K', 0, b'a', b'q', 0];
    for i in 0..64u8 {
        p.extend([b']', b'(', b'h', i, b'h', i, b'e', b'q', i + 1]);
    }
    p.push(b'.');
    let bomb = write(dir.path(), "bomb.npy", npy_object(&p));
    refused(&import(&bomb), &bomb, "more than 20000000 values");
}

#[test]
fn chains_and_stars_of_ten_thousand_links_load() {
    let dir = tempfile::tempdir().unwrap();
    for star in [false, true] {
        let u = write(dir.path(), if star { "star.urdf" } else { "chain.urdf" }, tree_urdf(10_000, star));
        let o = mpao(&["robot", "info", "--urdf", s(&u), "--json"]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        // The chain's tip is its deepest link; the star's, one of its 10 000 leaves (the first).
        assert_eq!(v["dof"].as_u64(), Some(if star { 1 } else { 10_000 }));
        assert_eq!(v["frames"].as_array().map(Vec::len), Some(10_001));
        // No handles: every joint is left out, each with its reason, and the import says so.
        let out = dir.path().join(if star { "star" } else { "chain" });
        let o = mpao(&["import-urdf", s(&u), "--out", s(&out), "--no-synthesized-handles"]);
        assert_eq!(o.status.code(), Some(1));
        let report: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(out.join("import.json")).unwrap()).unwrap();
        assert_eq!(report["skipped"].as_array().map(Vec::len), Some(10_000));
    }
}

#[test]
fn mesh_claims_beyond_the_file_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    // A triangle list claiming 4 × 10^9 triangles: mesh-loader would reserve ~190 GB and abort.
    let dae = write(
        dir.path(),
        "claims.dae",
        r##"<?xml version="1.0"?><COLLADA xmlns="http://www.collada.org/2005/11/COLLADASchema" version="1.4.1"><library_geometries><geometry id="g"><mesh><source id="s"><float_array id="a" count="9">0 0 0 1 0 0 0 1 0</float_array><technique_common><accessor source="#a" count="3" stride="3"><param name="X" type="float"/><param name="Y" type="float"/><param name="Z" type="float"/></accessor></technique_common></source><vertices id="v"><input semantic="POSITION" source="#s"/></vertices><triangles count="4000000000"><input semantic="VERTEX" source="#v" offset="0"/><input semantic="NORMAL" source="#s" offset="1"/><p>0 0 1 1 2 2</p></triangles></mesh></geometry></library_geometries></COLLADA>"##,
    );
    let u = write(dir.path(), "dae.urdf", mesh_urdf(&dae));
    refused(&mpao(&["robot", "info", "--urdf", s(&u)]), &dae, "claims 24000000000 values");
    // The same file with an honest count reads.
    let honest = write(dir.path(), "honest.dae", std::fs::read_to_string(&dae).unwrap().replace("4000000000", "1"));
    let u = write(dir.path(), "honest.urdf", mesh_urdf(&honest));
    let o = mpao(&["robot", "info", "--urdf", s(&u)]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

#[test]
fn a_triangle_budget_bounds_every_mesh() {
    let dir = tempfile::tempdir().unwrap();
    let obj = write(dir.path(), "two.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 2 3\nf 1 2 4\n");
    let u = write(dir.path(), "m.urdf", mesh_urdf(&obj));
    let run = |u: &Path, budget: &str| {
        std::process::Command::new(env!("CARGO_BIN_EXE_mpao"))
            .args(["robot", "info", "--urdf", s(u)])
            .env("MPAO_MAX_TRIANGLES", budget)
            .output()
            .unwrap()
    };
    refused(&run(&u, "1"), &obj, "MPAO_MAX_TRIANGLES");
    assert!(run(&u, "2").status.success());
    // glTF too, counted before the primitive is read.
    let glb = write(dir.path(), "one.glb", one_triangle_glb(serde_json::json!([{"mesh": 0}])));
    let u = write(dir.path(), "m.urdf", mesh_urdf(&glb));
    refused(&run(&u, "0"), &glb, "MPAO_MAX_TRIANGLES");
    assert!(run(&u, "1").status.success());
}

/// A GLB of one triangle under the given nodes (node 0 in the scene).
fn one_triangle_glb(nodes: serde_json::Value) -> Vec<u8> {
    let pos: Vec<u8> = [0f32, 0., 0., 1., 0., 0., 0., 1., 0.].iter().flat_map(|x| x.to_le_bytes()).collect();
    let json = serde_json::json!({
        "asset": {"version": "2.0"},
        "scene": 0,
        "scenes": [{"nodes": [0]}],
        "nodes": nodes,
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0}}]}],
        "accessors": [{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3",
                       "min": [0, 0, 0], "max": [1, 1, 0]}],
        "bufferViews": [{"buffer": 0, "byteLength": 36}],
        "buffers": [{"byteLength": 36}],
    });
    common::glb_container(json.to_string().as_bytes(), &pos)
}

/// A GLB whose node 0 is its own child: a cycle, which the node walk must not follow forever.
#[test]
fn gltf_node_cycles_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let nodes = serde_json::json!([{"mesh": 0, "children": [1]}, {"children": [0]}]);
    let glb = write(dir.path(), "cycle.glb", one_triangle_glb(nodes));
    let e = mpao::io::scene_mesh::load_scene_mesh(&glb, Default::default()).unwrap_err().to_string();
    assert!(e.contains("cycle.glb") && e.contains("appears twice"), "{e}");
}

/// A PNG whose header claims 100 000 × 100 000 px (30 GB of RGB) in a few bytes.
fn png_claiming(w: u32, h: u32) -> Vec<u8> {
    fn crc(bytes: &[u8]) -> u32 {
        let mut c = !0u32;
        for &b in bytes {
            c ^= b as u32;
            for _ in 0..8 {
                c = if c & 1 != 0 { 0xEDB8_8320 ^ (c >> 1) } else { c >> 1 };
            }
        }
        !c
    }
    let chunk = |kind: &[u8], data: &[u8]| {
        let mut body = kind.to_vec();
        body.extend_from_slice(data);
        let mut c = (data.len() as u32).to_be_bytes().to_vec();
        c.extend_from_slice(&body);
        c.extend_from_slice(&crc(&body).to_be_bytes());
        c
    };
    let mut ihdr = w.to_be_bytes().to_vec();
    ihdr.extend_from_slice(&h.to_be_bytes());
    ihdr.extend_from_slice(&[8, 2, 0, 0, 0]);
    let mut png = b"\x89PNG\r\n\x1a\n".to_vec();
    png.extend(chunk(b"IHDR", &ihdr));
    // Deflate, one stored empty block (zlib header 78 01, then adler32 of nothing).
    png.extend(chunk(b"IDAT", &[0x78, 0x01, 0x01, 0, 0, 0xff, 0xff, 0, 0, 0, 1]));
    png.extend(chunk(b"IEND", &[]));
    png
}

#[test]
fn image_bombs_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let ds = common::embedded().join("kitchen_000");
    let obj = ds.join("objects/kitchen_000_00_freezer.json");
    let out = dir.path().join("views");
    let o =
        mpao(&["render", "--scene", s(&ds.join("scene.obj")), "--object", s(&obj), "--out", s(&out), "--size", "32"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let views = std::fs::read_dir(&out)
        .unwrap()
        .flatten()
        .map(|e| e.path())
        .find(|p| p.to_string_lossy().ends_with("views.json"));
    let views = views.expect("render writes a views.json");
    let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&views).unwrap()).unwrap();
    let rgb = out.join(v["views"][0]["rgb"].as_str().unwrap());
    assert!(mpao::io::annotation::load_view(&views, 0).is_ok());
    std::fs::write(&rgb, png_claiming(100_000, 100_000)).unwrap();
    let e = mpao::io::annotation::load_view(&views, 0).unwrap_err().to_string();
    let name = rgb.file_name().unwrap().to_str().unwrap();
    assert!(e.contains(name) && e.to_lowercase().contains("limit"), "{e}");
}

#[test]
fn json_nested_too_deep_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let ds = common::embedded().join("kitchen_000");
    let obj = ds.join("objects/kitchen_000_00_freezer.json");
    let deep = write(dir.path(), "deep.trajectory.json", format!("{}{}", "[".repeat(100_000), "]".repeat(100_000)));
    let o =
        mpao(&["check-trajectory", "--scene", s(&ds.join("scene.obj")), "--object", s(&obj), "--trajectory", s(&deep)]);
    refused(&o, &deep, "recursion limit");
}

/// Every file under `dir` (recursively).
fn files_under(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    for e in std::fs::read_dir(dir).into_iter().flatten().flatten() {
        let p = e.path();
        if p.is_dir() { out.extend(files_under(&p)) } else { out.push(p) }
    }
    out
}

#[test]
fn names_from_input_files_stay_inside_out() {
    let dir = tempfile::tempdir().unwrap();
    let work = dir.path().join("work");
    std::fs::create_dir_all(&work).unwrap();
    // import-urdf: robot, link and joint names that are paths, and a very long one.
    let long = "n".repeat(300);
    let carcass =
        format!(r#"<link name="{long}"><collision><geometry><box size="0.6 0.6 1"/></geometry></collision></link>"#);
    let urdf = write(
        &work,
        "evil.urdf",
        format!(
            r#"<robot name="../../escaped_robot">{carcass}<link name="../door"><collision><geometry><box size="0.02 0.5 0.6"/></geometry></collision></link><link name="/tmp/abs_handle"><visual><geometry><box size="0.02 0.1 0.02"/></geometry></visual></link>
            <joint name="../../../escaped_joint" type="prismatic"><parent link="{long}"/><child link="../door"/><origin xyz="0.3 0 0.5"/><axis xyz="1 0 0"/><limit lower="0" upper="0.4" effort="1" velocity="1"/></joint>
            <joint name="fix" type="fixed"><parent link="../door"/><child link="/tmp/abs_handle"/><origin xyz="0.2 0 0"/></joint></robot>"#
        ),
    );
    let out = work.join("out");
    let o = mpao(&["import-urdf", s(&urdf), "--out", s(&out), "--handle-pattern", "abs_handle"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let objects = files_under(&out).into_iter().filter(|p| p.to_string_lossy().ends_with("escaped_joint.json"));
    assert_eq!(objects.count(), 1, "the door is imported under a plain name");
    // import-scale: image names that are paths.
    let tasks = serde_json::json!([
        {"task_id": "a", "metadata": {"filename": ".."}, "response": {"annotations": [
            {"label": "compartment faces", "type": "polygon", "uuid": "f", "vertices": [{"x": 100, "y": 100}, {"x": 900, "y": 100}, {"x": 900, "y": 900}, {"x": 100, "y": 900}]},
            {"label": "Handle", "type": "line", "uuid": "h", "vertices": [{"x": 300, "y": 500}, {"x": 700, "y": 500}]}]}},
        {"task_id": "b", "metadata": {"filename": "/"}, "response": {"annotations": [
            {"label": "compartment faces", "type": "polygon", "uuid": "f", "vertices": [{"x": 100, "y": 100}, {"x": 900, "y": 100}, {"x": 900, "y": 900}, {"x": 100, "y": 900}]},
            {"label": "Handle", "type": "line", "uuid": "h", "vertices": [{"x": 300, "y": 500}, {"x": 700, "y": 500}]}]}},
    ]);
    let scale = write(&work, "scale_annotations_evil.json", tasks.to_string());
    let out2 = work.join("out2");
    let o = mpao(&["import-scale", s(&scale), "--out", s(&out2)]);
    assert!(o.status.code().is_some_and(|c| c <= 1), "{}", String::from_utf8_lossy(&o.stderr));
    // Nothing was written outside the two output folders.
    let outside: Vec<_> = files_under(dir.path())
        .into_iter()
        .filter(|p| !p.starts_with(&out) && !p.starts_with(&out2) && *p != urdf && *p != scale)
        .collect();
    assert!(outside.is_empty(), "written outside --out: {outside:?}");
    assert!(!files_under(&out).is_empty() && !files_under(&out2).is_empty());
    for f in files_under(&out).into_iter().chain(files_under(&out2)) {
        assert!(f.file_name().unwrap().len() < 255, "{}", f.display());
    }
    assert!(!Path::new("/tmp/abs_handle").exists() && !Path::new("/escaped_robot").exists());
}

/// Output piped into a reader that stops early ends mpao with SIGPIPE's status, no panic.
#[test]
fn a_closed_stdout_pipe_is_not_a_panic() {
    use std::io::Read;
    let dir = tempfile::tempdir().unwrap();
    let u = write(dir.path(), "chain.urdf", tree_urdf(10_000, false));
    let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_mpao"))
        .args(["robot", "info", "--urdf", s(&u), "--json"])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let mut first = [0u8; 1];
    child.stdout.take().unwrap().read_exact(&mut first).unwrap();
    // The pipe's reader is gone: mpao's next writes fail.
    let o = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(141), "{err}");
    assert!(!err.contains("panicked"), "{err}");
}
