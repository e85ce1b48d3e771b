//! Every relative link in the repository's Markdown resolves.
//!
//! The manual is README.md and the pages under `docs/`, with the design notes beside the
//! crates (`model/ROBOTICS.md`, `controller/FUZZY.md`, `optimizer/swarm/SWARM.md`) and the
//! examples' READMEs. This test reads every `*.md` file of the repository (outside `target/`
//! and hidden directories) and checks each inline link and image, `[text](target)`, and
//! each reference definition, `[label]: target`:
//! - the target's path, relative to the file (or to the repository root if it starts with
//!   `/`), names a file or directory that exists, inside the repository;
//! - a `#anchor` names a heading of the target Markdown file (of the file itself if the
//!   path is empty), by GitHub's rule: the heading's text in lower case, punctuation other
//!   than `-` and `_` dropped, spaces turned into `-`, and `-1`, `-2`, ... appended to
//!   repeats.
//!
//! Links to `http://`, `https://` and `mailto:` are not checked. Fenced code blocks and
//! inline code spans are not read for links. The test uses the standard library only, so
//! it also runs compiled on its own:
//! `CARGO_MANIFEST_DIR=$PWD/tests rustc --edition 2021 --test tests/tests/docs_links.rs -o /tmp/docs_links && /tmp/docs_links`.

use std::collections::{BTreeMap, HashMap};
use std::fs;
use std::path::{Component, Path, PathBuf};

/// The repository root: the parent of this crate's directory.
fn repo_root() -> PathBuf {
    let manifest = Path::new(env!("CARGO_MANIFEST_DIR"));
    manifest.parent().unwrap_or(manifest).to_path_buf()
}

/// Every `*.md` file under `dir`, skipping `target/` and hidden directories.
fn markdown_files(dir: &Path, out: &mut Vec<PathBuf>) -> std::io::Result<()> {
    for entry in fs::read_dir(dir)? {
        let entry = entry?;
        let path = entry.path();
        let name = entry.file_name();
        let name = name.to_string_lossy();
        let kind = entry.file_type()?;
        if kind.is_dir() {
            if name.starts_with('.') || name == "target" {
                continue;
            }
            markdown_files(&path, out)?;
        } else if kind.is_file() && name.ends_with(".md") {
            out.push(path);
        }
    }
    Ok(())
}

/// A fence opener or closer: three or more backticks or tildes, at most three spaces in.
fn fence(line: &str) -> Option<(char, usize)> {
    let indent = line.len() - line.trim_start_matches(' ').len();
    if indent > 3 {
        return None;
    }
    let rest = &line[indent..];
    let c = rest.chars().next()?;
    if c != '`' && c != '~' {
        return None;
    }
    let n = rest.chars().take_while(|&x| x == c).count();
    (n >= 3).then_some((c, n))
}

/// The lines of `text` outside fenced code blocks, with their 1-based numbers.
fn prose_lines(text: &str) -> Vec<(usize, &str)> {
    let mut out = Vec::new();
    let mut open: Option<(char, usize)> = None;
    for (i, line) in text.lines().enumerate() {
        match (open, fence(line)) {
            (None, Some(f)) => open = Some(f),
            (None, None) => out.push((i + 1, line)),
            // A closing fence: the opener's character, at least as long, nothing after it.
            (Some((c, n)), Some((c2, n2)))
                if c == c2 && n2 >= n && line.trim().chars().all(|x| x == c) =>
            {
                open = None;
            }
            (Some(_), _) => {}
        }
    }
    out
}

/// `line` with its inline code spans blanked out (a run of N backticks up to the next run
/// of exactly N). An unclosed run is left as it is.
fn strip_code_spans(line: &str) -> String {
    let chars: Vec<char> = line.chars().collect();
    let mut out = String::with_capacity(line.len());
    let mut i = 0;
    while i < chars.len() {
        if chars[i] != '`' {
            out.push(chars[i]);
            i += 1;
            continue;
        }
        let n = chars[i..].iter().take_while(|&&c| c == '`').count();
        let mut j = i + n;
        let mut close = None;
        while j < chars.len() {
            if chars[j] == '`' {
                let m = chars[j..].iter().take_while(|&&c| c == '`').count();
                if m == n {
                    close = Some(j);
                    break;
                }
                j += m;
            } else {
                j += 1;
            }
        }
        match close {
            Some(j) => {
                out.push_str(&" ".repeat(j + n - i));
                i = j + n;
            }
            None => {
                out.extend(&chars[i..i + n]);
                i += n;
            }
        }
    }
    out
}

/// The link targets of one line of prose (code spans already removed): `](target)` of
/// inline links and images, and `[label]: target` of reference definitions.
fn link_targets(line: &str) -> Vec<String> {
    let mut out = Vec::new();
    let trimmed = line.trim_start();
    if trimmed.starts_with('[') {
        if let Some(end) = trimmed.find("]:") {
            let target = trimmed[end + 2..].split_whitespace().next().unwrap_or("");
            if !target.is_empty() {
                out.push(
                    target
                        .trim_start_matches('<')
                        .trim_end_matches('>')
                        .to_string(),
                );
            }
        }
    }
    let chars: Vec<char> = line.chars().collect();
    let mut i = 0;
    while i + 1 < chars.len() {
        if chars[i] == ']' && chars[i + 1] == '(' {
            // The destination runs to the matching ')', parentheses balanced.
            let mut depth = 0usize;
            let mut j = i + 2;
            let mut dest = String::new();
            while j < chars.len() {
                let c = chars[j];
                if c == '(' {
                    depth += 1;
                } else if c == ')' {
                    if depth == 0 {
                        break;
                    }
                    depth -= 1;
                }
                dest.push(c);
                j += 1;
            }
            let dest = dest.trim();
            let dest = if let Some(inner) = dest.strip_prefix('<') {
                inner.split('>').next().unwrap_or("")
            } else {
                // A title may follow the destination: `(path "title")`.
                dest.split_whitespace().next().unwrap_or("")
            };
            if !dest.is_empty() {
                out.push(dest.to_string());
            }
            i = j;
        } else {
            i += 1;
        }
    }
    out
}

/// GitHub's anchor for a heading's text: lower case, punctuation other than `-` and `_`
/// dropped, each space turned into `-`. Markdown links in the heading count by their text.
fn slug(heading: &str) -> String {
    let text = strip_code_spans_keep_text(heading);
    let mut out = String::new();
    for c in text.chars() {
        if c.is_alphanumeric() || c == '-' || c == '_' {
            out.extend(c.to_lowercase());
        } else if c == ' ' {
            out.push('-');
        }
    }
    out
}

/// A heading's visible text: code spans keep their content, `[text](target)` keeps `text`.
fn strip_code_spans_keep_text(heading: &str) -> String {
    let mut out = String::new();
    let mut rest = heading;
    while let Some(start) = rest.find("](") {
        let close = rest[start + 2..].find(')').map(|k| start + 2 + k);
        match close {
            Some(close) => {
                out.push_str(&rest[..start]);
                rest = &rest[close + 1..];
            }
            None => break,
        }
    }
    out.push_str(rest);
    out.replace('`', "")
}

/// The anchors of a Markdown text's headings (ATX `#` headings and setext headings), with
/// GitHub's `-1`, `-2`, ... for repeats.
fn anchors(text: &str) -> Vec<String> {
    let mut seen: HashMap<String, usize> = HashMap::new();
    let mut out = Vec::new();
    let mut add = |heading: &str| {
        let base = slug(heading);
        let n = seen.entry(base.clone()).or_insert(0);
        out.push(if *n == 0 {
            base.clone()
        } else {
            format!("{base}-{n}")
        });
        *n += 1;
    };
    let lines = prose_lines(text);
    let mut previous: Option<(usize, &str)> = None;
    for &(number, line) in &lines {
        let t = line.trim();
        let hashes = t.chars().take_while(|&c| c == '#').count();
        let indent = line.len() - line.trim_start_matches(' ').len();
        if indent <= 3
            && (1..=6).contains(&hashes)
            && (t.len() == hashes || t[hashes..].starts_with(' '))
        {
            // Closing hashes are not part of the heading.
            let body = t[hashes..].trim().trim_end_matches('#').trim_end();
            add(body);
            previous = None;
            continue;
        }
        let underline =
            !t.is_empty() && (t.chars().all(|c| c == '=') || t.chars().all(|c| c == '-'));
        if let Some((prev_number, prev)) = previous {
            let p = prev.trim();
            let paragraph = !p.is_empty()
                && !p.starts_with(['-', '*', '+', '>', '|'])
                && !p.chars().next().is_some_and(|c| c.is_ascii_digit());
            if underline && prev_number + 1 == number && paragraph && indent <= 3 {
                add(p);
                previous = None;
                continue;
            }
        }
        previous = Some((number, line));
    }
    out
}

/// `path` with `.` and `..` resolved lexically; `None` if it climbs above its start.
fn normalise(path: &Path) -> Option<PathBuf> {
    let mut out = PathBuf::new();
    for part in path.components() {
        match part {
            Component::CurDir => {}
            Component::ParentDir => {
                if !out.pop() {
                    return None;
                }
            }
            other => out.push(other),
        }
    }
    Some(out)
}

/// `%XX` escapes decoded (as in `my%20file.md`).
fn percent_decode(s: &str) -> String {
    let bytes = s.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        if bytes[i] == b'%' && i + 2 < bytes.len() {
            let hex = std::str::from_utf8(&bytes[i + 1..i + 3]).ok();
            if let Some(v) = hex.and_then(|h| u8::from_str_radix(h, 16).ok()) {
                out.push(v);
                i += 3;
                continue;
            }
        }
        out.push(bytes[i]);
        i += 1;
    }
    String::from_utf8_lossy(&out).into_owned()
}

/// Whether a link leaves the repository's files: a web address or a mail address.
fn external(target: &str) -> bool {
    let lower = target.to_ascii_lowercase();
    lower.starts_with("http://") || lower.starts_with("https://") || lower.starts_with("mailto:")
}

/// What one Markdown file's links get wrong, as `file:line: link: why` lines. `cache`
/// holds the anchors of each Markdown file read so far.
fn check_file(
    root: &Path,
    file: &Path,
    cache: &mut BTreeMap<PathBuf, Vec<String>>,
) -> (usize, Vec<String>) {
    let shown = file
        .strip_prefix(root)
        .unwrap_or(file)
        .display()
        .to_string();
    let text = match fs::read_to_string(file) {
        Ok(t) => t,
        Err(e) => return (0, vec![format!("{shown}: cannot read: {e}")]),
    };
    let dir = file.parent().unwrap_or(root);
    let mut checked = 0;
    let mut problems = Vec::new();
    for (number, line) in prose_lines(&text) {
        for target in link_targets(&strip_code_spans(line)) {
            if external(&target) {
                continue;
            }
            checked += 1;
            let (path_part, anchor) = match target.split_once('#') {
                Some((p, a)) => (p, Some(a)),
                None => (target.as_str(), None),
            };
            let path_part = percent_decode(path_part.split('?').next().unwrap_or(""));
            let resolved = if path_part.is_empty() {
                file.to_path_buf()
            } else if let Some(from_root) = path_part.strip_prefix('/') {
                root.join(from_root)
            } else {
                dir.join(&path_part)
            };
            let Some(resolved) = normalise(&resolved) else {
                problems.push(format!(
                    "{shown}:{number}: {target}: climbs out of the file system"
                ));
                continue;
            };
            if !resolved.starts_with(root) {
                problems.push(format!(
                    "{shown}:{number}: {target}: points outside the repository"
                ));
                continue;
            }
            if !resolved.exists() {
                problems.push(format!(
                    "{shown}:{number}: {target}: no such file or directory"
                ));
                continue;
            }
            let Some(anchor) = anchor else { continue };
            if resolved.extension().and_then(|e| e.to_str()) != Some("md") {
                // Anchors into code (`#L10`) or other files are GitHub's, not headings.
                continue;
            }
            let known = cache.entry(resolved.clone()).or_insert_with(|| {
                fs::read_to_string(&resolved)
                    .map(|t| anchors(&t))
                    .unwrap_or_default()
            });
            if !known.iter().any(|a| a == anchor) {
                let target_shown = resolved.strip_prefix(root).unwrap_or(&resolved).display();
                problems.push(format!("{shown}:{number}: {target}: no heading with anchor #{anchor} in {target_shown}"));
            }
        }
    }
    (checked, problems)
}

#[test]
fn every_relative_link_in_the_markdown_resolves() {
    let root = repo_root();
    let mut files = Vec::new();
    markdown_files(&root, &mut files).expect("list the repository's Markdown files");
    files.sort();
    assert!(
        files.iter().any(|f| f == &root.join("README.md")),
        "README.md not found under {}",
        root.display()
    );
    let mut cache = BTreeMap::new();
    let mut checked = 0;
    let mut problems = Vec::new();
    for file in &files {
        let (n, p) = check_file(&root, file, &mut cache);
        checked += n;
        problems.extend(p);
    }
    assert!(
        checked > 0,
        "no relative link found in {} Markdown files: is the parser broken?",
        files.len()
    );
    assert!(
        problems.is_empty(),
        "{} broken link(s) in the Markdown ({checked} relative links in {} files checked):\n{}",
        problems.len(),
        files.len(),
        problems.join("\n")
    );
}

#[test]
fn anchors_follow_githubs_rule() {
    assert_eq!(slug("The report"), "the-report");
    assert_eq!(
        slug("The built-in arms' physics"),
        "the-built-in-arms-physics"
    );
    assert_eq!(
        slug("Several machines: `cosim host` and `cosim run --connect`"),
        "several-machines-cosim-host-and-cosim-run---connect"
    );
    assert_eq!(
        slug("Search bounds (`[study.bounds]`)"),
        "search-bounds-studybounds"
    );
    assert_eq!(
        slug("`cosim bench`: ensemble against in-process"),
        "cosim-bench-ensemble-against-in-process"
    );
    assert_eq!(slug("Fuzzy PID (§2.3.2)"), "fuzzy-pid-232");
    assert_eq!(slug("snake_case stays"), "snake_case-stays");
    assert_eq!(slug("A [linked](x.md) word"), "a-linked-word");
    let text = "# Title\n\n## Part\n\n```\n# not a heading\n```\n\n## Part\n\nSetext\n------\n";
    assert_eq!(anchors(text), ["title", "part", "part-1", "setext"]);
}

#[test]
fn links_are_found_outside_code_only() {
    let line = strip_code_spans(
        "See [a](a.md#x), `[b](b.md)` and ![c](img/c.png \"C\") or [d](https://d).",
    );
    assert_eq!(link_targets(&line), ["a.md#x", "img/c.png", "https://d"]);
    assert_eq!(link_targets("[ref]: ../x.md#y"), ["../x.md#y"]);
    assert_eq!(
        link_targets("text [`Chain`] and [f64; 3] (no link)"),
        Vec::<String>::new()
    );
    let text = "a [x](x.md)\n```sh\n[y](y.md)\n```\nb\n";
    assert_eq!(prose_lines(text).len(), 2);
    assert_eq!(percent_decode("my%20file.md"), "my file.md");
    assert!(external("HTTPS://zenoh.io") && external("mailto:a@b") && !external("docs/x.md"));
}
