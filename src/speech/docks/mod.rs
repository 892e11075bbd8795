//! DOCKS: domain post-processing of recognition hypotheses by phonetic matching (Twiefel et
//! al. 2014; paper §IV-A).
//!
//! Every hypothesis of the N-best list and every command sentence are compared as phoneme
//! sequences with the Levenshtein distance L. The label is that of the sentence at the
//! smallest distance, λA = argmin L(h_i, s_j), and the confidence γA = max(0, 1 − L/|s_j|).

use serde::Serialize;

use crate::advice::{Confidence, Label, Recognition};

use super::lexicon::{Lexicon, Phone};

/// The edit costs of a match, in whole units of a substitution. DOCKS's Levenshtein distance
/// (the paper's γA) has every cost 1. The **spotting** match of the product's 1-best rule
/// (docs/speech.md, "Meeting a trainer's own words") makes a hypothesis's extra phonemes
/// cheaper than a substitution, those inside the sentence's span (`insertion`, filler words)
/// and those before or after it (`outside`: "could you … now" around "go left"), so that a
/// phrasing with words the templates lack still matches its command. A sentence's phoneme
/// that was not heard, or heard as another, costs `unit`; γ = max(0, 1 − L/(unit · |s|)).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, serde::Deserialize)]
pub struct Costs {
    /// A substitution, and a sentence phoneme missing from the hypothesis.
    pub unit: u8,
    /// A hypothesis phoneme with no sentence phoneme, inside the aligned span.
    pub insertion: u8,
    /// A hypothesis phoneme before the first or after the last aligned one (≤ `insertion`).
    pub outside: u8,
}

impl Costs {
    /// The paper's Levenshtein distance: every edit costs 1.
    pub const LEVENSHTEIN: Costs = Costs {
        unit: 1,
        insertion: 1,
        outside: 1,
    };

    /// The spotting costs in quarters of a substitution: `insertion` and `outside` of 4
    /// (`outside` ≤ `insertion` ≤ 4; 4 and 4 is the Levenshtein distance, scaled).
    pub fn quarters(insertion: u8, outside: u8) -> Costs {
        let insertion = insertion.min(4);
        Costs {
            unit: 4,
            insertion,
            outside: outside.min(insertion),
        }
    }

    /// γ = max(0, 1 − L/(unit · |s|)): for unit costs the paper's γA = max(0, 1 − L/|s|).
    pub fn confidence(&self, distance: usize, sentence_length: usize) -> Confidence {
        confidence(distance, self.unit as usize * sentence_length)
    }

    /// The weighted edit distance from a hypothesis to a sentence by the textbook dynamic
    /// programme (D[k][j]: the first k sentence tokens against the first j hypothesis ones):
    /// D[0][j] = j·outside, D[k][0] = k·unit,
    /// D[k][j] = min(D[k−1][j] + unit, D[k−1][j−1] + unit·[s_k ≠ h_j], D[k][j−1] + insertion),
    /// and L = min_j D[n][j] + (m − j)·outside.
    pub fn distance(&self, sentence: &[Phone], hypothesis: &[Phone]) -> usize {
        let (u, i, o) = (
            self.unit as usize,
            self.insertion as usize,
            self.outside as usize,
        );
        let m = hypothesis.len();
        let mut row: Vec<usize> = (0..=m).map(|j| j * o).collect();
        for (k, s) in sentence.iter().enumerate() {
            let mut diag = row[0];
            row[0] = (k + 1) * u;
            for (j, h) in hypothesis.iter().enumerate() {
                let up = row[j + 1];
                let step = (up + u)
                    .min(diag + if s == h { 0 } else { u })
                    .min(row[j] + i);
                diag = up;
                row[j + 1] = step;
            }
        }
        row.iter()
            .enumerate()
            .map(|(j, d)| d + (m - j) * o)
            .min()
            .unwrap_or(0)
    }
}

/// One hypothesis of an N-best list with the sentence DOCKS matches it to on its own (the
/// screen's speech panel lists them).
#[derive(Clone, Debug, PartialEq, Serialize, serde::Deserialize)]
pub struct HypothesisMatch {
    pub text: String,
    pub sentence: String,
    /// L in phonemes.
    pub distance: usize,
    /// γA of the pair.
    pub confidence: f64,
}

#[cfg(test)]
thread_local! {
    /// How many DOCKS searches (tables over a list of hypotheses) this thread ran.
    pub(crate) static PASSES: std::cell::Cell<usize> = const { std::cell::Cell::new(0) };
}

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

    /// The distance from a hypothesis to this sentence under `costs`.
    fn distance_with(&self, costs: &Costs, hypothesis: &[Phone]) -> usize {
        if *costs == Costs::LEVENSHTEIN {
            self.distance(hypothesis)
        } else {
            costs.distance(&self.phones, hypothesis)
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

/// The command sentences, turned into phonemes once, the graph DOCKS searches, and for each
/// advice class and sentence length the indices of those sentences in file order.
#[derive(Clone, Debug)]
pub struct Docks {
    sentences: Vec<Sentence>,
    /// `None` when a sentence is too long for the graph's byte distances (then every
    /// hypothesis is matched pair by pair).
    graph: Option<Graph>,
    /// The longest sentence, in tokens.
    max_length: usize,
    /// `groups[label * (max_length + 1) + n]`: the sentences of that class and length.
    groups: Vec<Vec<usize>>,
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

/// One list of hypotheses for [`Docks::analyse_lists`]: texts and phonemes in N-best order,
/// the edit costs to match them under, and whether each hypothesis's own closest sentence is
/// wanted.
#[derive(Clone, Copy, Debug)]
pub struct Query<'a> {
    pub costs: Costs,
    pub texts: &'a [&'a str],
    pub phones: &'a [Vec<Phone>],
    pub own_matches: bool,
}

/// What DOCKS made of one list of a [`Docks::analyse_lists`] search.
#[derive(Clone, Debug, PartialEq)]
pub struct Analysis {
    /// The closest (hypothesis, sentence) pair ([`Docks::best_match`] under the list's costs).
    pub best: DocksMatch,
    /// For every hypothesis the best γ of each class (indexed by [`Label::index`]).
    pub each: Vec<[f64; 8]>,
    /// Every hypothesis's own closest sentence, when the query asked for them (else empty).
    pub matches: Vec<HypothesisMatch>,
}

/// γ = max(0, 1 − L/|s|).
pub fn confidence(distance: usize, sentence_length: usize) -> Confidence {
    if sentence_length == 0 {
        return Confidence::ZERO;
    }
    Confidence::clamped(1.0 - distance as f64 / sentence_length as f64)
}

mod graph;

use graph::{Graph, Row, GRAPH_MAX_TOKENS, LANES};

impl Docks {
    /// DOCKS over the lexicon's command sentences.
    pub fn new(lexicon: &Lexicon) -> Docks {
        let sentences: Vec<Sentence> = lexicon
            .commands
            .iter()
            .map(|c| Sentence::new(c.label, c.text.clone(), lexicon.phonemes(&c.text)))
            .collect();
        let max_length = sentences.iter().map(|s| s.phones.len()).max().unwrap_or(0);
        let mut groups = vec![Vec::new(); 8 * (max_length + 1)];
        for (i, s) in sentences.iter().enumerate() {
            groups[s.label.index() * (max_length + 1) + s.phones.len()].push(i);
        }
        let graph = (max_length <= GRAPH_MAX_TOKENS).then(|| Graph::new(&sentences));
        Docks {
            sentences,
            graph,
            max_length,
            groups,
        }
    }

    /// Matches hypotheses (already in phonemes, in N-best order) against every sentence.
    /// Ties in distance go to the higher confidence (the longer sentence), then to the
    /// earlier hypothesis and sentence. `None` for an empty list.
    pub fn best_match(&self, texts: &[&str], phones: &[Vec<Phone>]) -> Option<DocksMatch> {
        self.analyse(texts, phones).map(|(m, _)| m)
    }

    /// For every hypothesis of the lists, class and sentence length n, the smallest distance
    /// from the hypothesis (under its list's costs) to a sentence of that class and length,
    /// `usize::MAX` where there is none: `table[(h * 8 + label) * (max_length + 1) + n]`, the
    /// lists' hypotheses numbered one after the other. One search: the graph matches 16
    /// hypotheses at a time, whatever their lists; one too long for it is compared with every
    /// sentence.
    fn table(&self, lists: &[(Costs, &[Vec<Phone>])]) -> Vec<usize> {
        #[cfg(test)]
        PASSES.with(|p| p.set(p.get() + 1));
        let stride = self.max_length + 1;
        let rows: Vec<Row> = lists
            .iter()
            .flat_map(|(costs, phones)| phones.iter().map(move |p| (*costs, p.as_slice())))
            .enumerate()
            .map(|(row, (costs, phones))| Row { row, costs, phones })
            .collect();
        let mut table = vec![usize::MAX; rows.len() * 8 * stride];
        let (short, long): (Vec<Row>, Vec<Row>) = rows
            .iter()
            .partition(|r| self.graph.is_some() && r.phones.len() <= self.graph_limit(&r.costs));
        if let Some(graph) = &self.graph {
            for chunk in short.chunks(LANES) {
                graph.search(chunk, stride, &mut table);
            }
        }
        for r in long {
            for s in &self.sentences {
                let n = s.phones.len();
                let cell = &mut table[(r.row * 8 + s.label.index()) * stride + n];
                *cell = (*cell).min(s.distance_with(&r.costs, r.phones));
            }
        }
        table
    }

    /// The longest hypothesis (in tokens) the graph matches exactly under `costs`: every
    /// distance the search keeps must fit a byte. A Levenshtein cell D[k][j] is at most
    /// max(k, j); a weighted one at most k · unit + j · outside (the path along the first row
    /// and down), so with m tokens every cell and every kept distance is at most
    /// unit · max|s| + m · outside.
    fn graph_limit(&self, costs: &Costs) -> usize {
        if *costs == Costs::LEVENSHTEIN {
            return GRAPH_MAX_TOKENS;
        }
        let base = costs.unit as usize * self.max_length;
        match (255usize.checked_sub(base), costs.outside) {
            (None, _) => 0,
            (Some(_), 0) => GRAPH_MAX_TOKENS,
            (Some(room), o) => (room / o as usize).min(GRAPH_MAX_TOKENS),
        }
    }

    /// [`Docks::best_match`], and for every hypothesis the best γ of each class (indexed by
    /// [`Label::index`]): what the N-best confidence weighs (`super::confidence`).
    ///
    /// The result is that of comparing every pair (tested against it): the graph gives, for
    /// each hypothesis, the smallest distance to the sentences of each class and length, and
    /// γ only depends on those two numbers. The winning pair's distance, confidence and
    /// hypothesis follow from them; its sentence is the first, in file order, of the groups
    /// that reach them at exactly that distance.
    pub fn analyse(
        &self,
        texts: &[&str],
        phones: &[Vec<Phone>],
    ) -> Option<(DocksMatch, Vec<[f64; 8]>)> {
        self.analyse_with(&Costs::LEVENSHTEIN, texts, phones)
    }

    /// [`Docks::analyse`] under other edit costs, γ = max(0, 1 − L/(unit · |s|)): with
    /// [`Costs::LEVENSHTEIN`] exactly the paper's matching.
    pub fn analyse_with(
        &self,
        costs: &Costs,
        texts: &[&str],
        phones: &[Vec<Phone>],
    ) -> Option<(DocksMatch, Vec<[f64; 8]>)> {
        let query = Query {
            costs: *costs,
            texts,
            phones,
            own_matches: false,
        };
        let a = self.analyse_lists(&[query]).pop().flatten()?;
        Some((a.best, a.each))
    }

    /// [`Docks::analyse`], and each hypothesis's own closest sentence (what DOCKS would match
    /// it to alone: [`Docks::match_texts`] of that text), all from the same search.
    pub fn analyse_each(
        &self,
        texts: &[&str],
        phones: &[Vec<Phone>],
    ) -> Option<(DocksMatch, Vec<[f64; 8]>, Vec<HypothesisMatch>)> {
        let query = Query {
            costs: Costs::LEVENSHTEIN,
            texts,
            phones,
            own_matches: true,
        };
        let a = self.analyse_lists(&[query]).pop().flatten()?;
        Some((a.best, a.each, a.matches))
    }

    /// [`Docks::analyse_with`] of every list (and its own matches where asked), all from one
    /// search: each list's results are those of analysing it alone. `None` for an empty list.
    pub fn analyse_lists(&self, queries: &[Query]) -> Vec<Option<Analysis>> {
        let lists: Vec<(Costs, &[Vec<Phone>])> =
            queries.iter().map(|q| (q.costs, q.phones)).collect();
        let table = self.table(&lists);
        let size = 8 * (self.max_length + 1);
        let mut first = 0;
        queries
            .iter()
            .map(|q| {
                let rows = first..first + q.phones.len();
                first = rows.end;
                let table = &table[rows.start * size..rows.end * size];
                let (best, each) = self.analyse_table(&q.costs, q.texts, q.phones, table)?;
                let matches = if q.own_matches {
                    self.own_matches(&q.costs, q.texts, q.phones, table)
                } else {
                    Vec::new()
                };
                Some(Analysis {
                    best,
                    each,
                    matches,
                })
            })
            .collect()
    }

    /// Each hypothesis's own closest sentence, from a search's table.
    fn own_matches(
        &self,
        costs: &Costs,
        texts: &[&str],
        phones: &[Vec<Phone>],
        table: &[usize],
    ) -> Vec<HypothesisMatch> {
        (0..phones.len())
            .filter_map(|h| {
                let (distance, gamma, _, s) = self.closest(costs, phones, table, h..h + 1)?;
                Some(HypothesisMatch {
                    text: texts.get(h).map(|t| t.to_string()).unwrap_or_default(),
                    sentence: self.sentences[s].text.clone(),
                    distance,
                    confidence: gamma.value(),
                })
            })
            .collect()
    }

    /// The best γ of each class for every hypothesis, and the best pair, from a search's table.
    fn analyse_table(
        &self,
        costs: &Costs,
        texts: &[&str],
        phones: &[Vec<Phone>],
        table: &[usize],
    ) -> Option<(DocksMatch, Vec<[f64; 8]>)> {
        let stride = self.max_length + 1;
        let mut overall = [0.0f64; 8];
        let mut each = Vec::with_capacity(phones.len());
        for h in 0..phones.len() {
            let mut scores = [0.0f64; 8];
            for (label, score) in scores.iter_mut().enumerate() {
                let row = &table[(h * 8 + label) * stride..(h * 8 + label + 1) * stride];
                for (n, &d) in row.iter().enumerate().filter(|(_, &d)| d != usize::MAX) {
                    *score = score.max(costs.confidence(d, n).value()); // γA for unit costs
                }
            }
            for (o, s) in overall.iter_mut().zip(scores) {
                *o = o.max(s);
            }
            each.push(scores);
        }
        let (distance, gamma, h, s) = self.closest(costs, phones, table, 0..phones.len())?;
        Some((
            self.build_match(texts, h, s, distance, gamma, overall),
            each,
        ))
    }

    /// The closest (hypothesis, sentence) pair among the hypotheses `hs`: (distance, γ,
    /// hypothesis, sentence). Ties in distance go to the higher γ (the longer sentence), then
    /// to the earlier hypothesis; its sentence is the first, in file order, at that distance
    /// with that γ.
    fn closest(
        &self,
        costs: &Costs,
        phones: &[Vec<Phone>],
        table: &[usize],
        hs: std::ops::Range<usize>,
    ) -> Option<(usize, Confidence, usize, usize)> {
        let stride = self.max_length + 1;
        // (distance, γ reversed, hypothesis) of the best pair so far.
        let mut best: Option<(usize, std::cmp::Reverse<Confidence>, usize)> = None;
        for h in hs {
            for label in 0..8 {
                let row = &table[(h * 8 + label) * stride..(h * 8 + label + 1) * stride];
                for (n, &d) in row.iter().enumerate().filter(|(_, &d)| d != usize::MAX) {
                    let key = (d, std::cmp::Reverse(costs.confidence(d, n)), h);
                    if best.is_none_or(|b| key < b) {
                        best = Some(key);
                    }
                }
            }
        }
        let (distance, std::cmp::Reverse(gamma), h) = best?;
        let mut candidates: Vec<usize> = (0..8)
            .flat_map(|label| (0..stride).map(move |n| (label, n)))
            .filter(|&(label, n)| {
                table[(h * 8 + label) * stride + n] == distance
                    && costs.confidence(distance, n) == gamma
            })
            .flat_map(|(label, n)| self.groups[label * stride + n].iter().copied())
            .collect();
        candidates.sort_unstable();
        let s = candidates
            .into_iter()
            .find(|&s| self.sentences[s].distance_with(costs, &phones[h]) == distance)
            .expect("a group's smallest distance is some sentence's");
        Some((distance, gamma, h, s))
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
mod tests;
