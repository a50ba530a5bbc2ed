//! The documentation as a reader meets it: every `cservo` command of `README.md` and of the
//! guide (`docs/*.md`) runs with the built binary from an empty folder, every relative link and
//! image resolves, and every figure shown from `docs/results/` is one the main job copies there.
//! The markers are described in `docs/README.md` ("Every documented command is checked").

use std::collections::{BTreeSet, HashMap};
use std::path::{Component, Path, PathBuf};
use std::process::Command;

const ILLUSTRATION: &str = "<!-- docs-test: illustration -->";
const SHORT: &str = "<!-- docs-test: short ";

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// README.md and the guide's pages, relative to the repository's root.
fn pages() -> Vec<PathBuf> {
    let mut pages = vec![PathBuf::from("README.md")];
    let mut guide: Vec<PathBuf> = std::fs::read_dir(root().join("docs"))
        .expect("docs/")
        .map(|entry| entry.expect("docs/ entry").path())
        .filter(|path| path.extension().is_some_and(|ext| ext == "md"))
        .map(|path| PathBuf::from("docs").join(path.file_name().expect("file name")))
        .collect();
    guide.sort();
    pages.extend(guide);
    pages
}

fn read(page: &Path) -> String {
    std::fs::read_to_string(root().join(page)).unwrap_or_else(|e| panic!("{}: {e}", page.display()))
}

/// A fenced block of a page: its info string, its lines, the marker line before it, its line.
struct Block {
    info: String,
    lines: Vec<String>,
    marker: Option<String>,
    line: usize,
}

fn blocks(text: &str) -> Vec<Block> {
    let mut blocks = Vec::new();
    let mut open: Option<Block> = None;
    let mut previous = "";
    for (k, line) in text.lines().enumerate() {
        let trimmed = line.trim_start();
        match open.as_mut() {
            Some(_) if trimmed.starts_with("```") => blocks.extend(open.take()),
            Some(block) => block.lines.push(line.to_string()),
            None if trimmed.starts_with("```") => {
                let marker = previous.trim().starts_with("<!-- docs-test:").then(|| previous.trim().to_string());
                open = Some(Block { info: trimmed[3..].trim().to_string(), lines: Vec::new(), marker, line: k + 1 });
            }
            None => {}
        }
        previous = line;
    }
    assert!(open.is_none(), "a fenced block is not closed");
    blocks
}

/// Splits a command line into words as a shell would for a plain command: quotes and
/// backslashes; refuses what only a shell can do (pipes, lists, redirections, expansions).
fn words(command: &str) -> Result<Vec<String>, String> {
    let mut words = Vec::new();
    let mut word: Option<String> = None;
    let mut chars = command.chars();
    while let Some(c) = chars.next() {
        match c {
            '\'' => {
                let w = word.get_or_insert_with(String::new);
                loop {
                    match chars.next() {
                        Some('\'') => break,
                        Some(c) => w.push(c),
                        None => return Err("an unclosed ' quote".into()),
                    }
                }
            }
            '"' => {
                let w = word.get_or_insert_with(String::new);
                loop {
                    match chars.next() {
                        Some('"') => break,
                        Some('$') | Some('`') => return Err("an expansion inside \" quotes".into()),
                        Some(c) => w.push(c),
                        None => return Err("an unclosed \" quote".into()),
                    }
                }
            }
            '\\' => word.get_or_insert_with(String::new).extend(chars.next()),
            c if c.is_whitespace() => words.extend(word.take()),
            '|' | '&' | ';' | '<' | '>' | '$' | '`' | '*' | '?' | '(' | ')' => {
                return Err(format!("`{c}`: not a plain command; mark the block `{ILLUSTRATION}`"))
            }
            c => word.get_or_insert_with(String::new).push(c),
        }
    }
    words.extend(word);
    Ok(words)
}

/// The command lines of a shell block: continuation lines joined, comments dropped.
fn command_lines(block: &Block) -> Vec<String> {
    let mut lines = Vec::new();
    let mut current = String::new();
    for line in &block.lines {
        let line = match line.find(" #") {
            Some(at) => &line[..at],
            None if line.trim_start().starts_with('#') => "",
            None => line.as_str(),
        };
        match line.trim_end().strip_suffix('\\') {
            Some(head) => current.push_str(head),
            None => {
                current.push_str(line);
                lines.push(std::mem::take(&mut current).trim().to_string());
            }
        }
    }
    lines.push(current.trim().to_string());
    lines.retain(|line| !line.is_empty());
    lines
}

/// `short SUBCOMMAND --flag value …; SUBCOMMAND …`: the flags and values per subcommand.
fn short_settings(marker: &str) -> HashMap<String, Vec<(String, String)>> {
    let body =
        marker.strip_prefix(SHORT).and_then(|m| m.strip_suffix("-->")).unwrap_or_else(|| panic!("marker {marker}"));
    let mut settings = HashMap::new();
    for part in body.split(';').map(str::trim).filter(|p| !p.is_empty()) {
        let mut tokens = part.split_whitespace();
        let subcommand = tokens.next().expect("a subcommand").to_string();
        let rest: Vec<&str> = tokens.collect();
        assert!(
            rest.len().is_multiple_of(2) && rest.chunks(2).all(|p| p[0].starts_with("--")),
            "{marker}: --flag value pairs"
        );
        let pairs = rest.chunks(2).map(|p| (p[0].to_string(), p[1].to_string())).collect();
        settings.insert(subcommand, pairs);
    }
    settings
}

/// Each `--flag value` of the short setting replaces that flag's value, or is added.
fn shortened(mut args: Vec<String>, pairs: &[(String, String)]) -> Vec<String> {
    for (flag, value) in pairs {
        match args.iter().position(|a| a == flag) {
            Some(at) if at + 1 < args.len() => args[at + 1] = value.clone(),
            _ => match args.iter().position(|a| a.starts_with(&format!("{flag}="))) {
                Some(at) => args[at] = format!("{flag}={value}"),
                None => args.extend([flag.clone(), value.clone()]),
            },
        }
    }
    args
}

/// The runnable commands of every page: (page, block line, block's commands as argument lists).
fn documented_commands() -> Vec<(PathBuf, usize, Vec<Vec<String>>)> {
    let mut found = Vec::new();
    for page in pages() {
        for block in blocks(&read(&page)) {
            let language = block.info.split_whitespace().next().unwrap_or("");
            if !matches!(language, "sh" | "bash") || block.marker.as_deref() == Some(ILLUSTRATION) {
                continue;
            }
            let short = match block.marker.as_deref() {
                Some(marker) if marker.starts_with(SHORT) => short_settings(marker),
                Some(marker) => panic!("{}:{}: unknown marker {marker}", page.display(), block.line),
                None => HashMap::new(),
            };
            let mut commands = Vec::new();
            for line in command_lines(&block).iter().filter(|l| l.starts_with("cservo ")) {
                let words = words(line).unwrap_or_else(|e| panic!("{}:{}: {line}: {e}", page.display(), block.line));
                let args = words[1..].to_vec();
                let pairs = short.get(&args[0]).map(Vec::as_slice).unwrap_or(&[]);
                commands.push(shortened(args, pairs));
            }
            if !commands.is_empty() {
                found.push((page.clone(), block.line, commands));
            }
        }
    }
    found
}

#[test]
fn every_documented_cservo_command_runs_from_an_empty_folder() {
    let commands = documented_commands();
    assert!(commands.len() >= 8, "found only {} blocks of cservo commands", commands.len());
    for (page, line, block) in commands {
        let name = format!("{}-{line}", page.display()).replace(['/', '.'], "_");
        let dir = std::env::temp_dir().join(format!("cservo-docs-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).expect("temp dir");
        // The commands are written for the repository's root: its data/ is all they may use.
        std::os::unix::fs::symlink(root().join("data"), dir.join("data")).expect("link data/");
        for args in block {
            println!("{}:{line}: cservo {}", page.display(), args.join(" "));
            let output =
                Command::new(env!("CARGO_BIN_EXE_cservo")).args(&args).current_dir(&dir).output().expect("cservo runs");
            assert!(
                output.status.success(),
                "{}:{line}: cservo {} exited {:?}: {}",
                page.display(),
                args.join(" "),
                output.status.code(),
                String::from_utf8_lossy(&output.stderr)
            );
        }
        std::fs::remove_dir_all(&dir).expect("clean");
    }
}

/// The text of a page outside fenced blocks, with inline code spans blanked.
fn prose(text: &str) -> Vec<(usize, String)> {
    let mut in_block = false;
    let mut lines = Vec::new();
    for (k, line) in text.lines().enumerate() {
        if line.trim_start().starts_with("```") {
            in_block = !in_block;
            continue;
        }
        if !in_block {
            let mut kept = String::new();
            for (i, part) in line.split('`').enumerate() {
                kept.push_str(if i.is_multiple_of(2) { part } else { " " });
            }
            lines.push((k + 1, kept));
        }
    }
    lines
}

/// `[text](target)` and `![alt](target)` of a page: (line, target, is an image).
fn links(text: &str) -> Vec<(usize, String, bool)> {
    let mut links = Vec::new();
    for (line, prose) in prose(text) {
        let mut rest = prose.as_str();
        while let Some(at) = rest.find("](") {
            let image = rest[..at].rfind('[').is_some_and(|open| rest[..open].ends_with('!'));
            let tail = &rest[at + 2..];
            let end = tail.find(')').unwrap_or(tail.len());
            links.push((line, tail[..end].trim().to_string(), image));
            rest = &tail[end..];
        }
    }
    links
}

/// GitHub's anchors of a page's headings (lower case, punctuation dropped, spaces to hyphens,
/// a repeated heading numbered).
fn anchors(text: &str) -> BTreeSet<String> {
    let mut seen: HashMap<String, usize> = HashMap::new();
    let mut anchors = BTreeSet::new();
    let mut in_block = false;
    for line in text.lines() {
        if line.trim_start().starts_with("```") {
            in_block = !in_block;
        }
        let heading = line.trim_start_matches('#');
        if in_block || heading.len() == line.len() || !heading.starts_with(' ') {
            continue;
        }
        let slug: String = heading
            .trim()
            .to_lowercase()
            .chars()
            .filter(|c| c.is_alphanumeric() || *c == ' ' || *c == '-' || *c == '_')
            .map(|c| if c == ' ' { '-' } else { c })
            .collect();
        let count = seen.entry(slug.clone()).or_insert(0);
        anchors.insert(if *count == 0 { slug.clone() } else { format!("{slug}-{count}") });
        *count += 1;
    }
    anchors
}

/// `base/target` without `.` and `..`, relative to the repository's root.
fn resolve(base: &Path, target: &str) -> PathBuf {
    let mut path = PathBuf::new();
    for component in base.join(target).components() {
        match component {
            Component::ParentDir => assert!(path.pop(), "{target} leaves the repository"),
            Component::CurDir => {}
            other => path.push(other),
        }
    }
    path
}

#[test]
fn every_relative_link_and_image_resolves() {
    let mut checked = 0;
    for page in pages() {
        let text = read(&page);
        let base = page.parent().expect("a page's folder").to_path_buf();
        for (line, target, _) in links(&text) {
            if target.contains("://") || target.starts_with("mailto:") {
                continue;
            }
            let (file, fragment) = target.split_once('#').map_or((target.as_str(), None), |(f, a)| (f, Some(a)));
            let path = if file.is_empty() { page.clone() } else { resolve(&base, file) };
            assert!(
                root().join(&path).exists(),
                "{}:{line}: {target}: {} does not exist",
                page.display(),
                path.display()
            );
            if let Some(fragment) = fragment.filter(|_| path.extension().is_some_and(|e| e == "md")) {
                let anchors = anchors(&read(&path));
                assert!(
                    anchors.contains(fragment),
                    "{}:{line}: {target}: no heading #{fragment} in {}",
                    page.display(),
                    path.display()
                );
            }
            checked += 1;
        }
    }
    assert!(checked > 40, "only {checked} links found");
}

#[test]
fn every_figure_shown_from_docs_results_is_written_by_the_main_job() {
    let script = std::fs::read_to_string(root().join("scripts/run-experiment.sh")).expect("scripts/run-experiment.sh");
    // The folders the script writes under out/ (its `--out` arguments, the loop's too).
    let loop_words: Vec<&str> = script
        .lines()
        .find_map(|l| l.trim().strip_prefix("for scenario in"))
        .map(|l| l.trim_end_matches("; do").split_whitespace().collect())
        .unwrap_or_default();
    let mut outs = BTreeSet::new();
    for line in script.lines() {
        let tokens: Vec<&str> = line.split_whitespace().collect();
        for pair in tokens.windows(2).filter(|p| p[0] == "--out") {
            let out = pair[1].trim_matches('"');
            if out.contains("$scenario") {
                outs.extend(loop_words.iter().map(|w| out.replace("$scenario", w)));
            } else {
                outs.insert(out.to_string());
            }
        }
    }
    // `figure SOURCE NAME`: out/SOURCE copied to docs/results/NAME.
    let mut copied = BTreeSet::new();
    for line in script.lines().filter(|l| l.starts_with("figure ")) {
        let tokens: Vec<&str> = line.split_whitespace().collect();
        assert_eq!(tokens.len(), 3, "{line}");
        let source = tokens[1].trim_matches('"');
        if !source.starts_with('$') {
            let under_out =
                |out: &String| out.strip_prefix("out/").is_some_and(|o| source.starts_with(&format!("{o}/")));
            assert!(outs.iter().any(under_out), "{line}: not under an --out of the script ({outs:?})");
        }
        copied.insert(PathBuf::from("docs/results").join(tokens[2]));
    }
    let mut shown = 0;
    for page in pages() {
        let base = page.parent().expect("a page's folder").to_path_buf();
        for (line, target, image) in links(&read(&page)) {
            let path = resolve(&base, &target);
            if image && path.starts_with("docs/results") {
                assert!(
                    copied.contains(&path),
                    "{}:{line}: {} is not copied by scripts/run-experiment.sh",
                    page.display(),
                    path.display()
                );
                shown += 1;
            }
        }
    }
    assert!(shown > 0 && copied.len() >= 20, "{shown} figures shown, {} copied", copied.len());
}
