//! The book's commands (README.md and docs/): every command block says whether a test runs it
//! (`<!-- run by FILE -->`) or why not (`<!-- not run: … -->`), and the blocks marked for this
//! file are run here, as a reader would, from a folder laid out like the clone's root. (Every
//! `mpao` command in them is also parsed by the CLI's own parser: `cli::tests`.)

use crate::common::book::{Block, blocks, markdown_files};
use std::path::Path;
use std::process::Command;

fn root() -> &'static Path {
    crate::common::root()
}

fn all_blocks() -> Vec<Block> {
    markdown_files(root()).iter().flat_map(|f| blocks(f)).collect()
}

#[test]
fn every_command_block_is_run_by_a_test_or_says_why_not() {
    let blocks = all_blocks();
    assert!(blocks.iter().filter(|b| b.is_commands()).count() > 10, "the book's command blocks were not found");
    let mut unmarked = Vec::new();
    for b in blocks.iter().filter(|b| b.is_commands()) {
        match (b.run_by(), b.not_run()) {
            (Some(test), None) => {
                let t = root().join(test);
                assert!(t.is_file(), "{}: run by {test}, which does not exist", b.at());
                let here = b.file.strip_prefix(root()).unwrap().to_str().unwrap().to_string();
                let src = std::fs::read_to_string(&t).unwrap();
                assert!(
                    src.contains("run by") || src.contains(&here),
                    "{}: {test} neither finds its blocks by their marker nor names {here}",
                    b.at()
                );
            }
            (None, Some(_)) => {}
            _ => unmarked.push(b.at()),
        }
    }
    assert!(
        unmarked.is_empty(),
        "command blocks without `<!-- run by FILE -->` or `<!-- not run: why -->` before them:\n{}",
        unmarked.join("\n")
    );
}

/// The blocks marked `run by tests/it/book.rs`, each command run in order from a fresh folder with
/// the clone's `assets/` and an empty `recordings/`: each exits 0 and writes what its `-o` or
/// `--out` names.
#[test]
fn the_blocks_marked_for_this_test_run_as_written() {
    let mine: Vec<Block> = all_blocks().into_iter().filter(|b| b.run_by() == Some("tests/it/book.rs")).collect();
    assert!(mine.len() >= 3, "README's tour blocks are not marked for this test");
    let dir = tempfile::tempdir().unwrap();
    std::os::unix::fs::symlink(root().join("assets"), dir.path().join("assets")).unwrap();
    std::fs::create_dir(dir.path().join("recordings")).unwrap();
    let mut ran = 0;
    for b in &mine {
        let commands = b.mpao_commands();
        assert_eq!(commands.len(), b.commands().len(), "{}: only mpao commands are run here", b.at());
        for args in commands {
            let o = Command::new(env!("CARGO_BIN_EXE_mpao")).args(&args).current_dir(dir.path()).output().unwrap();
            let line = args.join(" ");
            assert!(
                o.status.success(),
                "{}: `mpao {line}` exited {:?}:\n{}",
                b.at(),
                o.status.code(),
                String::from_utf8_lossy(&o.stderr)
            );
            for flag in ["-o", "--out"] {
                if let Some(k) = args.iter().position(|a| a == flag) {
                    let p = dir.path().join(&args[k + 1]);
                    assert!(p.exists(), "{}: `mpao {line}` wrote no {}", b.at(), p.display());
                }
            }
            ran += 1;
        }
    }
    assert!(ran >= 4, "{ran} commands run");
}

/// The block reader itself: markers, continuations, comments, assignments and `cargo run --`.
#[test]
fn blocks_are_read_as_a_shell_would() {
    let dir = tempfile::tempdir().unwrap();
    let md = dir.path().join("x.md");
    std::fs::write(
        &md,
        "# T\n\n<!-- run by tests/it/book.rs -->\n```sh\nRUST_LOG=1 mpao label --dataset 'a b' \\\n  --out l  # why\ncargo run --release -- demo -o x.rrd\necho '# not a comment'\nX=1; mpao stats l && mpao stats m\n```\n\n<!-- not run: needs HM3D -->\n\ntext\n\n```sh\nmpao stats l\n```\n\n```json\n{}\n```\n",
    )
    .unwrap();
    let b = blocks(&md);
    assert_eq!(b.len(), 3);
    assert_eq!((b[0].run_by(), b[0].line), (Some("tests/it/book.rs"), 4));
    assert_eq!(
        b[0].mpao_commands()[..2],
        [vec!["label", "--dataset", "a b", "--out", "l"], vec!["demo", "-o", "x.rrd"]]
    );
    assert_eq!(b[0].commands()[2], ["echo", "# not a comment"]);
    assert_eq!(&b[0].mpao_commands()[2..], [vec!["stats", "l"], vec!["stats", "m"]]);
    assert_eq!((b[1].marker.as_deref(), b[1].is_commands()), (None, true), "text between: the comment marks nothing");
    assert!(!b[2].is_commands());
}
