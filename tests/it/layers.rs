//! The library's module graph (`use crate::…` in `crates/mpao/src/`, test code left out): no circle among the
//! top-level modules, and the core — what computes — imports none of the layers above it (file
//! reading, recordings, the composition of the two, the command line's flags).

use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

/// Top-level module → the top-level modules its code names.
fn graph() -> BTreeMap<String, BTreeSet<String>> {
    let src = crate::common::root().join("crates/mpao/src");
    let top = |p: &Path| -> Option<String> {
        let rel = p.strip_prefix(&src).ok()?;
        let first = rel.components().next()?.as_os_str().to_str()?;
        Some(first.trim_end_matches(".rs").to_string())
    };
    let files: Vec<_> =
        mpao::io::files_below(&src).into_iter().filter(|p| p.extension().is_some_and(|x| x == "rs")).collect();
    let mut g: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    for f in &files {
        let Some(m) = top(f) else { continue };
        if m == "lib" {
            continue;
        }
        let text = std::fs::read_to_string(f).unwrap();
        let code: String = text
            .split("#[cfg(test)]")
            .next()
            .unwrap_or_default()
            .lines()
            .filter(|l| !l.trim_start().starts_with("//"))
            .collect::<Vec<_>>()
            .join("\n");
        let deps = g.entry(m.clone()).or_default();
        for (i, _) in code.match_indices("crate::") {
            let name: String = code[i + 7..].chars().take_while(|c| c.is_ascii_lowercase() || *c == '_').collect();
            if !name.is_empty() && name != m {
                deps.insert(name);
            }
        }
    }
    let known: BTreeSet<String> = g.keys().cloned().collect();
    for deps in g.values_mut() {
        deps.retain(|d| known.contains(d));
    }
    g
}

/// A circle through `start`, if there is one.
fn circle(g: &BTreeMap<String, BTreeSet<String>>, start: &str) -> Option<Vec<String>> {
    fn walk(
        g: &BTreeMap<String, BTreeSet<String>>,
        at: &str,
        start: &str,
        path: &mut Vec<String>,
        seen: &mut BTreeSet<String>,
    ) -> bool {
        for next in g.get(at).into_iter().flatten() {
            if next == start {
                return true;
            }
            if seen.insert(next.clone()) {
                path.push(next.clone());
                if walk(g, next, start, path, seen) {
                    return true;
                }
                path.pop();
            }
        }
        false
    }
    let mut path = vec![start.to_string()];
    walk(g, start, start, &mut path, &mut BTreeSet::new()).then_some(path)
}

#[test]
fn the_module_graph_has_no_circle_and_the_core_no_arrow_back_up() {
    let g = graph();
    assert!(g.len() > 20 && g.contains_key("feasibility") && g["feasibility"].contains("robot"), "{g:?}");
    for m in g.keys() {
        if let Some(c) = circle(&g, m) {
            panic!("a circle: {} -> {m}", c.join(" -> "));
        }
    }
    let above = ["io", "record", "pipeline", "inspect", "args", "importer", "scale_import", "problem"];
    let core = [
        "math",
        "geometry",
        "error",
        "guard",
        "split",
        "object",
        "robot",
        "scene",
        "collide",
        "candidates",
        "feasibility",
        "depth",
        "render",
        "labels",
        "search",
        "generate",
        "environment",
        "lift",
        "quality",
        "paper",
        "planners",
        "release",
        "detect",
        "onnx",
    ];
    for m in core {
        let deps = g.get(m).unwrap_or_else(|| panic!("no module {m}"));
        let back: Vec<&String> = deps.iter().filter(|d| above.contains(&d.as_str())).collect();
        assert!(back.is_empty(), "{m} imports {back:?}, a layer above it");
    }
}

/// Each command of the CLI (`crates/mpao-cli/src/app/<command>.rs`) is its flags, its config and
/// library calls: what two commands share lives in the library (or in `app/mod.rs`), so no
/// command names another.
#[test]
fn no_command_imports_another() {
    let app = crate::common::root().join("crates/mpao-cli/src/app");
    let commands: Vec<String> = mpao::io::files_below(&app)
        .into_iter()
        .filter_map(|p| p.file_stem()?.to_str().map(str::to_string))
        .filter(|n| n != "mod")
        .collect();
    assert!(commands.len() > 20 && commands.iter().any(|c| c == "label"), "{commands:?}");
    let mut found = Vec::new();
    for c in &commands {
        let text = std::fs::read_to_string(app.join(format!("{c}.rs"))).unwrap();
        for other in commands.iter().filter(|o| *o != c) {
            // `app::x::` covers `crate::app::x::` too.
            for pattern in [format!("super::{other}::"), format!("app::{other}::")] {
                if text.contains(&pattern) {
                    found.push(format!("{c} -> {other} ({pattern})"));
                }
            }
        }
    }
    assert!(found.is_empty(), "commands that import another: {found:?}");
}

/// A library user's `mpao = { default-features = false }` pulls none of the heavy parts: no
/// Rerun, tract, Parquet/Arrow, plotters or clap among its normal dependencies (`cargo tree`,
/// offline, from the lock file).
#[test]
fn the_library_without_default_features_has_no_heavy_dependencies() {
    let tree = |features: &[&str]| -> BTreeSet<String> {
        let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
        let mut args = vec!["tree", "-p", "mpao", "-e", "normal", "--prefix", "none", "--offline", "--locked"];
        args.extend_from_slice(features);
        let o = std::process::Command::new(cargo).args(&args).current_dir(crate::common::root()).output().unwrap();
        assert!(o.status.success(), "cargo tree: {}", String::from_utf8_lossy(&o.stderr));
        String::from_utf8_lossy(&o.stdout)
            .lines()
            .filter_map(|l| l.split_whitespace().next().map(str::to_string))
            .collect()
    };
    let heavy = ["rerun", "tract-onnx", "parquet", "arrow-array", "plotters", "clap"];
    let full = tree(&[]);
    for h in heavy {
        assert!(full.contains(h), "the default features bring {h}");
    }
    let lean = tree(&["--no-default-features"]);
    let pulled: Vec<&str> = heavy.into_iter().filter(|h| lean.contains(*h)).collect();
    assert!(pulled.is_empty(), "without default features mpao still depends on {pulled:?}");
    assert!(lean.contains("parry3d") && lean.contains("nalgebra"), "{lean:?}");
    assert!(lean.len() * 3 < full.len(), "{} crates without default features, {} with", lean.len(), full.len());
}
