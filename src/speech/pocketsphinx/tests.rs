use super::decoder::tidy_nbest;
use super::*;
use crate::speech::NBEST;
use std::path::Path;

#[test]
fn nbest_is_deduplicated_sorted_and_cut_at_ten() {
    let mut lattice = vec![
        ("<s> go lift </s>".to_string(), -300),
        ("go lift".to_string(), -290),
        ("<sil>".to_string(), -10),
        ("go left".to_string(), -250),
    ];
    for i in 0..20 {
        lattice.push((format!("word{i}"), -400 - i));
    }
    // The decoder's best comes first with its lattice score, not its own.
    let n = tidy_nbest(Some(("<s> go left </s>".into(), -6000)), lattice.clone());
    assert_eq!(n.len(), NBEST);
    assert_eq!(n[0], Hypothesis::new("go left", Some(-250.0)));
    assert_eq!(n[1], Hypothesis::new("go lift", Some(-290.0)));
    assert!(n[1..].windows(2).all(|w| w[0].score >= w[1].score));
    // A best hypothesis the lattice lacks takes the best path's score.
    let n = tidy_nbest(Some(("go right".into(), -6000)), lattice);
    assert_eq!(n[0], Hypothesis::new("go right", Some(-250.0)));
    assert_eq!(n[1].text, "go left");
    assert!(tidy_nbest(Some(("<sil>".into(), -1)), vec![]).is_empty());
}

/// A copy of the installed model with `damage` done to it (links for the untouched files).
fn damaged_model(dir: &Path, damage: &dyn Fn(&Path)) -> PathBuf {
    let model = dir.join("model");
    std::fs::create_dir_all(model.join("en-us")).unwrap();
    let from = Path::new(DEFAULT_MODEL);
    for rel in ["en-us.lm.bin", "cmudict-en-us.dict"] {
        std::os::unix::fs::symlink(from.join(rel), model.join(rel)).unwrap();
    }
    for entry in std::fs::read_dir(from.join("en-us")).unwrap() {
        let p = entry.unwrap().path();
        std::fs::copy(&p, model.join("en-us").join(p.file_name().unwrap())).unwrap();
    }
    damage(&model.join("en-us"));
    model
}

#[test]
fn the_installed_model_passes_its_check() {
    check_model(Path::new(DEFAULT_MODEL)).unwrap();
}

#[test]
fn truncated_or_missing_model_files_are_named_before_the_library_sees_them() {
    let dir = tempfile::tempdir().unwrap();
    let cut = |name: &'static str| {
        move |hmm: &Path| {
            let p = hmm.join(name);
            let b = std::fs::read(&p).unwrap();
            std::fs::write(&p, &b[..b.len() / 2]).unwrap();
        }
    };
    for (i, (damage, file, what)) in [
        (
            Box::new(cut("means")) as Box<dyn Fn(&Path)>,
            "means",
            "truncated",
        ),
        (
            Box::new(cut("transition_matrices")),
            "transition_matrices",
            "truncated",
        ),
        (
            Box::new(|hmm: &Path| std::fs::remove_file(hmm.join("mdef")).unwrap()),
            "mdef",
            "missing",
        ),
        (
            Box::new(|hmm: &Path| std::fs::write(hmm.join("variances"), b"").unwrap()),
            "variances",
            "empty",
        ),
    ]
    .into_iter()
    .enumerate()
    {
        let model = damaged_model(&dir.path().join(i.to_string()), &*damage);
        let e = check_model(&model).unwrap_err().to_string();
        assert!(
            e.contains(&format!("en-us/{file}: ")) && e.contains(what),
            "{e}"
        );
        // The recogniser refuses it the same way, without the library ever exiting.
        let config = BackendConfig {
            pocketsphinx_model: Some(model),
            ..BackendConfig::default()
        };
        let e = PocketSphinxModel::load(&config).err().expect("refused");
        assert!(e.to_string().contains(file), "{e}");
    }
}

#[test]
fn a_missing_model_is_a_clear_setup_error() {
    let config = BackendConfig {
        pocketsphinx_model: Some("/nonexistent/model".into()),
        ..BackendConfig::default()
    };
    let e = PocketSphinxModel::load(&config)
        .err()
        .expect("no model there");
    assert!(e.to_string().contains("pocketsphinx-en-us"), "{e}");
}
