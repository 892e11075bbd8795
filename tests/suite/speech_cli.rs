//! The speech channel as a user sees it: `apprentice recognize` and `speech-eval` on the
//! committed recordings, with the real PocketSphinx library and model.

use std::path::{Path, PathBuf};

use assert_cmd::Command;
use predicates::prelude::*;
use serde_json::Value;

use apprentice::advice::Label;
use apprentice::lab::speech_eval::evaluate;
use apprentice::lab::sweeps::{sweep_nbest_costs, verified_point, VerifiedPoint};
use apprentice::speech::audio::read_wav;
use apprentice::speech::manifest::read_manifest;
use apprentice::speech::{
    pocketsphinx, Backend, BackendConfig, ConfidenceParams, ConfidenceRule, Costs, Lexicon,
    NbestAgreement, OneBestAgreement, SpeechChannel, VerifiedAgreement,
};

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn recording(name: &str) -> PathBuf {
    root().join("recordings/speech").join(name)
}

fn apprentice() -> Command {
    let mut c = Command::cargo_bin("apprentice").unwrap();
    c.current_dir(root());
    c
}

#[test]
fn recognize_prints_one_json_object_per_file() {
    let out = apprentice()
        .args(["recognize", "--json"])
        .arg(recording("festival-kal/go_left-1.wav"))
        .arg(recording("festival-ked/clean-2.wav"))
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(
        out.stderr.is_empty(),
        "PocketSphinx's log stays off the terminal"
    );
    let lines: Vec<Value> = String::from_utf8(out.stdout)
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(lines.len(), 2);
    for key in [
        "file",
        "nbest",
        "sentence",
        "distance",
        "label",
        "confidence",
    ] {
        assert!(lines[0].get(key).is_some(), "{key}");
    }
    assert_eq!(lines[0]["label"], "go_left");
    assert_eq!(lines[1]["label"], "clean");
    let nbest = lines[0]["nbest"].as_array().unwrap();
    assert!(!nbest.is_empty() && nbest.len() <= 10);
}

#[test]
fn recognize_text_output_shows_the_evidence() {
    let out = apprentice()
        .arg("recognize")
        .arg(recording("festival-kal/get-1.wav"))
        .output()
        .unwrap();
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(text.contains(" 1. "), "{text}");
    assert!(
        text.contains("matched \"") && text.contains("-> get confidence"),
        "{text}"
    );
    // What decided, and whether it counts: "get" is heard word for word, with the grammar
    // search's sentence and ρ beside it.
    assert!(
        text.contains("decided by the sentence heard word for word, \"get\""),
        "{text}"
    );
    assert!(text.contains("verified \"get\""), "{text}");
    assert!(text.contains(" ρ "), "{text}");
    assert!(text.trim_end().ends_with(": accepted"), "{text}");
}

#[test]
fn bad_wav_files_exit_2_with_a_one_line_message() {
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("noise.wav");
    std::fs::write(&bad, b"not a wave at all").unwrap();
    let out = apprentice().arg("recognize").arg(&bad).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8(out.stderr).unwrap();
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(
        err.contains(&bad.display().to_string()) && err.contains("not a readable WAV"),
        "{err}"
    );
}

#[test]
fn replay_reads_the_sidecar_without_the_recogniser() {
    let out = apprentice()
        .args(["recognize", "--json", "--asr", "replay"])
        .arg(recording("festival-ked/drop-1.wav"))
        .output()
        .unwrap();
    assert!(out.status.success());
    let v: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["backend"], "replay");
    assert_eq!(v["label"], "drop");
    // A recording without a sidecar is bad input, named.
    let dir = tempfile::tempdir().unwrap();
    let wav = dir.path().join("x.wav");
    std::fs::copy(recording("festival-ked/drop-1.wav"), &wav).unwrap();
    let out = apprentice()
        .args(["recognize", "--asr", "replay"])
        .arg(&wav)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("x.nbest.json"));
}

#[test]
fn save_nbest_writes_a_sidecar_that_replay_reproduces() {
    let dir = tempfile::tempdir().unwrap();
    let wav = dir.path().join("u.wav");
    std::fs::copy(recording("festival-kal/go_home-1.wav"), &wav).unwrap();
    let live = apprentice()
        .args(["recognize", "--json", "--save-nbest"])
        .arg(&wav)
        .output()
        .unwrap();
    assert!(live.status.success());
    assert!(dir.path().join("u.nbest.json").exists());
    let replay = apprentice()
        .args(["recognize", "--json", "--asr", "replay"])
        .arg(&wav)
        .output()
        .unwrap();
    let live: Value = serde_json::from_slice(&live.stdout).unwrap();
    let replay: Value = serde_json::from_slice(&replay.stdout).unwrap();
    for key in ["nbest", "sentence", "distance", "label", "confidence"] {
        assert_eq!(live[key], replay[key], "{key}");
    }
}

#[test]
fn speech_eval_prints_the_confusion_matrix_and_rejection() {
    let out = apprentice().arg("speech-eval").output().unwrap();
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(text.contains("confusion matrix"), "{text}");
    for speaker in ["festival-kal", "festival-ked", "espeak-en-us"] {
        assert!(text.contains(speaker), "{text}");
    }
    assert!(text.contains("unrelated rejected: "), "{text}");
}

#[test]
fn the_committed_recordings_meet_the_accuracy_target() {
    // The sidecars hold PocketSphinx's open-vocabulary N-best lists, so this checks DOCKS and
    // the lexicon against the recordings without decoding them again.
    let items = read_manifest(&root().join("recordings/speech/manifest.tsv")).unwrap();
    assert_eq!(
        items.iter().filter(|i| i.label.is_some()).count(),
        4 * 7 * 4
    );
    assert!(items.iter().filter(|i| i.label.is_none()).count() >= 10);
    let mut ch = SpeechChannel::new(Backend::Replay).unwrap();
    let report = evaluate(&mut ch, &items);
    assert!(report.failures.is_empty(), "{:?}", report.failures);
    let festival = report.accuracy_of("festival");
    assert!(festival >= 0.9, "festival accuracy {festival}");
    let (rejected, total) = report.ood_rejection();
    assert!(
        rejected * 2 > total,
        "unrelated rejected {rejected}/{total}"
    );
}

#[test]
fn the_verified_rule_is_the_whole_tuning_sets_choice() {
    // θρ and the spotted check: the best share of commands right and accepted plus share of
    // unrelated sentences rejected over the whole tuning set (eleven voices, none of them held
    // out), against θρ alone and against each gate moved a step.
    let items = read_manifest(&root().join("recordings/speech/tune-all.tsv")).unwrap();
    let voices: std::collections::BTreeSet<&str> =
        items.iter().map(|i| i.speaker.as_str()).collect();
    assert_eq!(voices.len(), 11, "{voices:?}");
    assert!(
        voices
            .iter()
            .all(|v| !v.starts_with("flite") && !v.starts_with("piper")),
        "{voices:?}"
    );
    let p = ConfidenceParams::default();
    let mut ch = SpeechChannel::new(Backend::Replay).unwrap();
    let report = evaluate(&mut ch, &items);
    assert!(report.failures.is_empty(), "{:?}", report.failures);
    let at =
        |theta: f64, agreement: VerifiedAgreement| verified_point(&report, &p, theta, agreement);
    let chosen = at(p.ratio_threshold, p.agreement);
    // What the channel itself decides is what the sweep counts.
    assert_eq!(
        (report.right_and_accepted(), report.ood_rejection().0),
        (chosen.right, chosen.rejected)
    );
    assert_eq!((chosen.right, chosen.rejected), (205, 54));
    let beats = |other: VerifiedPoint, what: &str| {
        assert!(
            other.criterion() <= chosen.criterion(),
            "{what}: {other:?} against {chosen:?}"
        );
    };
    for theta in [-2.0, -1.0, -0.45, 0.0, 1.0, 2.0, 2.5, 3.0, 4.0, 6.0] {
        beats(at(theta, VerifiedAgreement::OFF), "θρ alone");
    }
    let (agree, list) = (p.agreement.agree.unwrap(), p.agreement.nbest_agree.unwrap());
    for d in [-1.0, 1.0] {
        beats(at(p.ratio_threshold + d, p.agreement), "θρ moved");
        let moves = [
            (
                VerifiedAgreement {
                    nbest_agree: Some(NbestAgreement {
                        ratio_below: list.ratio_below.map(|b| b + d),
                        ..list
                    }),
                    ..p.agreement
                },
                "the N-best gate's ρ bound moved",
            ),
            (
                VerifiedAgreement {
                    nbest_agree: Some(NbestAgreement {
                        min_confidence: list.min_confidence + d / 10.0,
                        ..list
                    }),
                    ..p.agreement
                },
                "the N-best gate's c moved",
            ),
            (
                VerifiedAgreement {
                    agree: Some(OneBestAgreement {
                        min_gamma: agree.min_gamma + d / 10.0,
                        ..agree
                    }),
                    ..p.agreement
                },
                "the 1-best gate's γ moved",
            ),
        ];
        for (moved, what) in moves {
            beats(at(p.ratio_threshold, moved), what);
        }
    }
    for without in [
        VerifiedAgreement {
            agree: None,
            ..p.agreement
        },
        VerifiedAgreement {
            nbest_agree: None,
            ..p.agreement
        },
    ] {
        let w = at(p.ratio_threshold, without);
        assert!(
            w.criterion() < chosen.criterion(),
            "{w:?} against {chosen:?}"
        );
    }
}

#[test]
fn the_nbest_rules_costs_are_the_whole_tuning_sets_choice() {
    let items = read_manifest(&root().join("recordings/speech/tune-all.tsv")).unwrap();
    let p = ConfidenceParams::default();
    let mut ch = SpeechChannel::new(Backend::Replay).unwrap();
    let rows = sweep_nbest_costs(&mut ch, &items, &p);
    assert_eq!(rows[0].0, p.nbest_costs, "{rows:?}");
    assert_ne!(p.nbest_costs, Costs::LEVENSHTEIN);
    let lev = rows.iter().find(|r| r.0 == Costs::LEVENSHTEIN).unwrap();
    // More commands right and accepted than the paper's distance, as many rejected.
    assert!(rows[0].1 > lev.1 && rows[0].3 >= lev.3, "{rows:?}");
}

#[test]
fn the_grammar_backend_only_hears_command_sentences_and_shares_the_model() {
    // One slot for both channels: the first loads the model, the second uses it.
    let (config, mut model) = (BackendConfig::default(), None);
    let lexicon = || Lexicon::bundled().clone();
    let mut open =
        SpeechChannel::with_model(Backend::Pocketsphinx, &config, lexicon(), &mut model).unwrap();
    let mut grammar =
        SpeechChannel::with_model(Backend::Grammar, &config, lexicon(), &mut model).unwrap();
    let sentences: Vec<String> = grammar
        .lexicon()
        .commands
        .iter()
        .map(|c| c.text.clone())
        .collect();
    // Unrelated speech: either some command sentences, or no complete sentence at all.
    for ood in [
        "festival-kal/ood-1.wav",
        "festival-ked/ood-2.wav",
        "festival-slt/ood-3.wav",
    ] {
        match grammar.recognize_wav(&recording(ood)) {
            Ok(g) => assert!(
                g.nbest.iter().all(|h| sentences.contains(&h.text)),
                "{:?}",
                g.nbest
            ),
            Err(e) => assert!(
                e.to_string().contains("no complete command sentence"),
                "{e}"
            ),
        }
    }

    let right = recording("festival-kal/go_right-1.wav");
    assert_eq!(open.recognize_wav(&right).unwrap().label, Label::GO_RIGHT);
    let g = grammar.recognize_wav(&right).unwrap();
    assert_eq!(g.label, Label::GO_RIGHT);
    assert_eq!(g.distance, 0);
    assert_eq!(
        model.expect("loaded by the first channel").loads(),
        1,
        "one decoder for both channels' files"
    );
}

#[test]
fn a_channel_decodes_files_and_live_utterances_on_one_model_and_keeps_its_live_decoders() {
    // What the screen does: one channel for files and the microphone, on one model.
    let mut model = None;
    let mut ch = SpeechChannel::with_model(
        Backend::Pocketsphinx,
        &BackendConfig::default(),
        Lexicon::bundled().clone(),
        &mut model,
    )
    .unwrap();
    let model = model.expect("loaded by the channel");
    assert_eq!(model.loads(), 1, "the decoder for files");
    let wav = recording("festival-kal/go_left-2.wav");
    let audio = read_wav(&wav).unwrap();
    let mono: Vec<f32> = audio
        .samples
        .iter()
        .map(|&s| f32::from(s) / 32768.0)
        .collect();
    for _ in 0..2 {
        let mut live = ch.live(16_000).unwrap();
        for chunk in mono.chunks(1600) {
            live.push(chunk).unwrap();
        }
        let (r, _) = live.finish().unwrap();
        assert_eq!(r.label, Label::GO_LEFT, "{:?}", r.nbest);
        assert!(r.verdict.is_some(), "both live searches ran: {r:?}");
        assert_eq!(ch.recognize_wav(&wav).unwrap().label, Label::GO_LEFT);
    }
    // The two microphone decoders (open and domain search) loaded once, for the first
    // utterance, and served the second.
    assert_eq!(model.loads(), 3);
}

#[test]
fn a_cloud_backend_without_a_key_is_a_clear_error() {
    let out = apprentice()
        .args(["recognize", "--asr", "google"])
        .arg(recording("festival-kal/go_left-1.wav"))
        .env_remove("GOOGLE_API_KEY")
        .env_remove("APPRENTICE_GOOGLE_API_KEY")
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("APPRENTICE_GOOGLE_API_KEY"));
}

#[test]
fn decoding_does_not_depend_on_what_was_decoded_before() {
    let mut ch = SpeechChannel::new(Backend::Pocketsphinx).unwrap();
    let a = recording("festival-ked/get-2.wav");
    let first = ch.recognize_wav(&a).unwrap();
    ch.recognize_wav(&recording("espeak-en-us/ood-3.wav"))
        .unwrap();
    ch.recognize_wav(&recording("festival-slt/go_home-4.wav"))
        .unwrap();
    assert_eq!(ch.recognize_wav(&a).unwrap(), first);
    // And the committed sidecar holds exactly what the live decoder says now, the domain
    // search included, so replay reproduces the product's decision without a decoder.
    let mut replay = SpeechChannel::new(Backend::Replay).unwrap();
    let replayed = replay.recognize_wav(&a).unwrap();
    assert_eq!(replayed.nbest, first.nbest);
    assert!(first.verdict.is_some(), "{first:?}");
    assert_eq!(replayed.verdict, first.verdict);
    assert_eq!(
        (
            replayed.rule,
            replayed.label,
            replayed.confidence,
            replayed.accepted
        ),
        (
            ConfidenceRule::Verified,
            first.label,
            first.confidence,
            first.accepted
        )
    );
}

#[test]
fn the_product_rule_rejects_unrelated_speech_the_grammar_forces_onto_a_command() {
    // Real decoder, both searches: "what time is it" (festival kal) becomes some command
    // sentence in the grammar, but far worse acoustically than what the open vocabulary
    // heard; "go right" fits the grammar as well as the open vocabulary.
    let mut ch = SpeechChannel::new(Backend::Pocketsphinx).unwrap();
    let ood = ch
        .recognize_wav(&recording("festival-kal/ood-1.wav"))
        .unwrap();
    let v = ood.verdict.as_deref().expect("the domain search ran");
    assert!(v.label.is_some() && v.ratio < -5.0, "{v:?}");
    assert!(!ood.accepted && ood.advice().is_none(), "{ood:?}");
    let right = ch
        .recognize_wav(&recording("festival-kal/go_right-1.wav"))
        .unwrap();
    assert_eq!(
        (right.label, right.accepted),
        (Label::GO_RIGHT, true),
        "{right:?}"
    );
    let theta = apprentice::speech::ConfidenceParams::default().ratio_threshold;
    assert!(right.verdict.as_deref().is_some_and(|v| v.ratio > theta));
}

#[test]
fn a_pause_inside_a_command_does_not_make_the_open_path_fit_better_than_possible() {
    // "right please" with a pause between the words (espeak-ng klatt2): PocketSphinx's open
    // vocabulary puts a sentence start <s> in the pause and reports it with a positive
    // acoustic score. Counted as it is, the free path fitted 144 units a frame better than
    // any path can, ρ was −164 and the right command was rejected.
    let mut ch = SpeechChannel::new(Backend::Pocketsphinx).unwrap();
    let r = ch
        .recognize_wav(&recording(
            "tune-voices/espeak-en-us-klatt2/go_right-2-clean.wav",
        ))
        .unwrap();
    let v = r.verdict.as_deref().expect("the domain search ran");
    assert_eq!(v.sentence, "right please");
    assert!(v.ratio > 0.0, "{v:?}");
    assert!((r.label, r.accepted) == (Label::GO_RIGHT, true), "{r:?}");
    // No committed sidecar holds a path that fits better than every frame's best senone.
    for m in ["tune-all.tsv", "heldout.tsv", "heldout-joe.tsv"] {
        for item in read_manifest(&recording(m)).unwrap() {
            let side = item.file.with_extension("nbest.json");
            let json: Value =
                serde_json::from_str(&std::fs::read_to_string(&side).unwrap()).unwrap();
            for key in ["acoustic", "open_acoustic"] {
                let a = json["domain"][key].as_f64().unwrap();
                assert!(a <= 0.0, "{}: {key} {a}", side.display());
            }
        }
    }
}

#[test]
fn the_speech_enhancer_is_on_by_default_and_can_be_switched_off() {
    // White noise at 10 dB SNR: "move right" is heard whole only after enhancement.
    let noisy = recording("tune/festival-kal/go_right-2-white10.wav");
    let run = |setting: Option<&str>| {
        let mut c = apprentice();
        c.args(["recognize", "--json"]).arg(&noisy);
        match setting {
            Some(v) => c.env("APPRENTICE_DENOISE", v),
            None => c.env_remove("APPRENTICE_DENOISE"),
        };
        c.output().unwrap()
    };
    let first = |out: std::process::Output| -> String {
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let v: Value = serde_json::from_slice(&out.stdout).unwrap();
        v["nbest"][0]["text"].as_str().unwrap().to_string()
    };
    assert_eq!(first(run(None)), "move right");
    assert_eq!(first(run(Some("on"))), "move right");
    assert_eq!(first(run(Some("off"))), "right");
    // A setting the enhancer does not know is a clear error before anything is decoded.
    let out = run(Some("floor=deep"));
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("APPRENTICE_DENOISE=floor=deep") && err.contains("not a number"),
        "{err}"
    );
}

#[test]
fn listen_without_an_input_device_is_a_clear_error_and_alsa_stays_quiet() {
    // An ALSA configuration whose default device leads nowhere; alsa-lib itself complains
    // ("ALSA lib pcm.c: Unknown PCM nosuchpcm", as `arecord` shows), but not to our terminal.
    let dir = tempfile::tempdir().unwrap();
    let conf = dir.path().join("asound.conf");
    std::fs::write(
        &conf,
        "pcm.!default { type plug slave.pcm \"nosuchpcm\" }\n",
    )
    .unwrap();
    let out = apprentice()
        .args(["listen", "--max-seconds", "1"])
        .env("ALSA_CONFIG_PATH", &conf)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8(out.stderr).unwrap();
    assert!(
        err.contains("apprentice: microphone: no usable input device"),
        "{err}"
    );
    assert!(!err.contains("ALSA lib"), "{err}");
}

#[test]
fn the_decoder_log_goes_to_a_file_when_asked_and_nowhere_else() {
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("pocketsphinx.log");
    let out = apprentice()
        .args(["recognize", "--json"])
        .arg(recording("festival-slt/go_home-1.wav"))
        .env("APPRENTICE_POCKETSPHINX_LOG", &log)
        .output()
        .unwrap();
    assert!(out.status.success());
    assert!(
        out.stderr.is_empty(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = std::fs::read_to_string(&log).unwrap();
    assert!(text.contains("INFO"), "the library's log is in the file");
}

/// A copy of the installed model (its acoustic model copied, the rest linked), then `damage`.
fn damaged_model(dir: &Path, damage: impl Fn(&Path)) -> PathBuf {
    let from = Path::new(pocketsphinx::DEFAULT_MODEL);
    let model = dir.join("model");
    std::fs::create_dir_all(model.join("en-us")).unwrap();
    for rel in ["en-us.lm.bin", "cmudict-en-us.dict"] {
        std::os::unix::fs::symlink(from.join(rel), model.join(rel)).unwrap();
    }
    for entry in std::fs::read_dir(from.join("en-us")).unwrap() {
        let p = entry.unwrap().path();
        std::fs::copy(&p, model.join("en-us").join(p.file_name().unwrap())).unwrap();
    }
    damage(&model);
    model
}

#[test]
fn a_damaged_model_is_an_error_quoting_the_decoder_not_an_exit() {
    let dir = tempfile::tempdir().unwrap();
    let wav = recording("espeak-en-us/abort-1.wav");
    // Truncated acoustic model: found by the check, before the library.
    let cut = damaged_model(&dir.path().join("cut"), |m| {
        let p = m.join("en-us/means");
        let b = std::fs::read(&p).unwrap();
        std::fs::write(&p, &b[..b.len() - 1000]).unwrap();
    });
    apprentice()
        .env("APPRENTICE_POCKETSPHINX_MODEL", &cut)
        .arg("recognize")
        .arg(&wav)
        .assert()
        .failure()
        .stderr(predicate::str::contains("en-us/means: truncated"));
    // A language model that is not one: the library refuses it; its log is quoted.
    let junk = damaged_model(&dir.path().join("junk"), |m| {
        let p = m.join("en-us.lm.bin");
        std::fs::remove_file(&p).unwrap();
        std::fs::write(&p, vec![7u8; 4096]).unwrap();
    });
    apprentice()
        .env("APPRENTICE_POCKETSPHINX_MODEL", &junk)
        .arg("recognize")
        .arg(&wav)
        .assert()
        .failure()
        .stderr(
            predicate::str::contains("could not load its model; decoder log: ERROR")
                .and(predicate::str::contains("en-us.lm.bin")),
        );
}

#[test]
fn decoder_options_from_the_environment_replace_built_in_ones_or_are_refused_clearly() {
    let wav = recording("espeak-en-us/abort-1.wav");
    // A built-in option given again replaces it (the library would refuse a duplicate).
    apprentice()
        .env("APPRENTICE_POCKETSPHINX_ARGS", "-maxhmmpf 3000")
        .arg("recognize")
        .arg(&wav)
        .assert()
        .success();
    apprentice()
        .env("APPRENTICE_POCKETSPHINX_ARGS", "-bogus 1")
        .arg("recognize")
        .arg(&wav)
        .assert()
        .failure()
        .stderr(
            predicate::str::contains("rejected its configuration; decoder log: ERROR")
                .and(predicate::str::contains("-bogus")),
        );
}

#[test]
fn the_microphones_decoders_verify_with_their_own_ratio_threshold() {
    // Fed as the microphone feeds it (0.1 s chunks, then the end-pointer's silence), a command
    // is verified with θρ of the live decoders; the same audio decoded whole, with the files'
    // (the heard-word-for-word rule off: it would take a "go right" heard at 1 either way).
    let p = ConfidenceParams {
        heard_word_for_word: None,
        ..ConfidenceParams::default()
    };
    let mut ch = SpeechChannel::new(Backend::Pocketsphinx)
        .unwrap()
        .with_params(p);
    let audio =
        apprentice::speech::audio::read_wav(&recording("festival-kal/go_right-1.wav")).unwrap();
    let mut samples: Vec<f32> = audio
        .samples
        .iter()
        .map(|&s| f32::from(s) / 32768.0)
        .collect();
    samples.extend(std::iter::repeat_n(0.0, 8_000));
    let mut live = ch.live(16_000).unwrap();
    for chunk in samples.chunks(1_600) {
        live.push(chunk).unwrap();
    }
    let (r, _) = live.finish().unwrap();
    assert!(p.live_ratio_threshold > p.ratio_threshold);
    let v = r.verdict.as_ref().expect("both searches ran");
    assert_eq!(v.label, Some(Label::GO_RIGHT));
    // The verified rule's decision at θρ (its gates move with θρ).
    let at = |v: &apprentice::speech::Verdict, theta: f64| {
        let q = ConfidenceParams {
            ratio_threshold: theta,
            ..p
        };
        v.decision_under(&q).map(|(_, c)| c).unwrap()
    };
    assert!(
        (r.confidence.value() - at(v, p.live_ratio_threshold)).abs() < 1e-9,
        "{} against {} (live θρ) and {} (files' θρ)",
        r.confidence.value(),
        at(v, p.live_ratio_threshold),
        at(v, p.ratio_threshold)
    );
    assert!(at(v, p.live_ratio_threshold) != at(v, p.ratio_threshold));
    let file = ch.recognize_audio(&audio).unwrap();
    let fv = file.verdict.as_ref().expect("both searches ran");
    assert!((file.confidence.value() - at(fv, p.ratio_threshold)).abs() < 1e-9);
}
