//! The book's command blocks: the fenced code blocks of README.md and docs/**/*.md, the marker
//! comment before each (`<!-- run by FILE -->` or `<!-- not run: why -->`), and the command lines
//! in them, split as a shell splits them. Shared by `tests/it/book.rs` (which runs the blocks marked
//! for it) and the CLI's unit test (which parses every `mpao` command with the real parser).

use std::path::{Path, PathBuf};

/// Code blocks whose lines are commands or code a reader would copy (what must carry a marker).
pub const COMMAND_LANGS: [&str; 5] = ["sh", "bash", "shell", "console", "python"];

#[derive(Debug)]
pub struct Block {
    pub file: PathBuf,
    /// 1-based line of the opening fence.
    pub line: usize,
    pub lang: String,
    /// The HTML comment right before the fence, trimmed, without `<!--` and `-->`.
    pub marker: Option<String>,
    pub text: String,
}

/// README.md and every Markdown file under docs/, sorted.
pub fn markdown_files(root: &Path) -> Vec<PathBuf> {
    let docs = mpao::io::files_below(&root.join("docs"));
    let mut out: Vec<PathBuf> = docs.into_iter().filter(|p| p.extension().is_some_and(|x| x == "md")).collect();
    out.push(root.join("README.md"));
    out.sort();
    out
}

/// The fenced code blocks of one Markdown file.
pub fn blocks(file: &Path) -> Vec<Block> {
    use pulldown_cmark::{CodeBlockKind, Event, Parser, Tag, TagEnd};
    let text = std::fs::read_to_string(file).unwrap_or_else(|e| panic!("{}: {e}", file.display()));
    let mut out = Vec::new();
    let mut marker: Option<String> = None;
    let mut open: Option<Block> = None;
    for (event, range) in Parser::new(&text).into_offset_iter() {
        match event {
            Event::Html(h) if open.is_none() => {
                let h = h.trim();
                marker = h.strip_prefix("<!--").and_then(|r| r.strip_suffix("-->")).map(|m| m.trim().to_string());
            }
            Event::Start(Tag::CodeBlock(CodeBlockKind::Fenced(info))) => {
                let line = text[..range.start].matches('\n').count() + 1;
                let lang = info.split([',', ' ']).next().unwrap_or("").to_string();
                open = Some(Block { file: file.to_path_buf(), line, lang, marker: marker.take(), text: String::new() });
            }
            Event::Text(t) if open.is_some() => open.as_mut().unwrap().text.push_str(&t),
            Event::End(TagEnd::CodeBlock) => out.extend(open.take()),
            // Anything else between a comment and a fence: the comment marks nothing.
            Event::Start(_) | Event::Text(_) => marker = None,
            _ => {}
        }
    }
    out
}

impl Block {
    pub fn is_commands(&self) -> bool {
        COMMAND_LANGS.contains(&self.lang.as_str())
    }

    /// `run by tests/it/book.rs` → `tests/it/book.rs`.
    pub fn run_by(&self) -> Option<&str> {
        self.marker.as_deref()?.strip_prefix("run by ").map(str::trim)
    }

    /// Why it is not run, if so marked.
    pub fn not_run(&self) -> Option<&str> {
        self.marker.as_deref()?.strip_prefix("not run:").map(str::trim).filter(|w| !w.is_empty())
    }

    /// Where it is, for messages.
    pub fn at(&self) -> String {
        format!("{}:{}", self.file.display(), self.line)
    }

    /// A shell block's commands, each as its words: `\` continuations joined, `# comments`
    /// dropped, `&&`, `||`, `|` and `;` separating commands, leading `VAR=value` assignments
    /// dropped, split with shell quoting.
    pub fn commands(&self) -> Vec<Vec<String>> {
        let joined = self.text.replace("\\\n", " ");
        joined
            .lines()
            .map(strip_comment)
            .filter(|l| !l.trim().is_empty())
            .flat_map(|l| {
                let words = shlex::split(l).unwrap_or_else(|| panic!("{}: unbalanced quotes in: {l}", self.at()));
                // `a && b`, `a; b`, `a | b`: one command each.
                let mut commands = vec![Vec::new()];
                for w in words {
                    match w.as_str() {
                        "&&" | "||" | "|" | ";" => commands.push(Vec::new()),
                        _ => match w.strip_suffix(';') {
                            Some(head) => {
                                commands.last_mut().unwrap().push(head.to_string());
                                commands.push(Vec::new());
                            }
                            None => commands.last_mut().unwrap().push(w),
                        },
                    }
                }
                commands
            })
            .map(|words| {
                let first = words.iter().position(|w| !is_assignment(w)).unwrap_or(words.len());
                words[first..].to_vec()
            })
            .filter(|w| !w.is_empty())
            .collect()
    }

    /// The `mpao` commands among `commands()`, as mpao's arguments (without the program):
    /// `mpao ARGS`, `target/release/mpao ARGS` and `cargo run --release -- ARGS`.
    pub fn mpao_commands(&self) -> Vec<Vec<String>> {
        self.commands()
            .into_iter()
            .filter_map(|w| {
                if w[0] == "mpao" || w[0].ends_with("/mpao") {
                    Some(w[1..].to_vec())
                } else if w[0] == "cargo" && w.get(1).is_some_and(|x| x == "run") {
                    w.iter().position(|x| x == "--").map(|k| w[k + 1..].to_vec())
                } else {
                    None
                }
            })
            .collect()
    }
}

fn is_assignment(w: &str) -> bool {
    w.split_once('=').is_some_and(|(k, _)| !k.is_empty() && k.chars().all(|c| c.is_ascii_alphanumeric() || c == '_'))
}

/// A line without its `# comment` (a `#` starting a word outside quotes).
fn strip_comment(line: &str) -> &str {
    let (mut single, mut double, mut prev) = (false, false, ' ');
    for (i, c) in line.char_indices() {
        match c {
            '\'' if !double => single = !single,
            '"' if !single => double = !double,
            '#' if !single && !double && prev.is_whitespace() => return &line[..i],
            _ => {}
        }
        prev = c;
    }
    line
}
