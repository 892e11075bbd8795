//! The documented sweep on one machine, run as a user would with `apprentice` on the PATH: the
//! GNU parallel line of docs/experiments.md gives, after the merge, the bytes of one unsharded
//! run. (scripts/slurm-sweep.sh is run against a stand-in `sbatch` in experiment.rs.)

use std::path::{Path, PathBuf};
use std::process::Command;

/// Small sizes for the documented commands: the same options, a test's worth of work.
const SIZES: &[&str] = &["--agents", "6", "--episodes", "30"];

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// PATH with the built binary's folder first: `apprentice` as if installed.
fn path_with_apprentice() -> String {
    let bin = Path::new(env!("CARGO_BIN_EXE_apprentice"))
        .parent()
        .unwrap();
    format!(
        "{}:{}",
        bin.display(),
        std::env::var("PATH").unwrap_or_default()
    )
}

fn sh(dir: &Path, script: &str) -> std::process::Output {
    Command::new("bash")
        .args(["-c", script])
        .current_dir(dir)
        .env("PATH", path_with_apprentice())
        .output()
        .unwrap()
}

/// One unsharded run of the paper preset at the test's sizes, into `dir/whole`.
fn whole(dir: &Path) -> PathBuf {
    let out = dir.join("whole");
    let status = Command::new(env!("CARGO_BIN_EXE_apprentice"))
        .current_dir(dir)
        .args(["experiment", "--conditions", "paper"])
        .args(SIZES)
        .arg("--out")
        .arg(&out)
        .status()
        .unwrap();
    assert!(status.success());
    out
}

/// Every file of `a` is in `b` with the same bytes, and `b` has no other (but the batch
/// system's logs).
fn same_files(a: &Path, b: &Path) {
    let names = |d: &Path| {
        let mut v: Vec<_> = std::fs::read_dir(d)
            .unwrap()
            .map(|e| e.unwrap())
            .filter(|e| e.path().is_file() && e.path().extension().is_none_or(|x| x != "log"))
            .map(|e| e.file_name())
            .collect();
        v.sort();
        v
    };
    assert_eq!(
        names(a),
        names(b),
        "{} against {}",
        a.display(),
        b.display()
    );
    assert!(names(a).len() >= 3, "{:?}", names(a));
    for n in names(a) {
        assert!(
            std::fs::read(a.join(&n)).unwrap() == std::fs::read(b.join(&n)).unwrap(),
            "{n:?} differs"
        );
    }
}

#[test]
fn the_documented_gnu_parallel_line_and_its_merge_give_the_unsharded_run() {
    let docs = std::fs::read_to_string(root().join("docs/experiments.md")).unwrap();
    let line = docs
        .lines()
        .find(|l| l.starts_with("parallel "))
        .expect("the parallel line of docs/experiments.md");
    assert!(line.contains("--agents 1000"), "{line}");
    let line = line.replace("--agents 1000", &SIZES.join(" "));
    let dir = tempfile::tempdir().unwrap();
    let out = sh(dir.path(), &format!("{line} < /dev/null"));
    assert!(
        out.status.success(),
        "{line}\n{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    same_files(&whole(dir.path()), &dir.path().join("sweep/paper"));
}
