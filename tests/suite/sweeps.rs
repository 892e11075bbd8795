//! The documented ways to split an experiment over processes, run as a user would with
//! `apprentice` on the PATH: GNU parallel on one machine (the line of docs/experiments.md) and
//! scripts/slurm-sweep.sh against a stand-in `sbatch` that runs the job array's tasks here.
//! Both give, after the merge, the bytes of one unsharded run.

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

#[test]
fn the_slurm_script_submits_shards_and_a_merge_that_give_the_unsharded_run() {
    let dir = tempfile::tempdir().unwrap();
    let bin = dir.path().join("bin");
    std::fs::create_dir(&bin).unwrap();
    std::os::unix::fs::symlink(root().join("tests/data/sbatch-standin"), bin.join("sbatch"))
        .unwrap();
    let log = dir.path().join("sbatch.log");
    let script = format!(
        "PATH={}:$PATH SBATCH_STANDIN_LOG={} {} sweep 4 --conditions paper {}",
        bin.display(),
        log.display(),
        root().join("scripts/slurm-sweep.sh").display(),
        SIZES.join(" ")
    );
    let out = sh(dir.path(), &script);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{stdout}{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(stdout.contains("submitted shards"), "{stdout}");
    // One array of 4 tasks, then a merge that waits for it.
    let calls = std::fs::read_to_string(&log).unwrap();
    let calls: Vec<&str> = calls.lines().collect();
    assert_eq!(calls.len(), 2, "{calls:?}");
    assert!(calls[0].contains("--array=1-4"), "{}", calls[0]);
    assert!(calls[1].contains("--dependency=afterok:"), "{}", calls[1]);
    for k in 1..=4 {
        assert!(dir
            .path()
            .join(format!("sweep/parts/partial-{k}-of-4.json"))
            .is_file());
    }
    same_files(&whole(dir.path()), &dir.path().join("sweep"));
}
