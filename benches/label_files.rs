//! Label files at dataset scale: size and read time of the same objects' labels as JSON and as
//! Parquet — what `stats` reads (header and result of every candidate) and a full read.
//! Targets: Parquet ≥ 10× smaller and `stats` reading ≥ 10× faster than JSON.
//! Run: cargo bench --bench label_files (under `cargo test`, without `--bench`: 2 objects)

use mpao::candidates::{ArmConfigs, GridSpec};
use mpao::feasibility::{CheckOptions, Checker};
use mpao::io::dataset::load_manifest;
use mpao::io::labels::{find_label_files, read_labels, read_summary, write_labels};
use mpao::io::object::load_object;
use mpao::io::robot::panda_robots;
use mpao::io::scene_mesh::{Up, load_scene};
use mpao::labels::{label_all, label_file};
use std::path::Path;
use std::time::Instant;

mod common;
use common::median;

fn main() {
    let quick = !std::env::args().any(|a| a == "--bench"); // `cargo bench` passes --bench; `cargo test` runs it small
    let grid = GridSpec::default();
    let robots = panda_robots(&grid.heights).unwrap();
    let arms = ArmConfigs::embedded().configs;
    let (m, root) =
        load_manifest(&Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../..")).join("assets/dataset")).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let limit = if quick { 2 } else { usize::MAX };
    let mut n = 0;
    'outer: for s in &m.scenes {
        let (scene, _) = load_scene(&root.join(&s.mesh), Up::Z).unwrap();
        for o in &s.objects {
            let obj = load_object(&root.join(o)).unwrap();
            let stat = scene.without_part(&obj).unwrap();
            let c = Checker::new(&obj, &stat, &robots, &arms, &grid, CheckOptions::default()).unwrap();
            let l = label_file(&c, label_all(&c), 0.0);
            write_labels(&dir.path().join(format!("json/{}.labels.json", obj.id)), &l).unwrap();
            write_labels(&dir.path().join(format!("parquet/{}.labels.parquet", obj.id)), &l).unwrap();
            n += 1;
            if n >= limit {
                break 'outer;
            }
        }
    }
    println!("{n} objects, 7040 candidates each");
    println!(
        "{:<8} {:>12} {:>12} {:>16} {:>16}",
        "format", "total MiB", "KiB/object", "stats objects/s", "full objects/s"
    );
    let mut figures = Vec::new();
    for f in ["json", "parquet"] {
        let files = find_label_files(&dir.path().join(f));
        let bytes: u64 = files.iter().map(|p| std::fs::metadata(p).unwrap().len()).sum();
        let time = |read: &dyn Fn(&Path)| {
            median(
                &(0..if quick { 1 } else { 5 })
                    .map(|_| {
                        let t = Instant::now();
                        for p in &files {
                            read(p);
                        }
                        t.elapsed().as_secs_f64()
                    })
                    .collect::<Vec<_>>(),
            )
        };
        let stats = time(&|p| assert_eq!(read_summary(p).unwrap().reasons.len(), 7040));
        let full = time(&|p| assert_eq!(read_labels(p).unwrap().candidates.len(), 7040));
        println!(
            "{:<8} {:>12.2} {:>12.1} {:>16.0} {:>16.0}",
            f,
            bytes as f64 / (1 << 20) as f64,
            bytes as f64 / 1024.0 / n as f64,
            n as f64 / stats,
            n as f64 / full
        );
        figures.push((bytes as f64, stats));
    }
    println!(
        "Parquet: {:.1}x smaller, stats reading {:.1}x faster (medians of 5 runs)",
        figures[0].0 / figures[1].0,
        figures[0].1 / figures[1].1
    );
}
