//! The library's texts name settings, not command-line flags: a message from `splashlab::...`
//! reaches Python, a sweep's case log and the reports as well as the console, and only a command
//! knows its flags (`commands::naming_flags_in` turns a setting into its flag there). This scans
//! every string literal in `src/` outside the commands, `main.rs` and `cli.rs` (and outside test
//! modules) for a `--flag`.

use std::path::{Path, PathBuf};

/// Files whose literals are other programs' command lines: `sbatch`'s flags.
const OTHER_PROGRAMS: &[&str] = &["src/sweep/slurm.rs"];
/// Other programs' flags a message may name (`sbatch --array=0-9`).
const OTHER_PROGRAMS_FLAGS: &[&str] = &["--array"];

/// The subcommands: a literal naming one before the flag is a whole command line shown to the
/// reader (`as simulate --render side does`), not a hint that assumes one.
const SUBCOMMANDS: &[&str] = &[
    "numbers",
    "info",
    "convert",
    "analyze",
    "batch",
    "synth",
    "check",
    "simulate",
    "onset",
    "sweep",
    "calibrate",
    "compare",
    "tradeoff",
    "demo",
];

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for entry in std::fs::read_dir(dir).unwrap().flatten() {
        let p = entry.path();
        if p.is_dir() {
            rust_files(&p, out);
        } else if p.extension().is_some_and(|e| e == "rs") {
            out.push(p);
        }
    }
}

/// The string literals of Rust source before its first `#[cfg(test)]`, with their first line.
fn string_literals(source: &str) -> Vec<(usize, String)> {
    let code = source.split("#[cfg(test)]").next().unwrap_or("");
    let chars: Vec<char> = code.chars().collect();
    let (mut i, mut line, mut out) = (0, 1, vec![]);
    while i < chars.len() {
        let c = chars[i];
        if c == '\n' {
            line += 1;
        }
        if c == '/' && chars.get(i + 1) == Some(&'/') {
            while i < chars.len() && chars[i] != '\n' {
                i += 1;
            }
            continue;
        }
        if c == '\'' && chars.get(i + 2) == Some(&'\'') {
            i += 3; // a char literal such as '"'
            continue;
        }
        if c == '\'' && chars.get(i + 1) == Some(&'\\') && chars.get(i + 3) == Some(&'\'') {
            i += 4; // an escaped one such as '\"'
            continue;
        }
        let raw_hashes = if c == 'r' && matches!(chars.get(i + 1), Some('"') | Some('#')) {
            let n = chars[i + 1..].iter().take_while(|&&h| h == '#').count();
            (chars.get(i + 1 + n) == Some(&'"')).then_some(n)
        } else {
            None
        };
        if c == '"' || raw_hashes.is_some() {
            let hashes = raw_hashes.unwrap_or(0);
            i += if raw_hashes.is_some() { 2 + hashes } else { 1 };
            let (start, mut text) = (line, String::new());
            while i < chars.len() {
                let d = chars[i];
                if raw_hashes.is_none() && d == '\\' {
                    text.push(d);
                    if chars.get(i + 1) == Some(&'\n') {
                        line += 1;
                    }
                    text.push(*chars.get(i + 1).unwrap_or(&' '));
                    i += 2;
                    continue;
                }
                if d == '"' && chars[i + 1..].iter().take(hashes).filter(|&&h| h == '#').count() == hashes {
                    i += 1 + hashes;
                    break;
                }
                if d == '\n' {
                    line += 1;
                }
                text.push(d);
                i += 1;
            }
            out.push((start, text));
            continue;
        }
        i += 1;
    }
    out
}

/// The `--flag`s a literal names outside a whole command line.
fn flag_hints(text: &str) -> Vec<String> {
    let mut found = vec![];
    for (at, _) in text.match_indices("--") {
        let rest = &text[at + 2..];
        let name: String = rest.chars().take_while(|c| c.is_ascii_lowercase() || *c == '-').collect();
        if name.is_empty() || !rest.starts_with(|c: char| c.is_ascii_lowercase()) {
            continue;
        }
        let before = &text[..at];
        let in_command_line = SUBCOMMANDS.iter().any(|s| before.contains(&format!("{s} ")));
        if !in_command_line && !OTHER_PROGRAMS_FLAGS.contains(&format!("--{name}").as_str()) {
            found.push(format!("--{name}"));
        }
    }
    found
}

#[test]
fn the_scanner_finds_flags_in_literals_and_not_in_comments() {
    let src = "// give --out\nlet a = \"give --allow-huge\";\nlet b = r#\"x --set y\"#;\nlet c = \"as \\\n simulate --render side\";\nlet d = '\"';\nlet e = \"a -- b, -1\";\n#[cfg(test)]\nlet f = \"--fps\";\n";
    let hints: Vec<(usize, Vec<String>)> = string_literals(src)
        .into_iter()
        .map(|(l, t)| (l, flag_hints(&t)))
        .filter(|(_, h)| !h.is_empty())
        .collect();
    assert_eq!(hints, [(2, vec!["--allow-huge".to_string()]), (3, vec!["--set".to_string()])]);
}

#[test]
fn library_messages_name_settings_not_flags() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut files = vec![];
    rust_files(&root.join("src"), &mut files);
    files.sort();
    let mut hints = vec![];
    for f in &files {
        let rel = f.strip_prefix(root).unwrap().to_string_lossy().replace('\\', "/");
        if rel.starts_with("src/commands/")
            || rel == "src/main.rs"
            || rel == "src/cli.rs"
            || OTHER_PROGRAMS.contains(&rel.as_str())
        {
            continue;
        }
        for (line, text) in string_literals(&std::fs::read_to_string(f).unwrap()) {
            for flag in flag_hints(&text) {
                hints.push(format!("{rel}:{line}: {flag} in {text:?}"));
            }
        }
    }
    assert!(files.len() > 50, "src/ has {} files: the scan did not find the sources", files.len());
    assert!(hints.is_empty(), "library texts that name flags:\n{}", hints.join("\n"));
}
