//! Fusion as a user sees it: the committed neuron, the one interface, the command line.

use std::path::Path;

use apprentice::advice::{Confidence, Label, Modality, Recognition};
use apprentice::error::InputError;
use apprentice::fusion::model::{model_confidence, single_modality_value, Case};
use apprentice::fusion::neuron::{FusionNeuron, Training};
use apprentice::fusion::{Fuser, FusionError, Method, DEFAULT_NEURON_PATH};
use assert_cmd::Command;
use predicates::prelude::*;

fn conf(c: f64) -> Confidence {
    Confidence::new(c).unwrap()
}

fn recognition(label: Label, c: f64) -> Recognition {
    // The label's score is its confidence, the rest shares what is left over the advice classes.
    let mut scores = [(1.0 - c) / 6.0; 8];
    scores[Label::Still.index()] = 0.0;
    scores[label.index()] = c;
    Recognition {
        label,
        confidence: conf(c),
        scores,
    }
}

fn apprentice() -> Command {
    Command::cargo_bin("apprentice").unwrap()
}

#[test]
fn the_committed_neuron_meets_the_error_target_on_the_validation_grid() {
    let neuron = FusionNeuron::bundled();
    assert_eq!(
        neuron.training().grid,
        20,
        "trained on the paper's 20×20 grid"
    );
    for case in Case::ALL {
        let e = neuron.errors(case, 100);
        assert!(e.mean <= 0.03, "{case:?}: mean error {}", e.mean);
        assert!(e.max <= 0.1, "{case:?}: max error {}", e.max);
    }
}

#[test]
fn the_committed_file_is_the_neuron_built_into_the_program() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let loaded = FusionNeuron::load(&root.join(DEFAULT_NEURON_PATH)).unwrap();
    assert_eq!(loaded, FusionNeuron::bundled());
}

// Three seconds in release, a minute or more in debug; determinism is also unit-tested.
#[test]
#[cfg_attr(debug_assertions, ignore)]
fn retraining_with_the_recorded_parameters_reproduces_the_committed_neuron() {
    let committed = FusionNeuron::bundled();
    let retrained = FusionNeuron::train(committed.training());
    for (a, b) in [
        (committed.neuron(Case::Agree), retrained.neuron(Case::Agree)),
        (
            committed.neuron(Case::Differ),
            retrained.neuron(Case::Differ),
        ),
    ] {
        let diff = (&a.weights - &b.weights)
            .iter()
            .map(|c| c.norm())
            .fold(0.0, f64::max);
        assert!(diff < 1e-9, "{diff}");
    }
}

#[test]
fn every_method_fuses_through_one_interface() {
    let go_left = recognition(Label::GO_LEFT, 0.8);
    let also_left = recognition(Label::GO_LEFT, 0.6);
    let drop = recognition(Label::DROP, 0.9);
    let still = recognition(Label::Still, 1.0);
    assert!("vote".parse::<Method>().is_err());
    for method in [Method::Model, Method::Neuron, Method::Iop] {
        let f = Fuser::new(method);
        assert_eq!(f.method(), method);
        assert_eq!(method.to_string().parse::<Method>(), Ok(method));
        assert_eq!(f.fuse(None, None), None, "{method}");
        assert_eq!(f.fuse(None, Some(&still)), None, "{method}");
        let agree = f.fuse(Some(&go_left), Some(&also_left)).unwrap();
        assert_eq!(agree.label, Label::GO_LEFT, "{method}");
        assert_eq!(agree.modality, Modality::Fused);
        let alone = f.fuse(Some(&go_left), Some(&still)).unwrap();
        assert_eq!(alone.label, Label::GO_LEFT);
        assert!(
            agree.confidence > alone.confidence,
            "{method}: agreement strengthens"
        );
        let differ = f.fuse(Some(&go_left), Some(&drop)).unwrap();
        assert_eq!(
            differ.label,
            Label::DROP,
            "{method}: the more confident wins"
        );
        assert!(
            differ.confidence < alone.confidence,
            "{method}: conflict weakens"
        );
    }
}

#[test]
fn model_and_neuron_agree_on_the_paper_cases() {
    let (model, neuron) = (Fuser::new(Method::Model), Fuser::new(Method::Neuron));
    for (la, a, lv, v) in [
        (Label::GET, 0.8, Label::GET, 0.9),
        (Label::GET, 1.0, Label::GET, 1.0),
        (Label::GO_LEFT, 0.3, Label::DROP, 0.9),
        (Label::CLEAN, 0.7, Label::ABORT, 0.7),
        (Label::ABORT, 0.6, Label::Still, 0.0),
    ] {
        let m = model.fuse_pair(la, conf(a), lv, conf(v)).unwrap();
        let n = neuron.fuse_pair(la, conf(a), lv, conf(v)).unwrap();
        assert_eq!(m.label, n.label);
        assert!((m.confidence.value() - n.confidence.value()).abs() < 0.03);
    }
    let alone = model
        .fuse_pair(Label::ABORT, conf(0.6), Label::Still, conf(0.0))
        .unwrap();
    assert_eq!(alone.confidence.value(), single_modality_value(0.6));
    let both = model
        .fuse_pair(Label::GET, conf(1.0), Label::GET, conf(1.0))
        .unwrap();
    assert_eq!(both.confidence, Confidence::ONE);
}

#[test]
fn a_saved_neuron_loads_back_and_bad_files_are_input_errors() {
    let dir = tempfile::tempdir().unwrap();
    let small = Training {
        epochs: 2,
        ..*FusionNeuron::bundled().training()
    };
    let neuron = FusionNeuron::train(&small);
    let path = dir.path().join("sub/neuron.json");
    neuron.save(&path).unwrap();
    let loaded = FusionNeuron::load(&path).unwrap();
    assert_eq!(loaded.training(), neuron.training());
    for case in Case::ALL {
        for (a, v) in [(0.0, 0.0), (0.3, 0.8), (1.0, 0.5)] {
            let (x, y) = (loaded.output(case, a, v), neuron.output(case, a, v));
            assert!(
                (x - y).norm() < 1e-12,
                "JSON keeps the weights to the last digit or so"
            );
        }
    }

    let input_error = |text: &str| -> InputError {
        let p = dir.path().join("bad.json");
        std::fs::write(&p, text).unwrap();
        match FusionNeuron::load(&p) {
            Err(FusionError::Input(e)) => {
                assert_eq!(e.path, p);
                e
            }
            other => panic!("expected an input error, got {other:?}"),
        }
    };
    assert!(input_error("{ not json")
        .message
        .contains("not a fusion neuron"));
    let json = std::fs::read_to_string(&path).unwrap();
    let v2 = json.replacen("\"format_version\": 1", "\"format_version\": 2", 1);
    assert!(input_error(&v2).message.contains("format_version 2"));
    let mut value: serde_json::Value = serde_json::from_str(&json).unwrap();
    value["training"]["encoding"]["harmonics"] = 3.into();
    let e = input_error(&value.to_string());
    assert!(
        e.message.contains("agree.weights is 21×21, expected 13×13"),
        "{e}"
    );
    let mut value: serde_json::Value = serde_json::from_str(&json).unwrap();
    value["differ"]["weights"][1] = 49.into();
    value["differ"]["weights"][2] = 9.into();
    let e = input_error(&value.to_string());
    assert!(e.message.contains("differ.weights is 49×9"), "{e}");
    let missing = dir.path().join("missing.json");
    assert!(matches!(
        FusionNeuron::load(&missing),
        Err(FusionError::Input(_))
    ));
}

#[test]
fn cli_fuses_a_pair_by_each_method() {
    let expect = model_confidence(Case::Agree, 0.8, 0.6);
    apprentice()
        .args(["fuse", "go_left", "0.8", "go_left", "0.6"])
        .assert()
        .success()
        .stdout(format!("go_left {expect:.4}\n"));
    let out = apprentice()
        .args([
            "fuse", "go_left", "0.8", "go_left", "0.6", "--method", "neuron",
        ])
        .output()
        .unwrap();
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    let (label, value) = text.trim().split_once(' ').unwrap();
    assert_eq!(label, "go_left");
    assert!(
        (value.parse::<f64>().unwrap() - expect).abs() < 0.03,
        "{text}"
    );
    apprentice()
        .args(["fuse", "go_left", "0.3", "drop", "0.9", "--method", "iop"])
        .assert()
        .success()
        .stdout(predicate::str::starts_with("drop 0."));
    apprentice()
        .args(["fuse", "still", "0", "still", "1"])
        .assert()
        .success()
        .stdout("none\n");
}

#[test]
fn cli_rejects_malformed_values_with_status_2() {
    for (args, says) in [
        (vec!["go_left", "1.5", "drop", "0.2"], "not in [0, 1]"),
        (vec!["go_left", "high", "drop", "0.2"], "is not a number"),
        (vec!["left", "0.5", "drop", "0.2"], "unknown label \"left\""),
        (vec!["go_left", "0.5", "drop"], "CONF_V"),
        (
            vec!["go_left", "0.5", "drop", "0.2", "--method", "vote"],
            "vote",
        ),
    ] {
        apprentice()
            .arg("fuse")
            .args(&args)
            .assert()
            .code(2)
            .stderr(predicate::str::contains(says));
    }
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("neuron.json");
    std::fs::write(&bad, "[]").unwrap();
    apprentice()
        .args(["fuse", "eval", "--neuron"])
        .arg(&bad)
        .assert()
        .code(2)
        .stderr(predicate::str::contains(bad.display().to_string()));
}

#[test]
fn cli_trains_and_evaluates_a_neuron() {
    let dir = tempfile::tempdir().unwrap();
    let model = dir.path().join("n.json");
    apprentice()
        .args([
            "fuse",
            "train",
            "--epochs",
            "3",
            "--harmonics",
            "2",
            "--out",
        ])
        .arg(&model)
        .assert()
        .success()
        .stdout(predicate::str::contains("valid 100²"));
    let trained = FusionNeuron::load(&model).unwrap();
    assert_eq!(trained.training().epochs, 3);
    assert_eq!(trained.training().encoding.harmonics, 2);
    let out = dir.path().join("eval");
    apprentice()
        .args(["fuse", "eval", "--out"])
        .arg(&out)
        .assert()
        .success()
        .stdout(
            predicate::str::is_match(r"agree +valid 100² +0\.00\d+")
                .unwrap()
                .and(
                    predicate::str::is_match(r"quantisation error e_q .* average 0\.0\d+").unwrap(),
                ),
        );
    let png = std::fs::read(out.join("fig6.png")).unwrap();
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
    let svg = std::fs::read_to_string(out.join("fig6.svg")).unwrap();
    assert!(svg.contains("<svg") && svg.contains("neuron, different labels"));
}

#[test]
fn fuse_train_validates_its_options_and_never_replaces_a_neuron_by_default() {
    let dir = tempfile::tempdir().unwrap();
    for (flag, value, said) in [
        ("--delta", "0", "--delta 0"),
        ("--delta", "NaN", "--delta NaN"),
        ("--rate", "-1", "--rate -1"),
        ("--rate", "inf", "--rate inf"),
        ("--harmonics", "0", "--harmonics 0"),
        ("--harmonics", "1000", "--harmonics 1000"),
    ] {
        apprentice()
            .current_dir(dir.path())
            .args(["fuse", "train", "--epochs", "1", &format!("{flag}={value}")])
            .assert()
            .code(2)
            .stderr(predicate::str::contains(said));
    }
    // Without --out: a new file under out/, each time.
    for _ in 0..2 {
        apprentice()
            .current_dir(dir.path())
            .args(["fuse", "train", "--epochs", "1", "--harmonics", "1"])
            .assert()
            .success();
    }
    assert!(dir.path().join("out/fusion-neuron.json").is_file());
    assert!(dir.path().join("out/fusion-neuron-2.json").is_file());
    // An existing --out (the committed neuron, say) only with --force.
    let committed = dir.path().join("models/fusion-neuron.json");
    std::fs::create_dir_all(committed.parent().unwrap()).unwrap();
    std::fs::write(&committed, "committed").unwrap();
    let train = |force: bool| {
        let mut c = apprentice();
        c.current_dir(dir.path())
            .args([
                "fuse",
                "train",
                "--epochs",
                "1",
                "--harmonics",
                "1",
                "--out",
            ])
            .arg(&committed);
        if force {
            c.arg("--force");
        }
        c.assert()
    };
    train(false)
        .code(2)
        .stderr(predicate::str::contains("exists already"));
    assert_eq!(std::fs::read_to_string(&committed).unwrap(), "committed");
    train(true).success();
    assert!(FusionNeuron::load(&committed).is_ok());
}
