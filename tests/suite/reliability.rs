//! Careless and hostile input (issue 24): closed pipes, sizes from outside, claims a journal
//! cannot keep, files that must not be lost. Each test fails without its fix.

use std::path::{Path, PathBuf};
use std::process::{Command as Process, Stdio};

use assert_cmd::Command;
use predicates::prelude::*;

fn apprentice() -> Command {
    Command::cargo_bin("apprentice").expect("the binary is built")
}

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// Runs the binary with its stdout a pipe whose reading end is already closed (what `| head -1`
/// leaves once it has its line) and returns the exit status and stderr.
fn with_stdout_closed(args: &[&str], cwd: &Path) -> (Option<i32>, String) {
    let mut child = Process::new(assert_cmd::cargo::cargo_bin("apprentice"))
        .args(args)
        .current_dir(cwd)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("the binary starts");
    drop(child.stdout.take());
    let out = child.wait_with_output().expect("the binary ends");
    (
        out.status.code(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn a_closed_output_pipe_ends_every_printing_command_quietly() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let q = d.join("q.json");
    apprentice()
        .current_dir(d)
        .args(["demo", "--episodes", "30", "--save-q"])
        .arg(&q)
        .assert()
        .success();
    let root = root();
    let skeleton = root.join("recordings/gestures/fresh/child/abort-1.csv");
    let wav = root.join("recordings/speech/espeak-en-us/abort-1.wav");
    let manifest = root.join("recordings/speech/heldout-joe.tsv");
    let (q, skeleton, wav, manifest) = (
        q.to_str().unwrap(),
        skeleton.to_str().unwrap(),
        wav.to_str().unwrap(),
        manifest.to_str().unwrap(),
    );
    let runs: Vec<Vec<&str>> = vec![
        vec![
            "demo",
            "--episodes",
            "30",
            "--journal",
            "j.jsonl",
            "--force",
        ],
        vec!["policy", q],
        vec![
            "experiment",
            "--agents",
            "1",
            "--episodes",
            "5",
            "--conditions",
            "autonomous",
            "--out",
            "exp",
        ],
        vec!["gesture", "classify", "--live", skeleton],
        vec!["recognize", "--asr", "replay", wav],
        vec!["speech-eval", "--manifest", manifest],
        // The laboratory's sweeps print from closures.
        vec!["speech-eval", "--manifest", manifest, "--sweep-nbest-costs"],
    ];
    for args in runs {
        let (code, stderr) = with_stdout_closed(&args, d);
        assert_eq!(code, Some(0), "{args:?} with stdout closed: {stderr}");
        assert!(
            stderr.is_empty(),
            "{args:?} with stdout closed said: {stderr}"
        );
    }
}

/// Class 1: counts from the command line are bounded before anything is allocated.
#[test]
fn huge_counts_on_the_command_line_are_refused_with_their_limit() {
    let dir = tempfile::tempdir().unwrap();
    let small = ["--conditions", "autonomous", "--out", "o"];
    for (args, says) in [
        (
            vec!["--agents", "1000000000000", "--episodes", "2"],
            "at most 100000",
        ),
        (
            vec!["--agents", "100000", "--episodes", "100000"],
            "at most 200000000",
        ),
        (
            vec!["--agents", "2", "--episodes", "2", "--threads", "100000"],
            "--threads 100000",
        ),
        (
            vec![
                "--agents",
                "2",
                "--episodes",
                "2",
                "--shard",
                "1/1000000000000",
            ],
            "at most 100000 shards",
        ),
        (
            vec!["--agents", "2", "--episodes", "2", "--level", "nan"],
            "--level NaN",
        ),
    ] {
        apprentice()
            .current_dir(dir.path())
            .arg("experiment")
            .args(&args)
            .args(small)
            .timeout(std::time::Duration::from_secs(60))
            .assert()
            .code(2)
            .stderr(predicate::str::contains(says));
    }
}

/// Writes shard 1 of 2 of a tiny experiment into `dir` and returns its path and JSON.
fn a_partial(dir: &Path) -> (PathBuf, serde_json::Value) {
    apprentice()
        .current_dir(dir)
        .args(["experiment", "--agents", "4", "--episodes", "3"])
        .args([
            "--conditions",
            "autonomous,oracle",
            "--shard",
            "1/2",
            "--out",
            "p",
        ])
        .assert()
        .success();
    let p = dir.join("p/partial-1-of-2.json");
    let v = serde_json::from_slice(&std::fs::read(&p).unwrap()).unwrap();
    (p, v)
}

/// Classes 1 and 3: a merge partial's sizes and shape are checked before they are used.
#[test]
fn a_malformed_merge_partial_is_refused_naming_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let (p, good) = a_partial(dir.path());
    type Edit = fn(&mut serde_json::Value);
    let edits: [(Edit, &str); 6] = [
        (
            |v| v["shard"]["count"] = 1_000_000_000_000u64.into(),
            "shard 1 of 1000000000000",
        ),
        (
            |v| v["results"]["meta"]["agents"] = 1_000_000_000_000u64.into(),
            "at most 100000",
        ),
        (
            |v| v["results"]["runs"][0]["agents"][1]["rewards"] = serde_json::json!([0.5]),
            "1 rewards and 3 outcomes for 3 episodes",
        ),
        (
            |v| v["results"]["runs"][1]["agents"][0]["rewards"] = serde_json::json!([]),
            "0 rewards",
        ),
        (
            |v| v["results"]["runs"][0]["ids"] = serde_json::json!([0, 2, 4]),
            "3 ids for 2 agents",
        ),
        (
            |v| v["results"]["runs"][0]["ids"] = serde_json::json!([0, 99]),
            "agent 99 of 4",
        ),
    ];
    for (edit, says) in edits {
        let mut v = good.clone();
        edit(&mut v);
        std::fs::write(&p, serde_json::to_vec(&v).unwrap()).unwrap();
        apprentice()
            .current_dir(dir.path())
            .args(["experiment", "merge"])
            .arg(&p)
            .args(["--out", "m"])
            .timeout(std::time::Duration::from_secs(60))
            .assert()
            .code(2)
            .stderr(
                predicate::str::contains("partial-1-of-2.json").and(predicate::str::contains(says)),
            );
    }
}

/// A demo journal of `episodes` episodes in `dir`, as lines.
fn demo_journal(dir: &Path, episodes: u32) -> (PathBuf, Vec<String>) {
    let j = dir.join("j.jsonl");
    apprentice()
        .args([
            "demo",
            "--episodes",
            &episodes.to_string(),
            "--force",
            "--journal",
        ])
        .arg(&j)
        .assert()
        .success();
    let lines = std::fs::read_to_string(&j)
        .unwrap()
        .lines()
        .map(String::from)
        .collect();
    (j, lines)
}

/// Class 2: a journal's claims of steps and runs are checked against what it records before
/// they are executed (without the check, each of these replays for hours).
#[test]
fn a_journal_claiming_endless_steps_or_runs_is_refused_before_replay() {
    let dir = tempfile::tempdir().unwrap();
    let (j, lines) = demo_journal(dir.path(), 5);
    for claim in [
        r#"{"steps":1000000000000000000}"#,
        r#"{"event":{"kind":"run_episodes","count":4294967295}}"#,
    ] {
        for keep_end in [true, false] {
            let mut l = lines.clone();
            let end = l.pop().unwrap();
            l.insert(2, claim.to_string());
            if keep_end {
                l.push(end);
            }
            std::fs::write(&j, l.join("\n") + "\n").unwrap();
            apprentice()
                .arg("replay")
                .arg(&j)
                .timeout(std::time::Duration::from_secs(60))
                .assert()
                .code(2)
                .stderr(
                    predicate::str::contains("j.jsonl:3:")
                        .and(predicate::str::contains("the journal records 5 episodes")),
                );
        }
    }
}

/// Class 5: replay reads a `load` event's Q-table only inside the journal's folder, and only
/// the table whose hash the journal recorded; a journal with nothing to compare says so.
#[test]
fn replay_loads_only_the_recorded_table_from_the_journals_folder() {
    let dir = tempfile::tempdir().unwrap();
    let (d, outside) = (dir.path().join("session"), dir.path().join("elsewhere"));
    std::fs::create_dir_all(&d).unwrap();
    std::fs::create_dir_all(&outside).unwrap();
    let (j, lines) = demo_journal(&d, 3);
    let q = outside.join("q.json");
    apprentice()
        .args(["demo", "--episodes", "7", "--seed", "3", "--journal"])
        .arg(dir.path().join("other.jsonl"))
        .arg("--save-q")
        .arg(&q)
        .assert()
        .success();
    let policy = apprentice().arg("policy").arg(&q).assert().success();
    let stdout = String::from_utf8(policy.get_output().stdout.clone()).unwrap();
    let hash = stdout
        .split("Q-table ")
        .nth(1)
        .unwrap()
        .lines()
        .next()
        .unwrap()
        .to_string();
    let named = q.to_str().unwrap().replace('\\', "\\\\");
    let mut l = lines.clone();
    l.truncate(1);
    l.push(format!(r#"{{"event":{{"kind":"load","path":"{named}"}}}}"#));
    l.push(format!(
        r#"{{"record":{{"kind":"loaded","path":"{named}","q_hash":"{hash}"}}}}"#
    ));
    std::fs::write(&j, l.join("\n") + "\n").unwrap();
    // The table outside the journal's folder is not read, and the replay says so.
    apprentice()
        .arg("replay")
        .arg(&j)
        .assert()
        .success()
        .stderr(predicate::str::contains("not replayed"))
        .stdout(predicate::str::contains(format!("Q-table {hash}")).not());
    // The same table beside the journal is read, and its hash checked.
    std::fs::copy(&q, d.join("q.json")).unwrap();
    apprentice()
        .arg("replay")
        .arg(&j)
        .assert()
        .success()
        .stderr(predicate::str::is_empty())
        .stdout(predicate::str::contains(format!("Q-table {hash}")));
    // Another table under that name is not.
    apprentice()
        .args(["demo", "--episodes", "2", "--force", "--journal"])
        .arg(outside.join("x.jsonl"))
        .arg("--save-q")
        .arg(d.join("q2.json"))
        .assert()
        .success();
    std::fs::rename(d.join("q2.json"), d.join("q.json")).unwrap();
    apprentice()
        .arg("replay")
        .arg(&j)
        .assert()
        .success()
        .stderr(predicate::str::contains("the journal loaded"));
    // A journal of a header only compares nothing, and says so.
    std::fs::write(&j, lines[0].clone() + "\n").unwrap();
    apprentice()
        .arg("replay")
        .arg(&j)
        .assert()
        .success()
        .stdout(predicate::str::contains("nothing to compare"));
}

/// Class 4: nothing a user has is replaced without `--force`, a failed save fails the run, and
/// each message says what is really wrong.
#[test]
fn nothing_is_lost_and_every_message_is_true() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    // A script whose save names the script itself.
    let script = d.join("s.toml");
    let text = "seed = 1\n[[do]]\nstep = 3\n[[do]]\nsave = \"s.toml\"\n";
    std::fs::write(&script, text).unwrap();
    apprentice()
        .arg("script")
        .arg(&script)
        .args(["--out", "out", "--force"])
        .current_dir(d)
        .assert()
        .code(2)
        .stderr(
            predicate::str::contains("s.toml:4:")
                .and(predicate::str::contains("the script itself")),
        );
    assert_eq!(std::fs::read_to_string(&script).unwrap(), text);
    // A script whose save names an existing file: refused without --force, replaced with it.
    std::fs::write(&script, text.replace("s.toml\"", "kept.json\"")).unwrap();
    std::fs::write(d.join("kept.json"), "mine").unwrap();
    apprentice()
        .arg("script")
        .arg(&script)
        .args(["--out", "out"])
        .current_dir(d)
        .assert()
        .code(2)
        .stderr(predicate::str::contains("kept.json").and(predicate::str::contains("--force")));
    assert_eq!(
        std::fs::read_to_string(d.join("kept.json")).unwrap(),
        "mine"
    );
    apprentice()
        .arg("script")
        .arg(&script)
        .args(["--out", "out", "--force"])
        .current_dir(d)
        .assert()
        .success();
    assert_ne!(
        std::fs::read_to_string(d.join("kept.json")).unwrap(),
        "mine"
    );

    let demo = |extra: &[&str]| {
        let mut c = apprentice();
        c.current_dir(d)
            .args(["demo", "--episodes", "3"])
            .args(extra);
        c.assert()
    };
    std::fs::create_dir_all(d.join("folder")).unwrap();
    std::fs::write(d.join("taken"), "a file").unwrap();
    // --save-q: a folder, an existing file, a path under a file.
    demo(&["--journal", "a.jsonl", "--save-q", "folder"])
        .code(2)
        .stderr(predicate::str::contains("folder: --save-q names a folder"));
    demo(&["--journal", "b.jsonl", "--save-q", "kept.json"])
        .code(2)
        .stderr(predicate::str::contains("exists already"));
    demo(&["--journal", "c.jsonl", "--save-q", "taken/q.json"])
        .failure()
        .stderr(predicate::str::contains("not saved"));
    // --journal under a file, or a folder, even with --force.
    demo(&["--journal", "taken/j.jsonl", "--force"])
        .code(2)
        .stderr(
            predicate::str::contains("taken is a file, not a folder")
                .and(predicate::str::contains("exists already").not()),
        );
    demo(&["--journal", "folder", "--force"]).code(2).stderr(
        predicate::str::contains("folder: is a folder")
            .and(predicate::str::contains("os error").not()),
    );
    // A script's save that fails fails the run.
    std::fs::write(&script, text.replace("s.toml\"", "taken/q.json\"")).unwrap();
    apprentice()
        .arg("script")
        .arg(&script)
        .args(["--out", "out", "--force"])
        .current_dir(d)
        .assert()
        .code(1)
        .stderr(predicate::str::contains(
            "s.toml:4: do #2: the Q-table was not saved",
        ));
    // experiment --out naming a file.
    apprentice()
        .current_dir(d)
        .args([
            "experiment",
            "--agents",
            "1",
            "--episodes",
            "2",
            "--conditions",
            "autonomous",
        ])
        .args(["--out", "taken"])
        .assert()
        .code(2)
        .stderr(predicate::str::contains("taken: --out names a file"));
    // A skeleton CSV with the byte-order mark spreadsheets write.
    let csv = std::fs::read(root().join("recordings/gestures/fresh/child/abort-1.csv")).unwrap();
    let bom = d.join("bom.csv");
    std::fs::write(&bom, [b"\xEF\xBB\xBF".as_slice(), &csv].concat()).unwrap();
    apprentice()
        .args(["gesture", "classify"])
        .arg(&bom)
        .assert()
        .success()
        .stdout(predicate::str::contains("bom.csv"));
    // So is a script saved by an editor that writes one: it runs and its expectation holds
    // (a mark left in would be a TOML syntax error at line 1).
    let script = d.join("bom.toml");
    let text = "seed = 1\n[[do]]\nadvise = \"abort\"\n[[do]]\nstep = 1\nexpect = { outcome = \"failure\" }\n";
    std::fs::write(&script, format!("\u{feff}{text}")).unwrap();
    apprentice()
        .arg("script")
        .arg(&script)
        .arg("--out")
        .arg(d)
        .assert()
        .success();
}

/// Class 3: non-physical numbers are refused where they enter, and an empty manifest is not a
/// "0/0" success.
#[test]
fn non_physical_numbers_and_empty_inputs_are_refused_where_they_enter() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let csv = std::fs::read_to_string(root().join("recordings/gestures/fresh/child/abort-1.csv"))
        .unwrap();
    for far in ["1e308", "-1e308"] {
        let mut lines: Vec<String> = csv.lines().map(String::from).collect();
        // Frame 3's head_x (the second field) very far away.
        let mut fields: Vec<String> = lines[3].split(',').map(String::from).collect();
        fields[1] = far.to_string();
        lines[3] = fields.join(",");
        let f = d.join("far.csv");
        std::fs::write(&f, lines.join("\n") + "\n").unwrap();
        apprentice()
            .args(["gesture", "classify"])
            .arg(&f)
            .assert()
            .code(2)
            .stderr(
                predicate::str::contains("far.csv:4:").and(predicate::str::contains("coordinate")),
            );
    }
    let mut neuron: serde_json::Value =
        serde_json::from_slice(&std::fs::read(root().join("models/fusion-neuron.json")).unwrap())
            .unwrap();
    neuron["agree"]["weights"][0][0][0] = 1e308.into();
    let n = d.join("neuron.json");
    std::fs::write(&n, serde_json::to_vec(&neuron).unwrap()).unwrap();
    apprentice()
        .args(["fuse", "eval", "--neuron"])
        .arg(&n)
        .arg("--out")
        .arg(d.join("fig"))
        .assert()
        .code(2)
        .stderr(
            predicate::str::contains("neuron.json").and(predicate::str::contains("agree.weights")),
        );
    let manifest = d.join("manifest.tsv");
    std::fs::write(&manifest, "file\tspeaker\tlabel\ttext\n").unwrap();
    apprentice()
        .args(["speech-eval", "--asr", "replay", "--manifest"])
        .arg(&manifest)
        .assert()
        .code(2)
        .stderr(predicate::str::contains("manifest.tsv: no recordings"));
}

/// Class 1: a sidecar's (or a recogniser's) N-best is bounded before DOCKS matches it.
#[test]
fn a_huge_hypothesis_or_nbest_in_a_sidecar_is_refused_before_matching() {
    let dir = tempfile::tempdir().unwrap();
    let src = root().join("recordings/speech/espeak-en-us");
    let wav = dir.path().join("u.wav");
    std::fs::copy(src.join("abort-1.wav"), &wav).unwrap();
    let sidecar: serde_json::Value =
        serde_json::from_slice(&std::fs::read(src.join("abort-1.nbest.json")).unwrap()).unwrap();
    let long = "go left ".repeat(2000);
    let mut one_long = sidecar.clone();
    one_long["nbest"][0]["text"] = long.into();
    let mut many = sidecar.clone();
    many["nbest"] = (0..5000)
        .map(|i| serde_json::json!({"text": format!("go left {i}")}))
        .collect();
    for (v, says) in [
        (one_long, "at most 1000"),
        (many, "5000 hypotheses: at most 100"),
    ] {
        std::fs::write(
            dir.path().join("u.nbest.json"),
            serde_json::to_vec(&v).unwrap(),
        )
        .unwrap();
        apprentice()
            .args(["recognize", "--asr", "replay"])
            .arg(&wav)
            .timeout(std::time::Duration::from_secs(60))
            .assert()
            .code(2)
            .stderr(predicate::str::contains("u.wav").and(predicate::str::contains(says)));
    }
}
