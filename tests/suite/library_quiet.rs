//! The library neither prints nor reads the environment: both belong to the command line
//! (`src/cli/`, `src/main.rs`), which builds typed options and says what the library returns.
//! Anything else in `src/` that calls `std::env::var` or `eprintln!` fails here.

use std::path::{Path, PathBuf};

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.is_dir() {
            rust_files(&path, out);
        } else if path.extension().is_some_and(|e| e == "rs") {
            out.push(path);
        }
    }
}

#[test]
fn only_the_command_line_reads_the_environment_or_writes_to_stderr() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut files = Vec::new();
    rust_files(&src, &mut files);
    files.sort();
    let library: Vec<&PathBuf> = files
        .iter()
        .filter(|f| !f.starts_with(src.join("cli")) && **f != src.join("main.rs"))
        .collect();
    // The walk sees the library (not only the command line).
    assert!(
        library.iter().any(|f| f.ends_with("speech/mod.rs")),
        "{library:?}"
    );
    let mut found = Vec::new();
    for file in library {
        let text = std::fs::read_to_string(file).unwrap();
        for (n, line) in text.lines().enumerate() {
            if ["std::env::var", "env::var(", "env::var_os(", "eprintln!"]
                .iter()
                .any(|p| line.contains(p))
            {
                found.push(format!(
                    "{}:{}: {}",
                    file.strip_prefix(&src).unwrap().display(),
                    n + 1,
                    line.trim()
                ));
            }
        }
    }
    assert!(found.is_empty(), "{}", found.join("\n"));
}

/// The speech room stays readable: no file of `src/speech/` over 600 lines.
#[test]
fn no_file_of_the_speech_stage_is_over_600_lines() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("src/speech");
    let mut files = Vec::new();
    rust_files(&dir, &mut files);
    assert!(files.len() > 10, "{files:?}");
    let long: Vec<String> = files
        .iter()
        .filter_map(|f| {
            let n = std::fs::read_to_string(f).unwrap().lines().count();
            (n > 600).then(|| format!("{}: {n} lines", f.display()))
        })
        .collect();
    assert!(long.is_empty(), "{long:?}");
}
