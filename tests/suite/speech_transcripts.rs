//! `speech-eval --transcripts`: a Whisper server's stored transcripts replayed from the command
//! line, without the server (recordings/speech/whisper/, docs/speech.md).

use std::path::Path;

use assert_cmd::Command;

fn apprentice() -> Command {
    let mut c = Command::cargo_bin("apprentice").unwrap();
    c.current_dir(env!("CARGO_MANIFEST_DIR"));
    c
}

/// `speech-eval` of tiny.en's transcripts of the tuning set with one more flag: its output.
fn tuning_set_through_tiny_en(flag: &str) -> String {
    let out = apprentice()
        .args([
            "speech-eval",
            "--transcripts",
            "recordings/speech/whisper/tiny.en.tsv",
            "--manifest",
            "recordings/speech/tune.tsv",
            flag,
        ])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).into_owned()
}

#[test]
fn the_stored_transcripts_replay_and_the_one_best_rule_is_swept() {
    let text = tuning_set_through_tiny_en("--sweep-one-best");
    assert!(text.contains("backend transcripts"), "{text}");
    // The sweep's best setting on the tuning set is the default (how it was chosen).
    let best = text
        .lines()
        .find(|l| l.trim_start().starts_with("1 "))
        .unwrap_or_default();
    let d = apprentice::speech::OneBestParams::default();
    assert!(
        best.contains(&format!(
            "γ ≥ {:.2}  margin ≥ {:.2}",
            d.min_gamma, d.min_margin
        )),
        "{best}"
    );
    assert!(text.contains("by condition"), "{text}");
    assert!(
        text.contains(
            "transcripts of the commands (the 1-best against the manifest's text): word error rate"
        ),
        "{text}"
    );
}

#[test]
fn the_one_best_matching_is_the_tuning_sweeps_choice() {
    let text = tuning_set_through_tiny_en("--sweep-matching");
    let rows: Vec<&str> = text
        .lines()
        .skip_while(|l| !l.starts_with("1-best matching"))
        .skip(1)
        .take_while(|l| l.starts_with("  "))
        .collect();
    let d = apprentice::speech::OneBestParams::default();
    let (insertion, outside) = d.matching.quarters();
    let setting = format!(
        "insertion {insertion}/4  outside {outside}/4  γ ≥ {:.2}  margin ≥ {:.2}",
        d.min_gamma, d.min_margin
    );
    // The best setting is the default; the paper's matching at the same thresholds ranks
    // below it (its rank is printed after the best ones, `#N`).
    assert!(rows[0].contains(&setting), "{setting}\n{text}");
    let paper = rows
        .iter()
        .filter(|r| r.trim_start().starts_with('#'))
        .find(|r| r.contains("insertion 4/4  outside 4/4  "));
    assert!(
        paper.is_some_and(|r| !r.trim_start().starts_with("#1 ")),
        "{text}"
    );
}

#[test]
fn a_bad_transcripts_file_is_bad_input_naming_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let tsv = dir.path().join("t.tsv");
    std::fs::write(
        &tsv,
        "file\ttext\tavg_logprob\tno_speech_prob\nx.wav\tgo\tmuch\t0\n",
    )
    .unwrap();
    let out = apprentice()
        .args(["speech-eval", "--transcripts"])
        .arg(&tsv)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("t.tsv") && err.contains(":2"), "{err}");
    // A recording the file does not hold is counted as a failure, named.
    std::fs::write(&tsv, "file\ttext\tavg_logprob\tno_speech_prob\n").unwrap();
    let out = apprentice()
        .args(["speech-eval", "--transcripts"])
        .arg(&tsv)
        .args(["--manifest", "recordings/speech/manifest.tsv"])
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("no transcript of"), "{text}");
    assert!(Path::new(&tsv).exists());
}
