//! DOCKS: domain post-processing of recognition hypotheses by phonetic matching (Twiefel et
//! al. 2014; paper §IV-A).
//!
//! Every hypothesis of the N-best list and every command sentence are compared as phoneme
//! sequences with the Levenshtein distance L. The label is that of the sentence at the
//! smallest distance, λA = argmin L(h_i, s_j), and the confidence γA = max(0, 1 − L/|s_j|).

use serde::Serialize;

use crate::advice::{Confidence, Label, Recognition};

use super::lexicon::{Lexicon, Phone};

/// A command sentence in phonemic form, with its bit masks for the distance computation.
#[derive(Clone, Debug)]
struct Sentence {
    label: Label,
    text: String,
    phones: Vec<Phone>,
    /// `peq[p]` has bit i set where the sentence's i-th token is phone p (sentences of at
    /// most 64 tokens; longer ones use the plain dynamic programme).
    peq: Option<Vec<u64>>,
}

impl Sentence {
    fn new(label: Label, text: String, phones: Vec<Phone>) -> Sentence {
        let peq = (!phones.is_empty() && phones.len() <= 64).then(|| {
            let mut peq = vec![0u64; Phone::COUNT];
            for (i, p) in phones.iter().enumerate() {
                peq[p.index()] |= 1 << i;
            }
            peq
        });
        Sentence {
            label,
            text,
            phones,
            peq,
        }
    }

    /// L(h, s): the Levenshtein distance from a hypothesis to this sentence.
    fn distance(&self, hypothesis: &[Phone]) -> usize {
        match &self.peq {
            Some(peq) => bit_parallel_levenshtein(peq, self.phones.len(), hypothesis),
            None => strsim::generic_levenshtein(&self.phones, &hypothesis.to_vec()),
        }
    }
}

/// The Levenshtein distance between a pattern of `m` ≤ 64 tokens (given by its match masks)
/// and a text, by Myers' bit-vector algorithm in Hyyrö's form for whole-string distance
/// (Hyyrö 2001, "Explaining and extending the bit-parallel approximate string matching
/// algorithm of Myers"): one column of the DP table per text token, in a few word operations.
fn bit_parallel_levenshtein(peq: &[u64], m: usize, text: &[Phone]) -> usize {
    let last = 1u64 << (m - 1);
    let mut pv = u64::MAX; // vertical +1 deltas: column 0 is 0, 1, 2, …, m
    let mut mv = 0u64; // vertical −1 deltas
    let mut score = m;
    for t in text {
        let eq = peq[t.index()];
        let xv = eq | mv;
        let xh = (((eq & pv).wrapping_add(pv)) ^ pv) | eq;
        let mut ph = mv | !(xh | pv);
        let mut mh = pv & xh;
        if ph & last != 0 {
            score += 1;
        } else if mh & last != 0 {
            score -= 1;
        }
        // Row 0 of the table grows by one per text token: shift a +1 in.
        ph = (ph << 1) | 1;
        mh <<= 1;
        pv = mh | !(xv | ph);
        mv = ph & xv;
    }
    score
}

/// The command sentences, turned into phonemes once, and for each advice class the indices
/// of its sentences sorted by length (what lets a search skip sentences that cannot win).
#[derive(Clone, Debug)]
pub struct Docks {
    sentences: Vec<Sentence>,
    by_length: Vec<Vec<usize>>,
}

/// What DOCKS made of an N-best list: the winning (hypothesis, sentence) pair and, for every
/// label, the best confidence any pair reached (a distribution fusion can pool).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct DocksMatch {
    /// Index of the winning hypothesis in the N-best list.
    pub hypothesis_index: usize,
    pub hypothesis: String,
    pub sentence: String,
    /// L(h, s) in phonemes (word boundaries count as one token each).
    pub distance: usize,
    /// |s| in phonemes, with the word boundaries.
    pub sentence_length: usize,
    pub label: Label,
    /// γA = max(0, 1 − L/|s|) of the winning pair.
    pub confidence: Confidence,
    /// For each advice class (indexed by [`Label::index`]; `still` stays 0) the highest γ of
    /// any pair with a sentence of that class.
    pub scores: [f64; 8],
}

impl DocksMatch {
    /// The recognition this match gives: label, confidence and per-label scores.
    pub fn recognition(&self) -> Recognition {
        Recognition {
            label: self.label,
            confidence: self.confidence,
            scores: self.scores,
        }
    }
}

/// γ = max(0, 1 − L/|s|).
pub fn confidence(distance: usize, sentence_length: usize) -> Confidence {
    if sentence_length == 0 {
        return Confidence::ZERO;
    }
    Confidence::clamped(1.0 - distance as f64 / sentence_length as f64)
}

impl Docks {
    /// DOCKS over the lexicon's command sentences.
    pub fn new(lexicon: &Lexicon) -> Docks {
        let sentences: Vec<Sentence> = lexicon
            .commands
            .iter()
            .map(|c| Sentence::new(c.label, c.text.clone(), lexicon.phonemes(&c.text)))
            .collect();
        let mut by_length = vec![Vec::new(); 8];
        for (i, s) in sentences.iter().enumerate() {
            by_length[s.label.index()].push(i);
        }
        for v in &mut by_length {
            v.sort_by_key(|&i| sentences[i].phones.len()); // stable: file order among equals
        }
        Docks {
            sentences,
            by_length,
        }
    }

    /// Matches hypotheses (already in phonemes, in N-best order) against every sentence.
    /// Ties in distance go to the higher confidence (the longer sentence), then to the
    /// earlier hypothesis and sentence. `None` for an empty list.
    pub fn best_match(&self, texts: &[&str], phones: &[Vec<Phone>]) -> Option<DocksMatch> {
        self.analyse(texts, phones).map(|(m, _)| m)
    }

    /// [`Docks::best_match`], and for every hypothesis the best γ of each class (indexed by
    /// [`Label::index`]): what the N-best confidence weighs (`super::confidence`).
    ///
    /// The result is that of comparing every pair, but a sentence is skipped when it can
    /// neither beat the smallest distance found so far nor the best γ of its class for this
    /// hypothesis: with hypothesis length m and sentence length n, L ≥ |m − n|, so
    /// γ ≤ 1 − |m − n|/n. Each class's sentences are visited outwards from length m, where
    /// both bounds only grow worse, so a visit stops at the first sentence that fails both.
    pub fn analyse(
        &self,
        texts: &[&str],
        phones: &[Vec<Phone>],
    ) -> Option<(DocksMatch, Vec<[f64; 8]>)> {
        let mut overall = [0.0f64; 8];
        let mut each = Vec::with_capacity(phones.len());
        // (distance, γ reversed, hypothesis, sentence) of the best pair so far.
        let mut best: Option<(usize, std::cmp::Reverse<Confidence>, usize, usize)> = None;
        for (h, hp) in phones.iter().enumerate() {
            let m = hp.len();
            let mut scores = [0.0f64; 8];
            for (label, order) in self.by_length.iter().enumerate() {
                let split = order.partition_point(|&i| self.sentences[i].phones.len() < m);
                let (shorter, longer) = order.split_at(split);
                let mut visit = |s: usize| -> bool {
                    let sentence = &self.sentences[s];
                    let n = sentence.phones.len();
                    let bound = m.abs_diff(n);
                    if best.is_some_and(|(d, ..)| bound > d)
                        && confidence(bound, n).value() < scores[label]
                    {
                        return false;
                    }
                    let distance = sentence.distance(hp);
                    let gamma = confidence(distance, n); // γA
                    scores[label] = scores[label].max(gamma.value());
                    let key = (distance, std::cmp::Reverse(gamma), h, s);
                    if best.is_none_or(|b| key < b) {
                        best = Some(key);
                    }
                    true
                };
                for &s in longer {
                    if !visit(s) {
                        break;
                    }
                }
                for &s in shorter.iter().rev() {
                    if !visit(s) {
                        break;
                    }
                }
            }
            for (o, s) in overall.iter_mut().zip(scores) {
                *o = o.max(s);
            }
            each.push(scores);
        }
        let (distance, std::cmp::Reverse(confidence), h, s) = best?;
        Some((
            self.build_match(texts, h, s, distance, confidence, overall),
            each,
        ))
    }

    fn build_match(
        &self,
        texts: &[&str],
        h: usize,
        s: usize,
        distance: usize,
        confidence: Confidence,
        scores: [f64; 8],
    ) -> DocksMatch {
        let sentence = &self.sentences[s];
        DocksMatch {
            hypothesis_index: h,
            hypothesis: texts.get(h).map(|t| t.to_string()).unwrap_or_default(),
            sentence: sentence.text.clone(),
            distance,
            sentence_length: sentence.phones.len(),
            label: sentence.label,
            confidence,
            scores,
        }
    }

    /// The same result as [`Docks::best_match`], comparing every pair (a reference for tests).
    pub fn best_match_exhaustive(
        &self,
        texts: &[&str],
        phones: &[Vec<Phone>],
    ) -> Option<DocksMatch> {
        let mut scores = [0.0f64; 8];
        let mut best: Option<(usize, std::cmp::Reverse<Confidence>, usize, usize)> = None;
        for (h, hp) in phones.iter().enumerate() {
            for (s, sentence) in self.sentences.iter().enumerate() {
                let distance = sentence.distance(hp);
                let gamma = confidence(distance, sentence.phones.len());
                let slot = &mut scores[sentence.label.index()];
                *slot = slot.max(gamma.value());
                let key = (distance, std::cmp::Reverse(gamma), h, s);
                if best.is_none_or(|b| key < b) {
                    best = Some(key);
                }
            }
        }
        let (distance, std::cmp::Reverse(confidence), h, s) = best?;
        Some(self.build_match(texts, h, s, distance, confidence, scores))
    }

    /// Matches hypothesis texts: phonemes from the lexicon, then [`Docks::best_match`].
    pub fn match_texts(&self, lexicon: &Lexicon, texts: &[&str]) -> Option<DocksMatch> {
        let phones: Vec<Vec<Phone>> = texts.iter().map(|t| lexicon.phonemes(t)).collect();
        self.best_match(texts, &phones)
    }

    /// How many command sentences there are.
    pub fn len(&self) -> usize {
        self.sentences.len()
    }

    pub fn is_empty(&self) -> bool {
        self.sentences.is_empty()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::speech::lexicon::{parse_commands, Lexicon};
    use std::path::Path;

    fn docks() -> (&'static Lexicon, Docks) {
        let lex = Lexicon::bundled();
        (lex, Docks::new(lex))
    }

    fn phones(v: &[u8]) -> Vec<Phone> {
        v.iter()
            .map(|&i| Phone::from_index(i as usize % Phone::COUNT))
            .collect()
    }

    proptest::proptest! {
        #[test]
        fn bit_parallel_distance_equals_the_textbook_one(
            a in proptest::collection::vec(0u8..6, 0..70),
            b in proptest::collection::vec(0u8..6, 0..30),
        ) {
            let (a, b) = (phones(&a), phones(&b));
            let s = Sentence::new(Label::Get, String::new(), a.clone());
            proptest::prop_assert_eq!(s.distance(&b), strsim::generic_levenshtein(&a, &b));
        }
    }

    proptest::proptest! {
        #![proptest_config(proptest::test_runner::Config::with_cases(64))]
        #[test]
        fn skipping_sentences_that_cannot_win_changes_nothing(
            hyps in proptest::collection::vec(
                proptest::collection::vec(proptest::sample::select(vec![
                    "go", "left", "right", "the", "it", "pick", "up", "to", "home", "stop",
                    "clean", "table", "what", "time", "please", "can", "you", "a", "drop",
                ]), 1..8),
                1..10,
            ),
        ) {
            let (lex, d) = docks();
            let texts: Vec<String> = hyps.iter().map(|h| h.join(" ")).collect();
            let texts: Vec<&str> = texts.iter().map(String::as_str).collect();
            let phones: Vec<Vec<Phone>> = texts.iter().map(|t| lex.phonemes(t)).collect();
            let pruned = d.best_match(&texts, &phones);
            proptest::prop_assert_eq!(&pruned, &d.best_match_exhaustive(&texts, &phones));
            // Each hypothesis's class scores are the exhaustive ones of it alone.
            let (_, each) = d.analyse(&texts, &phones).unwrap();
            for (i, scores) in each.iter().enumerate() {
                let alone = d.best_match_exhaustive(&texts[i..=i], &phones[i..=i]).unwrap();
                proptest::prop_assert_eq!(*scores, alone.scores);
            }
        }
    }

    #[test]
    fn the_templates_expand_to_every_class_and_keep_the_paper_forms() {
        let (lex, d) = docks();
        assert!(d.len() > 500, "{} sentences", d.len());
        for s in [
            "go left", "get", "drop", "clean", "abort", "go home", "go right",
        ] {
            let m = d.match_texts(lex, &[s]).unwrap();
            assert_eq!((m.sentence.as_str(), m.distance), (s, 0));
        }
        for (s, l) in [
            ("can you pick the cup up please", Label::Get),
            ("grab it", Label::Get),
            ("set the sponge down", Label::Drop),
            ("wipe the table now", Label::Clean),
            ("please head to the right", Label::GoRight),
            ("go back home", Label::GoHome),
            ("never mind", Label::Abort),
        ] {
            let m = d.match_texts(lex, &[s]).unwrap();
            assert_eq!((m.label, m.distance), (l, 0), "{s}");
        }
    }

    #[test]
    fn an_exact_sentence_matches_with_confidence_one() {
        let (lex, d) = docks();
        let m = d.match_texts(lex, &["move to the left"]).unwrap();
        assert_eq!(m.label, Label::GoLeft);
        assert_eq!(m.distance, 0);
        assert_eq!(m.confidence, Confidence::ONE);
        assert_eq!(m.scores[Label::GoLeft.index()], 1.0);
        assert_eq!(m.scores[Label::Still.index()], 0.0);
    }

    #[test]
    fn a_misrecognition_is_pulled_to_the_nearest_command() {
        let (lex, d) = docks();
        // "go write" sounds like "go right": G OW | R AY T vs G OW | R AY T.
        let m = d.match_texts(lex, &["go write"]).unwrap();
        assert_eq!(m.label, Label::GoRight);
        assert_eq!(m.distance, 0);
        // "grab this punch" is no sentence, but closest to one of grabbing.
        let m = d.match_texts(lex, &["grab this punch"]).unwrap();
        assert_eq!(m.label, Label::Get);
        assert!(m.sentence.starts_with("grab "), "{}", m.sentence);
        assert!(m.distance > 0 && m.confidence.value() < 1.0);
    }

    #[test]
    fn confidence_follows_the_formula() {
        // "go lift": G OW | L IH F T vs "go left" G OW | L EH F T: L = 1, |s| = 7.
        let (lex, d) = docks();
        let m = d.match_texts(lex, &["go lift"]).unwrap();
        assert_eq!((m.distance, m.sentence_length), (1, 7));
        assert!((m.confidence.value() - (1.0 - 1.0 / 7.0)).abs() < 1e-12);
        assert_eq!(confidence(9, 4), Confidence::ZERO);
    }

    #[test]
    fn the_best_hypothesis_of_the_list_wins() {
        let (lex, d) = docks();
        let m = d
            .match_texts(
                lex,
                &["what time is it", "wipe the table", "why the tables"],
            )
            .unwrap();
        assert_eq!(m.hypothesis_index, 1);
        assert_eq!(m.hypothesis, "wipe the table");
        assert_eq!(m.label, Label::Clean);
        assert!(d.match_texts(lex, &[]).is_none());
    }

    #[test]
    fn per_label_scores_keep_the_runner_up() {
        let p = Path::new("t.txt");
        let text = "go_left: go left\ngo_right: go right\ngo_home: go home\nget: get\n\
                    drop: drop\nclean: clean\nabort: abort\n";
        let lex = Lexicon::with_commands(parse_commands(text, p).unwrap(), p);
        let d = Docks::new(&lex);
        let m = d.match_texts(&lex, &["go left"]).unwrap();
        assert_eq!(m.label, Label::GoLeft);
        // "go right" (G OW | R AY T, 6 tokens) is 3 edits from "go left": γ = 1 − 3/6.
        let right = m.scores[Label::GoRight.index()];
        assert!((right - 0.5).abs() < 1e-12, "{right}");
        assert!(m.scores.iter().all(|s| (0.0..=1.0).contains(s)));
    }
}
