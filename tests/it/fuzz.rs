//! Every parser fuzzed: bolero drives each target with random inputs (and replays its corpus)
//! on stable Rust under `cargo test`; an input is either raw bytes or a structure-aware mutation
//! of one of the target's seed files (real files of this repository and `tests/fuzz/<target>/`,
//! where every crash found is kept as a regression seed). A target fails on a panic, or on one
//! input taking longer than `PER_INPUT`; an abort (stack overflow, failed allocation) kills the
//! test binary, and `target/tmp/fuzz-last/<target>/` holds the input that did it.
//!
//! Time per target: `MPAO_FUZZ_SECONDS` (default 2; `.ci/run` gives more). Each target writes
//! how many inputs it tried and their mean time to `target/tmp/fuzz-report/<target>.txt` (and
//! prints it with `--nocapture`). For coverage-guided runs on
//! nightly, `cargo bolero test --test it fuzz::<target>` runs the same targets under libFuzzer.

use std::panic::AssertUnwindSafe;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::{Duration, Instant};

/// One input taking longer than this is a hang.
const PER_INPUT: Duration = Duration::from_secs(10);

fn repo(p: &str) -> PathBuf {
    crate::common::root().join(p)
}

/// The target's seeds: `tests/fuzz/<name>/*` and the named repository files.
fn seeds(name: &str, extra: &[&str]) -> Vec<Vec<u8>> {
    let dir = repo("tests/fuzz").join(name);
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .map(|d| d.filter_map(|e| e.ok()).map(|e| e.path()).filter(|p| p.is_file()).collect())
        .unwrap_or_default();
    files.sort();
    files.extend(extra.iter().map(|p| repo(p)));
    files.iter().map(|p| std::fs::read(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))).collect()
}

/// Tokens that parsers treat specially, inserted by the mutator.
const TOKENS: &[&[u8]] = &[
    b"<",
    b">",
    b"</",
    b"/>",
    b"\"",
    b"'",
    b"<link name=\"x\">",
    b"<joint name=\"j\" type=\"revolute\">",
    b"&amp;",
    b"<!DOCTYPE r [<!ENTITY a \"aaaa\">]>",
    b"{",
    b"}",
    b"[",
    b"]",
    b":",
    b",",
    b"null",
    b"-1",
    b"0",
    b"1e309",
    b"-1e309",
    b"NaN",
    b"nan",
    b"inf",
    b"4294967295",
    b"18446744073709551616",
    b"99999999999999999999999",
    b"-0",
    b"\0",
    b"\xff\xfe",
    b"../../",
    b"/",
    b"\n",
];

/// Applies a mutation program (4 bytes an operation) to `seed`.
fn mutate(seed: &[u8], program: &[u8]) -> Vec<u8> {
    let mut out = seed.to_vec();
    for op in program.chunks_exact(4) {
        let at = |len: usize| (((op[1] as usize) << 8 | op[2] as usize) * (len + 1)) >> 16;
        let pos = at(out.len()).min(out.len());
        let n = op[3] as usize;
        match op[0] % 9 {
            0 => drop(out.drain(pos..(pos + n + 1).min(out.len()))),
            1 => out.insert(pos, op[3]),
            2 if pos < out.len() => out[pos] = op[3],
            3 => {
                // Repeat a stretch: deeper nesting, longer lists, many elements.
                let end = (pos + 4 * n + 1).min(out.len());
                let chunk = out[pos..end].to_vec();
                for _ in 0..(op[3] % 16) + 1 {
                    out.splice(pos..pos, chunk.iter().copied());
                }
            }
            4 => out.truncate(pos),
            5 => drop(out.splice(pos..pos, TOKENS[n % TOKENS.len()].iter().copied())),
            6 => {
                // The number starting at or after pos becomes an extreme one.
                if let Some(d) = out[pos..].iter().position(u8::is_ascii_digit) {
                    let s = pos + d;
                    let e = s + out[s..].iter().take_while(|c| c.is_ascii_digit() || **c == b'.').count();
                    let big: &[u8] = [&b"4294967295"[..], b"1e308", b"0", b"9999999999", b"-1", b"65536"][n % 6];
                    out.splice(s..e, big.iter().copied());
                }
            }
            7 => {
                // A copy of another stretch of the file (splice).
                let from = (n * out.len()) >> 8;
                let end = (from + 64).min(out.len());
                let chunk = out[from..end].to_vec();
                out.splice(pos..pos, chunk);
            }
            _ if pos < out.len() => out[pos] ^= 1 << (n % 8),
            _ => {}
        }
        if out.len() > 64 << 20 {
            break;
        }
    }
    out
}

/// The file an input stands for: raw bytes (first byte even) or a mutated seed.
fn realize(input: &[u8], seeds: &[Vec<u8>]) -> Vec<u8> {
    match input.split_first() {
        None => Vec::new(),
        Some((&k, rest)) if k % 2 == 0 || seeds.is_empty() => rest.to_vec(),
        Some((&k, rest)) => {
            let seed = &seeds[(k as usize / 2) % seeds.len()];
            match rest.split_first() {
                // 0 after the selector: the seed itself, unmutated.
                Some((0, _)) | None => seed.clone(),
                Some((_, program)) => mutate(seed, program),
            }
        }
    }
}

fn seconds() -> u64 {
    std::env::var("MPAO_FUZZ_SECONDS").ok().and_then(|s| s.parse().ok()).unwrap_or(2)
}

/// Runs target `name`: each input realized, written to `target/tmp/fuzz-last/<name>/input.<ext>`
/// (what `parse` reads), parsed, and timed. Every seed is parsed unmutated first.
fn fuzz(name: &str, ext: &str, extra_seeds: &[&str], parse: impl Fn(&Path)) {
    let seeds = seeds(name, extra_seeds);
    assert!(!seeds.is_empty(), "{name}: no seeds");
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("fuzz-last").join(name);
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join(format!("input.{ext}"));
    let (count, nanos) = (AtomicU64::new(0), AtomicU64::new(0));
    // Panics are caught per input below and reported with the input kept.
    let parse = AssertUnwindSafe(parse);
    let run_one = |bytes: &[u8]| {
        std::fs::write(&file, bytes).unwrap();
        let t = Instant::now();
        let r = std::panic::catch_unwind(AssertUnwindSafe(|| (*parse)(&file)));
        let took = t.elapsed();
        if r.is_err() || took > PER_INPUT {
            let keep = Path::new(env!("CARGO_TARGET_TMPDIR")).join("fuzz-crashes").join(name);
            std::fs::create_dir_all(&keep).unwrap();
            let h = bytes.iter().fold(0xcbf29ce484222325u64, |h, &b| (h ^ b as u64).wrapping_mul(0x100000001b3));
            let kept = keep.join(format!("{h:016x}.{ext}"));
            std::fs::write(&kept, bytes).unwrap();
            match r {
                Err(p) => {
                    eprintln!("{name}: panic on the input kept in {}", kept.display());
                    std::panic::resume_unwind(p)
                }
                Ok(()) => panic!("{name}: {took:?} on one input (a hang), kept in {}", kept.display()),
            }
        }
        count.fetch_add(1, Ordering::Relaxed);
        nanos.fetch_add(took.as_nanos() as u64, Ordering::Relaxed);
    };
    for s in &seeds {
        run_one(s);
    }
    bolero::check!()
        .with_test_time(Duration::from_secs(seconds()))
        .with_max_len(4096)
        .for_each(|input: &[u8]| run_one(&realize(input, &seeds)));
    let n = count.load(Ordering::Relaxed).max(1);
    let line = format!(
        "fuzz {name}: {n} inputs in {} s, {:.3} ms each on average, no panic, abort or hang\n",
        seconds(),
        nanos.load(Ordering::Relaxed) as f64 / n as f64 / 1e6
    );
    eprint!("{line}");
    // One line per target, for .ci/run's log.
    let report = Path::new(env!("CARGO_TARGET_TMPDIR")).join("fuzz-report");
    std::fs::create_dir_all(&report).unwrap();
    std::fs::write(report.join(format!("{name}.txt")), line).unwrap();
}

#[test]
fn urdf() {
    let panda = repo("assets/robots/panda");
    let opts = mpao::io::urdf::LoadOptions { skip_unreadable_meshes: true, ..Default::default() };
    fuzz(
        "urdf",
        "urdf",
        &[
            "assets/robots/panda/panda.urdf",
            "tests/fixtures/iai_cabinets/iai_apartment/urdf/cabinets.urdf",
            "tests/fixtures/partnet_like/9001/mobility.urdf",
            "tests/fixtures/partnet_like/9002/mobility.urdf",
        ],
        |p| {
            let text = String::from_utf8_lossy(&std::fs::read(p).unwrap()).into_owned();
            if let Ok(r) = mpao::io::urdf::parse_urdf(&text, p, &panda, &opts) {
                let handle = regex::Regex::new(mpao::importer::DEFAULT_HANDLE_PATTERN).unwrap();
                let _ = mpao::environment::import(&r.model, &mpao::environment::ImportOptions::new("fuzz", handle));
                let tip = r.model.links[r.model.default_tip()].name.clone();
                let base = r.model.links[r.model.root].name.clone();
                let _ = mpao::robot::kinematics::Kinematics::new(&r.model, &base, &tip, &|_| None);
            }
        },
    );
}

#[test]
fn srdf() {
    let panda =
        mpao::io::urdf::load_urdf_file(&repo("assets/robots/panda/panda.urdf"), &Default::default()).unwrap().model;
    fuzz("srdf", "srdf", &["assets/robots/panda/panda.srdf"], |p| {
        let text = String::from_utf8_lossy(&std::fs::read(p).unwrap()).into_owned();
        let _ = mpao::io::urdf::parse_srdf_disabled(&text, p, &panda);
    });
}

#[test]
fn object() {
    fuzz(
        "object",
        "json",
        &[
            "assets/dataset/kitchen_000/objects/kitchen_000_00_freezer.json",
            "assets/dataset/bathroom_002/objects/bathroom_002_00_toilet_lid.json",
        ],
        |p| {
            let _ = mpao::io::object::load_object(p);
        },
    );
}

#[test]
fn dataset() {
    fuzz("dataset", "json", &["assets/dataset/dataset.json"], |p| {
        let _ = mpao::io::dataset::load_manifest(p);
    });
}

#[test]
fn labels() {
    fuzz("labels", "parquet", &[], |p| {
        let _ = mpao::io::labels::read_labels(p);
    });
}

#[test]
fn scale() {
    fuzz("scale", "json", &[], |p| {
        let _ = mpao::io::scale::parse_scale(p, 1920.0, 1920.0);
    });
}

#[test]
fn npy() {
    fuzz("npy", "npy", &[], |p| {
        let _ = mpao::io::pickle::read_npy_object(p);
        let _ = mpao::io::pickle::read_scenes_dict(p);
        let _ = mpao::io::pickle::read_split(p);
        let _ = mpao::io::npy::read_npy_f32(p);
    });
}

#[test]
fn mesh() {
    // One target for the three mesh formats: the seed's own format is kept by its magic.
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("fuzz-last/mesh-as");
    std::fs::create_dir_all(&dir).unwrap();
    fuzz(
        "mesh",
        "bin",
        &[
            "assets/robots/panda/collision/hand.stl",
            "tests/fixtures/iai_cabinets/iai_apartment/meshes/handles/handle_horizontal.obj",
        ],
        |p| {
            let bytes = std::fs::read(p).unwrap();
            for ext in ["obj", "stl", "dae"] {
                let f = dir.join(format!("input.{ext}"));
                std::fs::write(&f, &bytes).unwrap();
                let _ = mpao::io::mesh::load_mesh(&f);
            }
        },
    );
}

#[test]
fn glb() {
    fuzz("glb", "glb", &[], |p| {
        let _ = mpao::io::scene_mesh::load_scene_mesh(p, mpao::io::scene_mesh::Up::Y);
    });
}

#[test]
fn annotation() {
    fuzz("annotation", "json", &[], |p| {
        let _ = mpao::io::annotation::load_annotation(p);
        let _ = mpao::io::annotation::load_camera(p, 0);
    });
}

#[test]
fn trajectory() {
    fuzz("trajectory", "json", &[], |p| {
        let _ = mpao::io::trajectory::load_trajectory(p, 7);
    });
}

#[test]
fn onnx() {
    fuzz("onnx", "onnx", &["assets/models/detector.onnx"], |p| {
        let bytes = std::fs::read(p).unwrap();
        let _ = mpao::detect::Detector::from_bytes(&bytes, "input.onnx");
        let _ = mpao::search::learned::LearnedScorer::from_bytes(&bytes, "input.onnx");
        let _ = mpao::search::imitation::ImitationModel::from_bytes(&bytes, "input.onnx");
    });
}

/// The mutator itself: a program changes the seed, the empty program keeps it, and raw inputs
/// pass through.
#[test]
fn mutator_changes_seeds() {
    let seed = b"<robot name=\"r\"><link name=\"a\"/></robot>".to_vec();
    assert_eq!(realize(&[1, 0], std::slice::from_ref(&seed)), seed);
    assert_eq!(realize(&[2, b'x', b'y'], std::slice::from_ref(&seed)), b"xy");
    let changed = (0..64u8).filter(|&k| realize(&[1, 1, k % 9, k, 7, k], std::slice::from_ref(&seed)) != seed);
    assert!(changed.count() > 50);
}
