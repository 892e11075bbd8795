use super::*;
use crate::advice::Label;
use crate::speech::lexicon::Lexicon;
use crate::speech::recognizer::DomainDecode;

fn whispered(lp: Option<f64>, ns: Option<f64>) -> Hypothesis {
    Hypothesis {
        avg_logprob: lp,
        no_speech_prob: ns,
        ..Hypothesis::new("x", None)
    }
}

#[test]
fn the_one_best_rule_accepts_only_when_every_piece_of_evidence_passes() {
    let p = OneBestParams {
        min_gamma: 0.6,
        min_margin: 0.1,
        min_logprob: Some(-1.0),
        max_no_speech: Some(0.4),
        matching: Matching::paper(),
    };
    let mut g = [0.0; 8];
    g[Label::GET.index()] = 0.8;
    g[Label::DROP.index()] = 0.65;
    let e = OneBestEvidence::new(&g, Label::GO_LEFT, &whispered(Some(-0.5), Some(0.1)));
    assert_eq!(e.label, Label::GET);
    assert!((e.gamma - 0.8).abs() < 1e-12 && (e.margin - 0.15).abs() < 1e-12);
    let c = e.confidence(&p);
    assert!(c > 0.5, "{c}");
    // The weakest piece decides: the margin, 0.05 above its threshold of 0.1.
    let margin = 1.0 / (1.0 + (-(0.15 - 0.1) / 0.05f64).exp());
    assert!((c - margin).abs() < 1e-9, "{c} {margin}");
    let s = e.scores(&g, &p);
    assert!((s[Label::GET.index()] - c).abs() < 1e-12);
    assert!((s[Label::DROP.index()] - c * 0.65 / 0.8).abs() < 1e-12);
    // Each gate alone rejects: a close second class, an unsure text, likely no speech.
    g[Label::DROP.index()] = 0.75;
    let close = OneBestEvidence::new(&g, Label::GO_LEFT, &whispered(Some(-0.5), Some(0.1)));
    assert!(close.confidence(&p) < 0.5);
    g[Label::DROP.index()] = 0.0;
    for (lp, ns) in [(-1.2, 0.1), (-0.5, 0.6)] {
        let e = OneBestEvidence::new(&g, Label::GO_LEFT, &whispered(Some(lp), Some(ns)));
        assert!(e.confidence(&p) < 0.5, "{lp} {ns}");
    }
    // A recogniser without scores: only γ and the margin count.
    let e = OneBestEvidence::new(&g, Label::GO_LEFT, &whispered(None, None));
    assert!(e.confidence(&p) > 0.5);
    // At exactly a threshold it is ½, accepted; nothing alike at all is 0.
    let at = OneBestParams {
        min_gamma: 0.8,
        ..OneBestParams::default()
    };
    assert_eq!(e.confidence(&at), 0.5);
    let none = OneBestEvidence::new(&[0.0; 8], Label::GO_LEFT, &whispered(None, None));
    assert_eq!((none.label, none.confidence(&p)), (Label::GO_LEFT, 0.0));
}

#[test]
fn weights_follow_the_scores_or_the_rank() {
    let p = ConfidenceParams::default();
    let h = |s: Option<f64>| Hypothesis::new("x", s);
    let w = weights(&[h(Some(-1000.0)), h(Some(-1400.0))], &p);
    // e^0 : e^-1, normalised.
    let e = (-1.0f64).exp();
    assert!((w[0] - 1.0 / (1.0 + e)).abs() < 1e-12 && (w[1] - e / (1.0 + e)).abs() < 1e-12);
    let w = weights(&[h(Some(-3.0)), h(None), h(None)], &p);
    assert!((w[0] - 4.0 / 7.0).abs() < 1e-12 && (w[2] - 1.0 / 7.0).abs() < 1e-12);
    assert_eq!(weights(&[h(None)], &p), [1.0]);
    assert!(weights(&[], &p).is_empty());
}

#[test]
fn a_class_only_a_weak_hypothesis_supports_scores_little() {
    let mut a = [0.0; 8];
    a[3] = 1.0; // the unlikely hypothesis is an exact command
    let mut b = [0.0; 8];
    b[3] = 0.2;
    let c = pooled(&[0.1, 0.9], &[a, b]);
    assert!((c[3] - (0.1 + 0.18)).abs() < 1e-12);
}

fn domain(nbest: &[(&str, f64)], acoustic: f64, open: f64) -> DomainDecode {
    DomainDecode {
        nbest: nbest
            .iter()
            .map(|(t, s)| Hypothesis::new(*t, Some(*s)))
            .collect(),
        acoustic,
        frames: 100,
        open_acoustic: open,
        open_frames: 100,
    }
}

#[test]
fn the_verdict_takes_the_grammar_label_and_the_likelihood_ratio() {
    let lex = Lexicon::bundled();
    let p = ConfidenceParams::default();
    // The grammar's path fits 5 units a frame better than the free one: ρ = 5 > θρ.
    let v = Verdict::new(
        &domain(
            &[("go left", -4000.0), ("go right", -4400.0)],
            -2500.0,
            -3000.0,
        ),
        lex,
        &p,
    );
    assert_eq!(v.label, Some(Label::GO_LEFT));
    assert_eq!(
        (v.sentence.as_str(), v.ratio, v.margin),
        ("go left", 5.0, Some(400.0))
    );
    let c = 1.0 / (1.0 + ((p.ratio_threshold - 5.0) / p.ratio_scale).exp());
    assert!(c > 0.5);
    assert!((v.scores[Label::GO_LEFT.index()] - c).abs() < 1e-12);
    // The other class, 400 score units behind: e⁻¹ times less.
    let other = v.scores[Label::GO_RIGHT.index()];
    assert!((other - c * (-1.0f64).exp()).abs() < 1e-12, "{other}");
    // Unrelated speech: the command path is 8 units a frame worse than the free one.
    let v = Verdict::new(&domain(&[("go left", -4000.0)], -3800.0, -3000.0), lex, &p);
    assert_eq!(v.ratio, -8.0);
    let c = 1.0 / (1.0 + ((-8.0 - p.ratio_threshold) / -p.ratio_scale).exp());
    assert!(c < 0.5 && (v.scores[Label::GO_LEFT.index()] - c).abs() < 1e-12);
    // θρ itself is the point of ½ (100 frames each).
    let at = -3000.0 + 100.0 * p.ratio_threshold;
    let v = Verdict::new(&domain(&[("stop", -4000.0)], at, -3000.0), lex, &p);
    assert!((v.scores[Label::ABORT.index()] - 0.5).abs() < 1e-12);
}

#[test]
fn the_free_searchs_agreement_accepts_a_grammar_label_the_ratio_alone_rejects() {
    let lex = Lexicon::bundled();
    let p = ConfidenceParams::default();
    let (agree, list) = (p.agreement.agree.unwrap(), p.agreement.nbest_agree.unwrap());
    // ρ one unit a frame under θρ: rejected on the ratio alone.
    let ratio = p.ratio_threshold - 1.0;
    let d = domain(&[("go left", -4000.0)], -3000.0 + 100.0 * ratio, -3000.0);
    let off = ConfidenceParams {
        agreement: VerifiedAgreement::OFF,
        ..p
    };
    let plain = Verdict::new(&d, lex, &off);
    assert!(plain.decision.unwrap().1 < 0.5);
    let mut gammas = [0.0; 8];
    gammas[Label::GO_LEFT.index()] = 0.9;
    let free = OneBestEvidence::new(&gammas, Label::GO_LEFT, &whispered(None, None));
    let mut c = [0.0; 8];
    c[Label::GO_LEFT.index()] = list.min_confidence + 0.2;
    // The N-best rule agrees (its label, c above its gate): accepted.
    let v = Verdict::new(&d, lex, &p).checked(free, (Label::GO_LEFT, &c), &p);
    let (label, conf) = v.decision.unwrap();
    assert!(label == Label::GO_LEFT && conf > 0.5, "{v:?}");
    assert_eq!(v.nbest_support, Some((c[Label::GO_LEFT.index()], true)));
    // The same with the check off: the ratio decides alone.
    let v = Verdict::new(&d, lex, &off).checked(free, (Label::GO_LEFT, &c), &off);
    assert!(v.decision.unwrap().1 < 0.5);
    // Neither list agrees (the free 1-best and the N-best hear another class): rejected.
    let mut other = [0.0; 8];
    other[Label::GET.index()] = 0.9;
    let heard = OneBestEvidence::new(&other, Label::GET, &whispered(None, None));
    let v = Verdict::new(&d, lex, &p).checked(heard, (Label::GET, &other), &p);
    assert!(v.decision.unwrap().1 < 0.5 && v.decision.unwrap().0 == Label::GO_LEFT);
    // ρ far below θρ: neither gate's bound on ρ lets it through.
    let far = p.ratio_threshold - agree.ratio_below.unwrap().max(list.ratio_below.unwrap()) - 8.0;
    let d = domain(&[("go left", -4000.0)], -3000.0 + 100.0 * far, -3000.0);
    let v = Verdict::new(&d, lex, &p).checked(free, (Label::GO_LEFT, &c), &p);
    assert!(v.decision.unwrap().1 < 0.5, "{v:?}");
}

#[test]
fn no_whole_sentence_or_a_better_other_class_gives_no_confidence() {
    let lex = Lexicon::bundled();
    let p = ConfidenceParams::default();
    // The best path stopped inside a sentence: no label at all.
    let v = Verdict::new(
        &domain(
            &[("go to the", -4000.0), ("go left", -4100.0)],
            -3000.0,
            -3000.0,
        ),
        lex,
        &p,
    );
    assert_eq!((v.label, v.scores), (None, [0.0; 8]));
    // The decoder's best is "go left", but the lattice scores "go right" higher.
    let v = Verdict::new(
        &domain(
            &[("go left", -4100.0), ("go right", -4000.0)],
            -3000.0,
            -3000.0,
        ),
        lex,
        &p,
    );
    assert_eq!(v.label, Some(Label::GO_LEFT));
    assert_eq!(v.margin, Some(-100.0));
    assert_eq!(v.scores[Label::GO_LEFT.index()], 0.0);
}
