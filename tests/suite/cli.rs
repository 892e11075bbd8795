//! The command line as a user meets it: help, exit codes, files written.

use std::path::Path;

use assert_cmd::Command;
use predicates::prelude::*;

fn apprentice() -> Command {
    Command::cargo_bin("apprentice").expect("the binary is built")
}

/// Runs `examples/NAME.toml` with its outputs in `out` and checks every expectation held.
fn example_script_passes(name: &str, out: &Path) {
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("examples/{name}.toml"));
    apprentice()
        .arg("script")
        .arg(&script)
        .arg("--out")
        .arg(out)
        .assert()
        .success()
        .stdout(predicate::str::contains("0 failed"));
}

/// Writes `text` as `DIR/s.toml` and runs it with its outputs in `dir`.
fn run_script_text(dir: &Path, text: &str) -> assert_cmd::assert::Assert {
    let script = dir.join("s.toml");
    std::fs::write(&script, text).unwrap();
    apprentice()
        .arg("script")
        .arg(&script)
        .arg("--out")
        .arg(dir)
        .assert()
}

#[test]
fn help_lists_every_subcommand_and_defaults() {
    let out = apprentice().arg("--help").assert().success();
    let text = String::from_utf8(out.get_output().stdout.clone()).unwrap();
    for sub in [
        "demo",
        "script",
        "replay",
        "policy",
        "experiment",
        "recognize",
        "gesture",
        "fuse",
    ] {
        assert!(text.contains(sub), "--help lacks {sub}:\n{text}");
    }
    apprentice()
        .args(["experiment", "--help"])
        .assert()
        .success()
        .stdout(
            predicate::str::contains("[default: 100]")
                .and(predicate::str::contains("[default: 500]")),
        );
}

#[test]
fn the_paper_sequence_script_passes_and_its_journal_replays() {
    let dir = tempfile::tempdir().unwrap();
    example_script_passes("paper-sequence", dir.path());
    let journal = dir.path().join("paper-sequence.journal.jsonl");
    let transcript: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(dir.path().join("paper-sequence.transcript.json")).unwrap(),
    )
    .unwrap();
    assert_eq!(transcript["entries"].as_array().unwrap().len(), 32);
    apprentice()
        .arg("replay")
        .arg(&journal)
        .assert()
        .success()
        .stdout(predicate::str::contains("reproduced"));
}

#[test]
fn a_failing_expectation_exits_1_and_names_it() {
    let dir = tempfile::tempdir().unwrap();
    run_script_text(dir.path(), "seed = 1\n[[do]]\nadvise = \"abort\"\n[[do]]\nstep = 1\nexpect = { outcome = \"success\" }\n")
        .code(1)
        .stderr(predicate::str::contains(
            "s.toml:4: do #2: expected outcome success, got failure",
        ));
}

#[test]
fn bad_input_exits_2_with_file_and_line() {
    let dir = tempfile::tempdir().unwrap();
    let script = dir.path().join("bad.toml");
    std::fs::write(&script, "seed = 1\n[[do]]\nadvise = \"fly\"\n").unwrap();
    apprentice()
        .arg("script")
        .arg(&script)
        .assert()
        .code(2)
        .stderr(predicate::str::contains("bad.toml:3:"));

    let journal = dir.path().join("j.jsonl");
    std::fs::write(&journal, "{\"journal\":\"something else\"}\n").unwrap();
    apprentice()
        .arg("replay")
        .arg(&journal)
        .assert()
        .code(2)
        .stderr(predicate::str::contains("j.jsonl:1:"));

    let q = dir.path().join("q.json");
    std::fs::write(&q, "[1, 2, 3]").unwrap();
    apprentice().arg("policy").arg(&q).assert().code(2).stderr(
        predicate::str::contains("q.json:1:").and(predicate::str::contains("not a Q-table")),
    );

    apprentice()
        .args(["experiment", "--conditions", "teleport", "--out"])
        .arg(dir.path())
        .assert()
        .code(2)
        .stderr(predicate::str::contains("teleport"));
    apprentice()
        .arg("policy")
        .arg(dir.path().join("missing.json"))
        .assert()
        .code(2);
}

#[test]
fn a_journal_cut_off_by_a_crash_replays_with_a_warning() {
    let dir = tempfile::tempdir().unwrap();
    let journal = dir.path().join("demo.jsonl");
    apprentice()
        .args(["demo", "--episodes", "20", "--journal"])
        .arg(&journal)
        .assert()
        .success();
    let text = std::fs::read_to_string(&journal).unwrap();
    let cut = &text[..text.len() * 2 / 3];
    assert!(!cut.ends_with('\n'));
    std::fs::write(&journal, cut).unwrap();
    apprentice()
        .arg("replay")
        .arg(&journal)
        .assert()
        .success()
        .stderr(predicate::str::contains("last line cut off"))
        // Cut before its first check line, the journal holds nothing to compare.
        .stdout(predicate::str::contains("nothing to compare"));
}

#[test]
fn experiments_write_their_outputs_and_do_not_depend_on_threads() {
    let dir = tempfile::tempdir().unwrap();
    let run = |threads: &str, out: &Path| {
        apprentice()
            .args([
                "experiment",
                "--agents",
                "8",
                "--episodes",
                "60",
                "--seed",
                "5",
            ])
            .args([
                "--conditions",
                "autonomous,oracle,noisy:q=0.4:theta=0.5",
                "--threads",
                threads,
                "--out",
            ])
            .arg(out)
            .assert()
            .success()
            .stdout(predicate::str::contains("final reward"));
    };
    let (a, b) = (dir.path().join("a"), dir.path().join("b"));
    run("1", &a);
    run("2", &b);
    let csv = std::fs::read_to_string(a.join("curves.csv")).unwrap();
    assert_eq!(csv, std::fs::read_to_string(b.join("curves.csv")).unwrap());
    assert_eq!(csv.lines().count(), 1 + 3 * 60);
    assert!(csv.starts_with("episode,condition,mean,sd,ci95,smoothed\n"));
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(a.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["conditions"].as_array().unwrap().len(), 3);
    for f in ["rewards.svg", "rewards.png"] {
        assert!(std::fs::metadata(a.join(f)).unwrap().len() > 1000, "{f}");
    }
}

#[test]
fn a_script_advises_through_speech_gesture_and_fusion() {
    let dir = tempfile::tempdir().unwrap();
    example_script_passes("multimodal", dir.path());
    let journal = std::fs::read_to_string(dir.path().join("multimodal.journal.jsonl")).unwrap();
    // The journal keeps each advice's input: the N-best list, the gesture file, the fusion.
    assert!(journal.contains("\"nbest\""));
    assert!(journal.contains("go_right-5.csv"));
    assert!(journal.contains("\"modality\":\"fused\""));
}

#[test]
fn a_missing_recording_in_a_script_is_bad_input() {
    let dir = tempfile::tempdir().unwrap();
    run_script_text(
        dir.path(),
        "[[do]]\nadvise = { gesture = \"nowhere.csv\" }\n",
    )
    .code(2)
    .stderr(predicate::str::contains("nowhere.csv"));
}

#[test]
fn a_bad_recogniser_name_in_a_script_fails_at_load_with_its_line() {
    let dir = tempfile::tempdir().unwrap();
    run_script_text(
        dir.path(),
        "[[do]]\nstep = 1\n[[do]]\nadvise = { wav = \"a.wav\", asr = \"sphinx\" }\n",
    )
    .code(2)
    .stderr(predicate::str::contains(
        "s.toml:4: unknown variant `sphinx`",
    ));
    // Nothing ran: a script with a bad name writes no journal.
    assert!(!dir.path().join("s.journal.jsonl").exists());
}

#[test]
fn a_malformed_q_table_is_bad_input() {
    let dir = tempfile::tempdir().unwrap();
    let q = dir.path().join("q.json");
    std::fs::write(&q, "{bad").unwrap();
    apprentice()
        .arg("policy")
        .arg(&q)
        .assert()
        .code(2)
        .stderr(predicate::str::contains("q.json:1: not a Q-table file"));
}

#[test]
fn nothing_is_overwritten_silently() {
    let dir = tempfile::tempdir().unwrap();
    // An existing --journal is refused (bad input, exit 2) and kept…
    let journal = dir.path().join("mine.jsonl");
    std::fs::write(&journal, "precious").unwrap();
    apprentice()
        .args(["demo", "--episodes", "3", "--journal"])
        .arg(&journal)
        .assert()
        .code(2)
        .stderr(
            predicate::str::contains("mine.jsonl: the journal exists already")
                .and(predicate::str::contains("--force")),
        );
    assert_eq!(std::fs::read_to_string(&journal).unwrap(), "precious");
    // …unless --force.
    apprentice()
        .args(["demo", "--episodes", "3", "--force", "--journal"])
        .arg(&journal)
        .assert()
        .success();
    assert!(std::fs::read_to_string(&journal)
        .unwrap()
        .starts_with("{\"journal\""));
    // Default names are fresh and of the one scheme, NAME.journal.jsonl: a second demo of
    // the same seed in the same folder gets demo-0-2.journal.jsonl.
    for _ in 0..2 {
        apprentice()
            .current_dir(dir.path())
            .args(["demo", "--episodes", "3"])
            .assert()
            .success();
    }
    assert!(dir.path().join("sessions/demo-0.journal.jsonl").is_file());
    assert!(dir.path().join("sessions/demo-0-2.journal.jsonl").is_file());
    // A script run twice keeps both journals and transcripts, paired by name.
    let script = dir.path().join("s.toml");
    std::fs::write(&script, "seed = 1\n[[do]]\nepisodes = 2\n").unwrap();
    for _ in 0..2 {
        apprentice()
            .arg("script")
            .arg(&script)
            .arg("--out")
            .arg(dir.path().join("out"))
            .assert()
            .success();
    }
    for name in ["s", "s-2"] {
        let out = dir.path().join("out");
        assert!(
            out.join(format!("{name}.journal.jsonl")).is_file(),
            "{name}"
        );
        let t: serde_json::Value = serde_json::from_str(
            &std::fs::read_to_string(out.join(format!("{name}.transcript.json"))).unwrap(),
        )
        .unwrap();
        assert!(t["journal"]
            .as_str()
            .unwrap()
            .ends_with(&format!("{name}.journal.jsonl")));
    }
}

#[test]
fn journal_steps_keeps_every_step_and_replay_names_the_differing_episode() {
    let dir = tempfile::tempdir().unwrap();
    let journal = dir.path().join("d.jsonl");
    apprentice()
        .args(["demo", "--episodes", "5", "--journal-steps", "--journal"])
        .arg(&journal)
        .assert()
        .success();
    let text = std::fs::read_to_string(&journal).unwrap();
    assert!(text.contains("{\"event\":{\"kind\":\"step\"}}"));
    assert!(text.contains("{\"record\":{\"kind\":\"step\""));
    // The same demo without it keeps no step record.
    let small = dir.path().join("s.jsonl");
    apprentice()
        .args(["demo", "--episodes", "5", "--journal"])
        .arg(&small)
        .assert()
        .success();
    let small_text = std::fs::read_to_string(&small).unwrap();
    assert!(!small_text.contains("{\"record\":{\"kind\":\"step\""));
    // Change the reward recorded for episode 2's end: replay names it.
    let tampered: Vec<String> = text
        .lines()
        .map(
            |l| match l.contains("\"kind\":\"episode_end\",\"episode\":2,") {
                true => l.replacen("\"steps\":", "\"steps\":9", 1),
                false => l.to_string(),
            },
        )
        .collect();
    std::fs::write(&journal, tampered.join("\n")).unwrap();
    apprentice()
        .arg("replay")
        .arg(&journal)
        .assert()
        .code(1)
        .stderr(predicate::str::contains(
            "replay differs first in episode 2",
        ));
}

#[test]
fn the_screen_refuses_an_existing_journal_before_it_starts() {
    let dir = tempfile::tempdir().unwrap();
    let journal = dir.path().join("mine.jsonl");
    std::fs::write(&journal, "precious").unwrap();
    let bin = assert_cmd::cargo::cargo_bin("apprentice");
    // `script` gives the program a real terminal (util-linux, on every Debian system).
    let out = std::process::Command::new("script")
        .args(["-qec"])
        .arg(format!(
            "{} train --asr replay --journal {}",
            bin.display(),
            journal.display()
        ))
        .arg("/dev/null")
        .output()
        .expect("script runs");
    let text = String::from_utf8_lossy(&out.stdout);
    assert_eq!(out.status.code(), Some(2), "{text}");
    assert!(text.contains("the journal exists already"), "{text}");
    assert!(text.contains("--force"), "{text}");
    assert_eq!(std::fs::read_to_string(&journal).unwrap(), "precious");
}

/// An installed binary finds the bundled files where `APPRENTICE_HOME` says, before the
/// folder it was built in (and after the working directory).
#[test]
fn apprentice_home_is_where_the_bundled_files_are_looked_for() {
    let home = tempfile::tempdir().unwrap();
    std::fs::create_dir_all(home.path().join("models")).unwrap();
    let model = home.path().join("models/gesture.json");
    std::fs::write(&model, "{ not a model").unwrap();
    let elsewhere = tempfile::tempdir().unwrap();
    let gesture = Path::new(env!("CARGO_MANIFEST_DIR")).join("recordings/gestures/test/get-5.csv");
    let classify = |home: Option<&Path>| {
        let mut c = apprentice();
        c.current_dir(elsewhere.path())
            .args(["gesture", "classify"])
            .arg(&gesture);
        match home {
            Some(h) => c.env("APPRENTICE_HOME", h),
            None => c.env_remove("APPRENTICE_HOME"),
        };
        c.output().unwrap()
    };
    let out = classify(Some(home.path()));
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains(&model.display().to_string()), "{err}");
    // Without it, the model of the folder the binary was built in.
    let out = classify(None);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(String::from_utf8_lossy(&out.stdout).contains("get"));
    // The commands' default data (a manifest, a folder of recordings) is the project's, from
    // any folder.
    let out = apprentice()
        .current_dir(elsewhere.path())
        .env_remove("APPRENTICE_HOME")
        .arg("speech-eval")
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(String::from_utf8_lossy(&out.stdout).contains("right and accepted: 102/112"));
}

/// No `--help` refers to documents a user does not have or prints code references.
#[test]
fn help_texts_name_no_internal_documents_or_code() {
    let commands: &[&[&str]] = &[
        &[],
        &["train"],
        &["demo"],
        &["script"],
        &["replay"],
        &["experiment"],
        &["speech-eval"],
        &["recognize"],
        &["listen"],
        &["gesture", "synth"],
        &["gesture", "train"],
        &["gesture", "classify"],
        &["gesture-eval"],
        &["fuse", "train"],
    ];
    for c in commands {
        let out = apprentice().args(*c).arg("--help").output().unwrap();
        assert!(out.status.success(), "{c:?}");
        let text = String::from_utf8_lossy(&out.stdout);
        for bad in ["SPEC", "issue ", "[`", "`]"] {
            assert!(!text.contains(bad), "{c:?} --help says {bad:?}:\n{text}");
        }
    }
}
