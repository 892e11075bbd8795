//! `apprentice experiment` as a researcher meets it: shards merged into a whole run, trainer
//! profiles, Fig. 7 and the report, and bad input.

use std::path::{Path, PathBuf};

use assert_cmd::Command;
use predicates::prelude::*;

fn apprentice() -> Command {
    Command::cargo_bin("apprentice").expect("binary built")
}

fn project(rel: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(rel)
}

const SMALL: [&str; 7] = [
    "experiment",
    "--agents",
    "7",
    "--episodes",
    "40",
    "--seed",
    "3",
];

/// Merges `parts` into `merged` and checks that `files` there equal the whole run's.
fn merge_equals_whole(parts: &[PathBuf], merged: &Path, whole: &Path, files: &[&str]) {
    apprentice()
        .args(["experiment", "merge"])
        .args(parts)
        .arg("--out")
        .arg(merged)
        .assert()
        .success();
    for f in files {
        let (a, b) = (
            std::fs::read(whole.join(f)).unwrap(),
            std::fs::read(merged.join(f)).unwrap(),
        );
        assert!(
            a == b,
            "{f} differs between the whole run and the merged shards"
        );
    }
}

#[test]
fn three_shards_merged_give_the_files_of_one_run_byte_for_byte() {
    let dir = tempfile::tempdir().unwrap();
    let conditions = ["--conditions", "fig9,noisy:q=0.4:theta_min=0.5"];
    let whole = dir.path().join("whole");
    apprentice()
        .args(SMALL)
        .args(conditions)
        .arg("--out")
        .arg(&whole)
        .assert()
        .success()
        .stdout(predicate::str::contains("Δ final reward"));
    let mut parts = Vec::new();
    for k in 1..=3 {
        let out = dir.path().join(format!("shard{k}"));
        apprentice()
            .args(SMALL)
            .args(conditions)
            .args(["--shard", &format!("{k}/3"), "--threads", "1", "--out"])
            .arg(&out)
            .assert()
            .success();
        assert!(out.join(format!("partial-{k}-of-3.json")).exists());
        assert!(
            !out.join("summary.json").exists(),
            "a shard writes only its part"
        );
        parts.push(out);
    }
    let merged = dir.path().join("merged");
    merge_equals_whole(
        &parts,
        &merged,
        &whole,
        &[
            "curves.csv",
            "summary.json",
            "report.md",
            "rewards.svg",
            "fig7a.svg",
            "fig7b.svg",
        ],
    );
    let summary: serde_json::Value =
        serde_json::from_slice(&std::fs::read(whole.join("summary.json")).unwrap()).unwrap();
    // 5 conditions: every pair once, each with both differences and a verdict.
    let paired = summary["paired"].as_array().unwrap();
    assert_eq!(paired.len(), 10);
    assert!(paired[0]["final_reward"]["significant"].is_boolean());
    assert!(paired[0]["episodes_to_level"]["ci95"].is_number());
    let report = std::fs::read_to_string(whole.join("report.md")).unwrap();
    assert!(report.contains("## Paired differences") && report.contains("fig7b.svg"));
    let png = std::fs::read(whole.join("fig7a.png")).unwrap();
    assert_eq!(&png[1..4], b"PNG");

    // A missing shard or a shard of another experiment is refused, naming the file.
    apprentice()
        .args(["experiment", "merge"])
        .args(&parts[..2])
        .arg("--out")
        .arg(dir.path().join("bad"))
        .assert()
        .code(2)
        .stderr(predicate::str::contains("shard 3/3 is missing"));
    let other = dir.path().join("other");
    apprentice()
        .args([
            "experiment",
            "--agents",
            "7",
            "--episodes",
            "41",
            "--seed",
            "3",
        ])
        .args(conditions)
        .args(["--shard", "3/3", "--out"])
        .arg(&other)
        .assert()
        .success();
    apprentice()
        .args(["experiment", "merge"])
        .args(&parts[..2])
        .arg(&other)
        .arg("--out")
        .arg(dir.path().join("bad"))
        .assert()
        .code(2)
        .stderr(
            predicate::str::contains("partial-3-of-3.json").and(predicate::str::contains(
                "not a shard of the same experiment",
            )),
        );
}

#[test]
fn trainer_profiles_run_as_conditions() {
    let dir = tempfile::tempdir().unwrap();
    apprentice()
        .args(["experiment", "--agents", "6", "--episodes", "40"])
        .args(["--conditions", "autonomous", "--profiles"])
        .arg(project("examples/trainers"))
        .arg("--out")
        .arg(dir.path())
        .assert()
        .success()
        .stdout(
            predicate::str::contains("profile:parent")
                .and(predicate::str::contains("profile:careless")),
        );
    let summary: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.path().join("summary.json")).unwrap()).unwrap();
    let conditions = summary["conditions"].as_array().unwrap();
    assert_eq!(conditions.len(), 6);
    // careless.toml sets θmin = 0.5; the others keep the default.
    let careless = conditions
        .iter()
        .find(|c| c["condition"] == "profile:careless")
        .unwrap();
    assert_eq!(careless["theta_min"], 0.5);
    // The speech-only busy talker advises at 0.15 of the steps, the parent (0.6, fading) more.
    let rate = |name: &str| {
        conditions.iter().find(|c| c["condition"] == name).unwrap()["advised_rate"]
            .as_f64()
            .unwrap()
    };
    assert!(
        rate("profile:busy-talker") < 0.16,
        "{}",
        rate("profile:busy-talker")
    );
    assert!(rate("profile:parent") > rate("profile:busy-talker"));

    let bad = dir.path().join("bad.toml");
    std::fs::write(&bad, "[advice]\nrate = 0.3\nlatncy = 2\n").unwrap();
    apprentice()
        .args([
            "experiment",
            "--agents",
            "2",
            "--episodes",
            "5",
            "--profiles",
        ])
        .arg(&bad)
        .arg("--out")
        .arg(dir.path().join("x"))
        .assert()
        .code(2)
        .stderr(predicate::str::contains("bad.toml:3"));
}

#[test]
fn pools_from_a_trainers_own_recordings() {
    // A gesture folder with one class missing is refused with the folder's name; a full copy
    // of the bundled one is recognised and cached there.
    let dir = tempfile::tempdir().unwrap();
    let gestures = dir.path().join("mine");
    std::fs::create_dir(&gestures).unwrap();
    for f in std::fs::read_dir(project("recordings/gestures/test")).unwrap() {
        let f = f.unwrap().path();
        let name = f.file_name().unwrap().to_string_lossy().into_owned();
        if name.ends_with(".csv") && !name.starts_with("drop") {
            std::fs::copy(&f, gestures.join(&name)).unwrap();
        }
    }
    let run = |out: &str| {
        let mut c = apprentice();
        c.args(["experiment", "--agents", "2", "--episodes", "5"])
            .args(["--conditions", "gesture", "--gesture-dir"])
            .arg(&gestures)
            .arg("--out")
            .arg(dir.path().join(out));
        c
    };
    run("a").assert().code(2).stderr(
        predicate::str::contains("mine").and(predicate::str::contains("no recording of drop")),
    );
    std::fs::copy(
        project("recordings/gestures/test/drop-5.csv"),
        gestures.join("drop-5.csv"),
    )
    .unwrap();
    run("b").assert().success();
    assert!(gestures.join(".pool-gesture.json").exists());
    assert!(dir.path().join("b/fig7b.svg").exists());
}

#[test]
fn the_slurm_script_submits_shards_and_a_dependent_merge() {
    // tests/data/sbatch-standin runs each job at once (array tasks in turn) and answers a job
    // id, as `sbatch --parsable` does: the script's commands are what a cluster would run,
    // with `apprentice` on the PATH as `make install` puts it.
    let dir = tempfile::tempdir().unwrap();
    let bin = dir.path().join("bin");
    std::fs::create_dir(&bin).unwrap();
    let log = dir.path().join("sbatch.log");
    std::os::unix::fs::symlink(project("tests/data/sbatch-standin"), bin.join("sbatch")).unwrap();
    let installed = assert_cmd::cargo::cargo_bin("apprentice");
    let out = dir.path().join("sweep");
    let path = format!(
        "{}:{}:{}",
        bin.display(),
        installed.parent().unwrap().display(),
        std::env::var("PATH").unwrap()
    );
    Command::new(project("scripts/slurm-sweep.sh"))
        .arg(&out)
        .arg("3")
        .args(&SMALL[1..])
        .args(["--conditions", "autonomous,oracle"])
        .env("PATH", path)
        .env("SBATCH_STANDIN_LOG", &log)
        .env_remove("APPRENTICE")
        .assert()
        .success()
        .stdout(predicate::str::contains("submitted shards 4242"));
    let submitted = std::fs::read_to_string(&log).unwrap();
    assert!(submitted.contains("--array=1-3") && submitted.contains("--dependency=afterok:4242"));
    let whole = dir.path().join("whole");
    apprentice()
        .args(SMALL)
        .args(["--conditions", "autonomous,oracle", "--out"])
        .arg(&whole)
        .assert()
        .success();
    for f in ["curves.csv", "summary.json"] {
        assert_eq!(
            std::fs::read(out.join(f)).unwrap(),
            std::fs::read(whole.join(f)).unwrap(),
            "{f}"
        );
    }
}

#[test]
fn a_grid_run_in_two_shards_merges_into_the_files_of_one_run() {
    let dir = tempfile::tempdir().unwrap();
    let grid = [
        "experiment",
        "--grid",
        "--speech-accuracies",
        "0.6,1",
        "--gesture-accuracies",
        "0.6,1",
        "--methods",
        "model,reliability",
        "--agents",
        "6",
        "--episodes",
        "60",
        "--seed",
        "2",
    ];
    let whole = dir.path().join("whole");
    apprentice()
        .args(grid)
        .arg("--out")
        .arg(&whole)
        .assert()
        .success()
        .stdout(predicate::str::contains(
            "cell nearest the paper's Fig. 7: speech 1.00, gesture 1.00",
        ));
    let mut parts = Vec::new();
    for k in 1..=2 {
        let out = dir.path().join(format!("shard{k}"));
        apprentice()
            .args(grid)
            .args(["--shard", &format!("{k}/2"), "--out"])
            .arg(&out)
            .assert()
            .success();
        parts.push(out);
    }
    merge_equals_whole(
        &parts,
        &dir.path().join("merged"),
        &whole,
        &[
            "summary.json",
            "report.md",
            "grid-model.svg",
            "grid-reliability.svg",
            "fig7a.svg",
        ],
    );
    let png = std::fs::read(whole.join("grid-reliability.png")).unwrap();
    assert_eq!(&png[1..4], b"PNG");
    let summary: serde_json::Value =
        serde_json::from_slice(&std::fs::read(whole.join("summary.json")).unwrap()).unwrap();
    let cells = summary["cells"].as_array().unwrap();
    assert_eq!(cells.len(), 4);
    assert_eq!(cells[1]["speech_accuracy"], 0.6);
    assert_eq!(cells[1]["gesture_accuracy"], 1.0);
    let fused = cells[0]["fused"].as_array().unwrap();
    assert_eq!(fused[1]["method"], "reliability");
    assert!(fused[1]["vs_better_final_reward"]["significant"].is_boolean());
    assert!(fused[1]["vs_better_episodes"]["ci95"].is_number());
    assert_eq!(summary["tally"].as_array().unwrap().len(), 2);
    assert_eq!(summary["fig7_cell"]["speech_accuracy"], 1.0);
}

#[test]
fn a_bad_grid_is_refused_naming_what_is_wrong() {
    apprentice()
        .args(["experiment", "--grid", "--speech-accuracies", "0.5,1.5"])
        .args(["--agents", "2", "--episodes", "2"])
        .assert()
        .code(2)
        .stderr(predicate::str::contains("speech accuracy 1.5"));
    apprentice()
        .args(["experiment", "--grid", "--conditions", "fig9"])
        .assert()
        .code(2)
        .stderr(predicate::str::contains("--conditions"));
    apprentice()
        .args(["experiment", "--grid", "--methods", "vote"])
        .assert()
        .code(2)
        .stderr(predicate::str::contains("vote"));
}

/// `experiment --out` and `experiment merge --out` replace an earlier run's results only with
/// `--force`; shards of one run still share a folder, each refusing only its own partial.
#[test]
fn an_earlier_runs_results_are_replaced_only_with_force() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("run");
    let run = |extra: &[&str]| {
        let mut c = assert_cmd::Command::cargo_bin("apprentice").unwrap();
        c.args([
            "experiment",
            "--conditions",
            "autonomous",
            "--agents",
            "2",
            "--episodes",
            "3",
        ])
        .args(extra);
        c
    };
    let out_s = out.to_str().unwrap();
    run(&["--out", out_s]).assert().success();
    let before = std::fs::read(out.join("summary.json")).unwrap();
    run(&["--out", out_s, "--seed", "5"])
        .assert()
        .code(2)
        .stderr(
            predicates::str::contains("earlier run's results")
                .and(predicates::str::contains("--force")),
        );
    assert_eq!(std::fs::read(out.join("summary.json")).unwrap(), before);
    run(&["--out", out_s, "--force"]).assert().success();
    // Two shards into one folder, then the first again.
    let parts = dir.path().join("parts");
    let parts_s = parts.to_str().unwrap();
    run(&["--shard", "1/2", "--out", parts_s])
        .assert()
        .success();
    run(&["--shard", "2/2", "--out", parts_s])
        .assert()
        .success();
    run(&["--shard", "1/2", "--out", parts_s])
        .assert()
        .code(2)
        .stderr(predicates::str::contains("partial-1-of-2.json"));
    let merge = |extra: &[&str]| {
        let mut c = assert_cmd::Command::cargo_bin("apprentice").unwrap();
        c.args(["experiment", "merge", parts_s, "--out", out_s])
            .args(extra);
        c
    };
    merge(&[]).assert().code(2);
    merge(&["--force"]).assert().success();
}
