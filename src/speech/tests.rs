use super::*;
use crate::advice::Confidence;

struct Fixed(Vec<&'static str>);

impl Recognizer for Fixed {
    fn name(&self) -> &'static str {
        "fixed"
    }
    fn recognize(&mut self, _audio: &Audio) -> Result<Vec<Hypothesis>, SpeechError> {
        Ok(self.0.iter().map(|t| Hypothesis::new(*t, None)).collect())
    }
}

#[test]
fn the_channel_keeps_the_evidence_and_fills_the_recognition() {
    let mut ch = SpeechChannel::with_recognizer(
        Box::new(Fixed(vec!["go write", "go right", "go white"])),
        Lexicon::bundled().clone(),
    );
    let r = ch
        .recognize_audio(&Audio {
            samples: vec![0; 160],
        })
        .unwrap();
    assert_eq!(r.label, Label::GO_RIGHT);
    assert_eq!(r.nbest.len(), 3);
    assert_eq!(
        r.hypothesis, "go write",
        "the first of two equal matches wins"
    );
    let rec = r.recognition();
    assert_eq!(rec.label, Label::GO_RIGHT);
    // N-best rule, no scores: rank weights 4/7, 2/7, 1/7 over γ 1, 1 and the lower γ
    // of "go white", so just below 1.
    let pooled = rec.scores[Label::GO_RIGHT.index()];
    assert!(pooled > 6.0 / 7.0 && pooled < 1.0, "{pooled}");
    assert_eq!(rec.scores[Label::Still.index()], 0.0);
    assert_eq!(
        (r.paper_label, r.paper_confidence),
        (Label::GO_RIGHT, Confidence::ONE)
    );
    let mut paper = SpeechChannel::with_recognizer(
        Box::new(Fixed(vec!["go write", "go right", "go white"])),
        Lexicon::bundled().clone(),
    )
    .with_rule(ConfidenceRule::Paper);
    let p = paper
        .recognize_audio(&Audio {
            samples: vec![0; 160],
        })
        .unwrap();
    assert_eq!(p.recognition().scores[Label::GO_RIGHT.index()], 1.0);
    let json = serde_json::to_value(&r).unwrap();
    for key in [
        "file",
        "nbest",
        "sentence",
        "distance",
        "label",
        "confidence",
    ] {
        assert!(json.get(key).is_some(), "{key}");
    }
}

struct Scored(Vec<(&'static str, f64)>);

impl Recognizer for Scored {
    fn name(&self) -> &'static str {
        "scored"
    }
    fn recognize(&mut self, _audio: &Audio) -> Result<Vec<Hypothesis>, SpeechError> {
        Ok(self
            .0
            .iter()
            .map(|(t, s)| Hypothesis::new(*t, Some(*s)))
            .collect())
    }
}

#[test]
fn a_command_word_deep_in_the_list_of_unrelated_speech_is_rejected() {
    // Lattice scores as PocketSphinx gives them: the recogniser is sure of "what time is
    // it"; far down the list is "get", an exact sentence. The paper's rule takes it
    // (γA = 1); the N-best confidence weighs it by its score and rejects the utterance.
    let heard = vec![
        ("what time is it", -27_000.0),
        ("what time is a", -27_040.0),
        ("what time is", -27_100.0),
        ("what's time is it", -27_150.0),
        ("get", -27_900.0),
    ];
    let audio = Audio {
        samples: vec![0; 160],
    };
    let lexicon = || Lexicon::bundled().clone();
    let mut paper = SpeechChannel::with_recognizer(Box::new(Scored(heard.clone())), lexicon())
        .with_rule(ConfidenceRule::Paper);
    let p = paper.recognize_audio(&audio).unwrap();
    assert_eq!((p.label, p.confidence), (Label::GET, Confidence::ONE));
    assert!(p.accepted && p.advice().is_some());
    let mut product = SpeechChannel::with_recognizer(Box::new(Scored(heard)), lexicon());
    let r = product.recognize_audio(&audio).unwrap();
    assert!(!r.accepted, "{r:?}");
    assert!(r.confidence.value() < ConfidenceParams::default().min_confidence);
    assert_eq!(r.advice(), None);
    assert_eq!(r.recognition().label, Label::Still);
    assert_eq!(r.recognition().scores, [0.0; 8]);
    assert_eq!(
        (r.paper_label, r.paper_confidence),
        (Label::GET, Confidence::ONE)
    );
    // The same list, the command first and sure: accepted by both.
    let sure = vec![("pick it up", -26_000.0), ("pick it", -26_500.0)];
    let r = SpeechChannel::with_recognizer(Box::new(Scored(sure)), lexicon())
        .recognize_audio(&audio)
        .unwrap();
    assert!(r.accepted && r.label == Label::GET, "{r:?}");
}

/// A recogniser that also ran the domain search, with fixed results.
struct Verified(Vec<(&'static str, f64)>, Option<DomainDecode>);

impl Recognizer for Verified {
    fn name(&self) -> &'static str {
        "verified"
    }
    fn recognize(&mut self, _audio: &Audio) -> Result<Vec<Hypothesis>, SpeechError> {
        Scored(self.0.clone()).recognize(_audio)
    }
    fn decode(&mut self, audio: &Audio) -> Result<Decoded, SpeechError> {
        Ok(Decoded {
            nbest: self.recognize(audio)?,
            domain: self.1.clone(),
        })
    }
}

#[test]
fn the_product_rule_verifies_the_grammar_sentence_against_the_open_vocabulary() {
    let audio = Audio {
        samples: vec![0; 160],
    };
    let domain = |sentence: &str, acoustic: f64| DomainDecode {
        nbest: vec![Hypothesis::new(sentence, Some(-4000.0))],
        acoustic,
        frames: 100,
        open_acoustic: -3000.0,
        open_frames: 100,
    };
    // The open vocabulary misheard a command the grammar found, and fits it worse (ρ =
    // θρ + 1): the grammar's label, accepted, although DOCKS on the N-best alone finds
    // nothing.
    let heard = vec![("the bed", -26_700.0), ("the dead of", -26_800.0)];
    let rho = ConfidenceParams::default().ratio_threshold + 1.0;
    let mut ch = SpeechChannel::with_recognizer(
        Box::new(Verified(
            heard.clone(),
            Some(domain("get", -3000.0 + 100.0 * rho)),
        )),
        Lexicon::bundled().clone(),
    );
    let r = ch.recognize_audio(&audio).unwrap();
    assert_eq!(
        (r.rule, r.label, r.accepted),
        (ConfidenceRule::Verified, Label::GET, true)
    );
    let nbest_alone = r.nbest_label == Label::GET && r.nbest_confidence.value() >= 0.5;
    assert!(!nbest_alone, "{r:?}");
    assert!(r
        .verdict
        .as_ref()
        .is_some_and(|v| (v.ratio - rho).abs() < 1e-9));
    assert_eq!(r.advice().map(|a| a.label), Some(Label::GET));
    // Unrelated speech the grammar can only force onto a command: far worse acoustically.
    let mut ch = SpeechChannel::with_recognizer(
        Box::new(Verified(
            vec![("go get the mail", -26_000.0)],
            Some(domain("go get the cup", -3900.0)),
        )),
        Lexicon::bundled().clone(),
    );
    let r = ch.recognize_audio(&audio).unwrap();
    assert!(!r.accepted && r.advice().is_none(), "{r:?}");
    assert_eq!(r.label, Label::GET);
    // Without a domain search (a cloud recogniser) the rule is the N-best confidence (the
    // heard-word-for-word rule off: it would take "go left" at 1 before either)…
    let mut ch = SpeechChannel::with_recognizer(
        Box::new(Verified(
            vec![("go left", -26_000.0), ("go lift", -26_300.0)],
            None,
        )),
        Lexicon::bundled().clone(),
    )
    .with_params(unheard());
    let r = ch.recognize_audio(&audio).unwrap();
    assert_eq!(
        (r.rule, r.label, r.accepted),
        (ConfidenceRule::Nbest, Label::GO_LEFT, true)
    );
    assert_eq!((r.nbest_label, r.nbest_confidence), (r.label, r.confidence));
    assert_eq!(r.one_best, None);
    // …and for a single text (a Whisper server) the 1-best rule.
    let mut ch = SpeechChannel::with_recognizer(
        Box::new(Verified(vec![("go left", -26_000.0)], None)),
        Lexicon::bundled().clone(),
    )
    .with_params(unheard());
    let r = ch.recognize_audio(&audio).unwrap();
    assert_eq!(
        (r.rule, r.label, r.accepted),
        (ConfidenceRule::OneBest, Label::GO_LEFT, true)
    );
    assert_eq!(r.one_best.as_ref().map(|e| e.gamma), Some(1.0));
}

#[test]
fn a_single_text_unsure_of_speech_or_far_from_every_command_is_rejected() {
    let heard = |text: &str, ns: f64, one_best: OneBestParams| {
        let h = Hypothesis {
            no_speech_prob: Some(ns),
            avg_logprob: Some(-0.4),
            ..Hypothesis::new(text, None)
        };
        let params = ConfidenceParams {
            one_best,
            ..unheard()
        };
        SpeechChannel::with_recognizer(Box::new(Fixed(vec![])), Lexicon::bundled().clone())
            .with_params(params)
            .match_hypotheses(vec![h])
            .unwrap()
    };
    let defaults = OneBestParams::default();
    let sure = heard("pick up the cup", 0.05, defaults);
    assert!(sure.accepted && sure.label == Label::GET, "{sure:?}");
    // Unrelated speech sharing a word with a command: γ of its best class is low.
    let mail = heard("go get the mail", 0.05, defaults);
    assert!(!mail.accepted && mail.advice().is_none(), "{mail:?}");
    // The paper's rule on the same text would accept it as advice.
    assert!(mail.paper_confidence.value() >= 0.5, "{mail:?}");
    // With a no-speech gate (off by default), a text the recogniser thinks was likely
    // not speech is rejected.
    let gated = OneBestParams {
        max_no_speech: Some(0.4),
        ..defaults
    };
    assert!(heard("pick up the cup", 0.05, gated).accepted);
    assert!(!heard("pick up the cup", 0.7, gated).accepted);
}

/// The default parameters without the heard-word-for-word rule: the rules under it alone.
fn unheard() -> ConfidenceParams {
    ConfidenceParams {
        heard_word_for_word: None,
        ..ConfidenceParams::default()
    }
}

/// The 1-best rule's result for one text under `matching` (default thresholds, without the
/// heard-word-for-word rule).
fn one_text(text: &str, matching: Matching) -> SpeechResult {
    let params = ConfidenceParams {
        one_best: OneBestParams {
            matching,
            ..OneBestParams::default()
        },
        ..unheard()
    };
    SpeechChannel::with_recognizer(Box::new(Fixed(vec![])), Lexicon::bundled().clone())
        .with_params(params)
        .match_hypotheses(vec![Hypothesis::new(text, None)])
        .unwrap()
}

#[test]
fn a_phrasing_with_words_the_templates_lack_is_matched_and_gamma_a_is_unchanged() {
    let product = OneBestParams::default().matching;
    assert_ne!(product, Matching::paper());
    // No template says "could you", "head over" or "now" after "to the left".
    let text = "could you head over to the left now";
    let spotted = one_text(text, product);
    let paper = one_text(text, Matching::paper());
    assert!(
        spotted.accepted && spotted.label == Label::GO_LEFT,
        "{spotted:?}"
    );
    assert!(!paper.accepted, "{paper:?}");
    let (s, p) = (spotted.one_best.unwrap(), paper.one_best.unwrap());
    assert!(s.gamma > p.gamma && s.margin > p.margin, "{s:?} {p:?}");
    // The paper's γA is DOCKS's Levenshtein γ whatever the 1-best matching.
    let lex = Lexicon::bundled();
    let docks = Docks::new(lex).match_texts(lex, &[text]).unwrap();
    assert_eq!(spotted.paper_confidence, docks.confidence);
    assert_eq!(paper.paper_confidence, docks.confidence);
    assert_eq!(spotted.paper_label, docks.label);
    // Unrelated speech still falls short of a command.
    for unrelated in ["go get the mail", "what time is it", "take a seat"] {
        assert!(!one_text(unrelated, product).accepted, "{unrelated}");
    }
}

#[test]
fn the_channel_can_move_to_a_worker_thread() {
    fn assert_send<T: Send>() {}
    assert_send::<SpeechChannel>();
    assert_send::<SpeechResult>();
}

#[test]
fn an_empty_result_is_an_error_not_a_panic() {
    let mut ch =
        SpeechChannel::with_recognizer(Box::new(Fixed(vec![])), Lexicon::bundled().clone());
    let e = ch.recognize_audio(&Audio { samples: vec![] }).unwrap_err();
    assert_eq!(e.to_string(), "fixed: empty result: no hypotheses");
}

#[test]
fn duplicates_are_removed_after_normalisation() {
    let n = dedup_nbest(vec![
        Hypothesis::new("go left", Some(-1.0)),
        Hypothesis::new("<s> go left </s>", Some(-2.0)),
        Hypothesis::new("go lift", Some(-3.0)),
    ]);
    assert_eq!(n.len(), 2);
    assert_eq!(n[1].text, "go lift");
}

/// DOCKS searches run on this thread since the last call.
fn passes() -> usize {
    docks::PASSES.with(|p| p.replace(0))
}

#[test]
fn an_utterance_runs_at_most_two_docks_searches_and_the_panel_none() {
    let audio = Audio {
        samples: vec![0; 160],
    };
    let list = vec![
        "go write",
        "go right",
        "go white",
        "go ride",
        "the right",
        "go rate",
        "no right",
        "go bright",
        "go write it",
        "go riot",
    ];
    let mut ch =
        SpeechChannel::with_recognizer(Box::new(Fixed(list.clone())), Lexicon::bundled().clone());
    passes();
    let r = ch.recognize_audio(&audio).unwrap();
    // A 10-best list without a domain search: the paper's search (which also gives every
    // hypothesis's own match) and the N-best rule's; the panel reads the evidence.
    let shown = ch.take_matches();
    assert!(passes() <= 2, "more than two DOCKS searches");
    assert_eq!(r.nbest.len(), list.len());
    // The panel shows what DOCKS matches each hypothesis to on its own.
    assert_eq!(shown.len(), list.len());
    for (m, text) in shown.iter().zip(&list) {
        let alone = ch.docks().match_texts(ch.lexicon(), &[text]).unwrap();
        assert_eq!(
            (m.text.as_str(), m.sentence.as_str(), m.distance),
            (*text, alone.sentence.as_str(), alone.distance),
        );
        assert_eq!(m.confidence, alone.confidence.value());
    }
    passes();
    // With a domain search to check, the 1-best rule's matching of the first hypothesis too:
    // still at most two searches (today one), the panel none.
    let domain = DomainDecode {
        nbest: vec![Hypothesis::new("go right", Some(-4000.0))],
        acoustic: -2900.0,
        frames: 100,
        open_acoustic: -3000.0,
        open_frames: 100,
    };
    let scored: Vec<(&'static str, f64)> = list.iter().map(|t| (*t, -26_000.0)).collect();
    let mut ch = SpeechChannel::with_recognizer(
        Box::new(Verified(scored, Some(domain))),
        Lexicon::bundled().clone(),
    );
    passes();
    let r = ch.recognize_audio(&audio).unwrap();
    assert_eq!(ch.take_matches().len(), list.len());
    assert_eq!(r.rule, ConfidenceRule::Verified);
    assert!(r.verdict.as_ref().is_some_and(|v| v.free.is_some()));
    assert!(
        passes() <= 2,
        "more than two DOCKS searches with a domain search"
    );
    // One text (a 1-best recogniser): the paper's search and the 1-best rule's.
    let mut ch = SpeechChannel::with_recognizer(
        Box::new(Fixed(vec!["could you go right now"])),
        Lexicon::bundled().clone(),
    );
    passes();
    let r = ch.recognize_audio(&audio).unwrap();
    assert_eq!(ch.take_matches().len(), 1);
    assert_eq!(r.rule, ConfidenceRule::OneBest);
    assert!(r.one_best.is_some());
    assert!(passes() <= 2, "more than two DOCKS searches for one text");
    // The 1-best rule over a list: the N-best rule's costs and the 1-best rule's too.
    let mut ch =
        SpeechChannel::with_recognizer(Box::new(Fixed(list.clone())), Lexicon::bundled().clone())
            .with_rule(ConfidenceRule::OneBest);
    passes();
    let r = ch.recognize_audio(&audio).unwrap();
    assert_eq!(ch.take_matches().len(), list.len());
    assert_eq!(r.rule, ConfidenceRule::OneBest);
    assert!(
        passes() <= 2,
        "more than two DOCKS searches for the 1-best rule"
    );
}

/// A recogniser that fails on every utterance (its server gone).
struct Down;

impl Recognizer for Down {
    fn name(&self) -> &'static str {
        "down"
    }
    fn recognize(&mut self, _audio: &Audio) -> Result<Vec<Hypothesis>, SpeechError> {
        Err(SpeechError::backend("down", "connection refused"))
    }
}

#[test]
fn a_second_recogniser_decides_with_the_first_live_and_a_failed_one_leaves_the_first() {
    use super::pair::Decider;
    let pair = |second: Box<dyn Recognizer>| {
        SpeechChannel::with_recognizer(
            Box::new(Fixed(vec!["the bar to", "abort"])),
            Lexicon::bundled().clone(),
        )
        .with_second(second, PairParams::default())
    };
    // The microphone's path: the second gets the finished utterance; its text, a command
    // word for word, decides.
    let mut ch = pair(Box::new(Fixed(vec!["drop it"])));
    assert_eq!(ch.backend_name(), "fixed+fixed");
    let mut live = ch.live(16_000).unwrap();
    live.push(&[0.0; 1600]).unwrap();
    let (r, audio) = live.finish().unwrap();
    assert_eq!(audio.samples.len(), 1600);
    let p = r.pair.as_deref().expect("the pair's evidence");
    assert_eq!(p.decided, Decider::SecondHeard);
    assert_eq!((r.label, r.accepted), (Label::DROP, true));
    assert_eq!(
        p.first.label,
        Label::ABORT,
        "the first's own decision is kept"
    );
    assert_eq!(
        r.nbest[0].text, "the bar to",
        "the first's evidence is the result's"
    );
    // A second that heard nothing rejects on its own (no error); one that fails leaves the
    // first to decide as it would alone, and says why.
    let mut silent = pair(Box::new(Fixed(vec![])));
    let s = silent
        .recognize_audio(&Audio {
            samples: vec![0; 160],
        })
        .unwrap();
    let sp = s.pair.as_deref().unwrap();
    assert!(sp.second.is_none() && sp.second_error.is_none());
    let mut down = pair(Box::new(Down));
    let d = down
        .recognize_audio(&Audio {
            samples: vec![0; 160],
        })
        .unwrap();
    let dp = d.pair.as_deref().unwrap();
    assert_eq!(dp.decided, Decider::FirstOnly);
    assert_eq!(dp.second_error.as_deref(), Some("down: connection refused"));
    assert_eq!((d.label, d.accepted), (dp.first.label, dp.first.accepted));
}
