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

/// The command sentences, turned into phonemes once.
#[derive(Clone, Debug)]
pub struct Docks {
    sentences: Vec<Sentence>,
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
        let sentences = lexicon
            .commands
            .iter()
            .map(|c| Sentence::new(c.label, c.text.clone(), lexicon.phonemes(&c.text)))
            .collect();
        Docks { sentences }
    }

    /// Matches hypotheses (already in phonemes, in N-best order) against every sentence.
    /// Ties in distance go to the higher confidence (the longer sentence), then to the
    /// earlier hypothesis and sentence. `None` for an empty list.
    pub fn best_match(&self, texts: &[&str], phones: &[Vec<Phone>]) -> Option<DocksMatch> {
        let mut scores = [0.0f64; 8];
        let mut best: Option<(usize, usize, usize, Confidence)> = None;
        for (h, hp) in phones.iter().enumerate() {
            for (s, sentence) in self.sentences.iter().enumerate() {
                let distance = sentence.distance(hp);
                let gamma = confidence(distance, sentence.phones.len()); // γA
                let slot = &mut scores[sentence.label.index()];
                *slot = slot.max(gamma.value());
                let better = match best {
                    None => true,
                    Some((_, _, d, g)) => distance < d || (distance == d && gamma > g),
                };
                if better {
                    best = Some((h, s, distance, gamma));
                }
            }
        }
        let (h, s, distance, confidence) = best?;
        let sentence = &self.sentences[s];
        Some(DocksMatch {
            hypothesis_index: h,
            hypothesis: texts.get(h).map(|t| t.to_string()).unwrap_or_default(),
            sentence: sentence.text.clone(),
            distance,
            sentence_length: sentence.phones.len(),
            label: sentence.label,
            confidence,
            scores,
        })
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
        // "grab this punch" is two substitutions from "grab the sponge" and beyond.
        let m = d.match_texts(lex, &["grab this punch"]).unwrap();
        assert_eq!(m.label, Label::Get);
        assert_eq!(m.sentence, "grab the sponge");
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
