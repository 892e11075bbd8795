//! DOCKS: domain post-processing of recognition hypotheses by phonetic matching (Twiefel et
//! al. 2014; paper §IV-A).
//!
//! Every hypothesis of the N-best list and every command sentence are compared as phoneme
//! sequences with the Levenshtein distance L. The label is that of the sentence at the
//! smallest distance, λA = argmin L(h_i, s_j), and the confidence γA = max(0, 1 − L/|s_j|).

use std::collections::HashMap;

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

/// γ = max(0, 1 − L/|s|).
pub fn confidence(distance: usize, sentence_length: usize) -> Confidence {
    if sentence_length == 0 {
        return Confidence::ZERO;
    }
    Confidence::clamped(1.0 - distance as f64 / sentence_length as f64)
}

/// How many hypotheses the graph search matches at once: one per byte of a 16-byte vector.
const LANES: usize = 16;
/// The longest hypothesis or sentence (in tokens) the graph search takes, its distances being
/// bytes; a longer hypothesis is matched pair by pair.
const GRAPH_MAX_TOKENS: usize = 250;

use lanes::Lanes;

/// One byte per hypothesis: a cell of the DP table for [`LANES`] hypotheses at once, in one
/// SSE2 register on x86_64 (every x86_64 processor has SSE2), a plain array elsewhere.
#[cfg(target_arch = "x86_64")]
mod lanes {
    use std::arch::x86_64::{__m128i, _mm_adds_epu8, _mm_min_epu8, _mm_set1_epi8};

    #[derive(Clone, Copy)]
    pub struct Lanes(__m128i);

    impl Lanes {
        #[inline(always)]
        pub fn splat(v: u8) -> Lanes {
            // SAFETY: SSE2 is part of every x86_64 target.
            Lanes(unsafe { _mm_set1_epi8(v as i8) })
        }

        #[inline(always)]
        pub fn from_array(a: [u8; super::LANES]) -> Lanes {
            // SAFETY: both types are 16 bytes of plain data, every bit pattern valid.
            Lanes(unsafe { std::mem::transmute::<[u8; 16], __m128i>(a) })
        }

        #[inline(always)]
        pub fn to_array(self) -> [u8; super::LANES] {
            // SAFETY: as in `from_array`.
            unsafe { std::mem::transmute::<__m128i, [u8; 16]>(self.0) }
        }

        /// Lane by lane, the smaller value.
        #[inline(always)]
        pub fn min(self, other: Lanes) -> Lanes {
            // SAFETY: SSE2 is part of every x86_64 target.
            Lanes(unsafe { _mm_min_epu8(self.0, other.0) })
        }

        /// Lane by lane, the sum (saturating at 255).
        #[inline(always)]
        pub fn add(self, other: Lanes) -> Lanes {
            // SAFETY: SSE2 is part of every x86_64 target.
            Lanes(unsafe { _mm_adds_epu8(self.0, other.0) })
        }
    }
}

#[cfg(not(target_arch = "x86_64"))]
mod lanes {
    #[derive(Clone, Copy)]
    pub struct Lanes([u8; super::LANES]);

    impl Lanes {
        pub fn splat(v: u8) -> Lanes {
            Lanes([v; super::LANES])
        }

        pub fn from_array(a: [u8; super::LANES]) -> Lanes {
            Lanes(a)
        }

        pub fn to_array(self) -> [u8; super::LANES] {
            self.0
        }

        pub fn min(self, other: Lanes) -> Lanes {
            Lanes(std::array::from_fn(|i| self.0[i].min(other.0[i])))
        }

        pub fn add(self, other: Lanes) -> Lanes {
            Lanes(std::array::from_fn(|i| {
                self.0[i].saturating_add(other.0[i])
            }))
        }
    }
}

/// The sentences' phoneme sequences as one graph: their trie, with the nodes of the same depth
/// that have the same continuations (and end the same classes' sentences) merged. A node's
/// Levenshtein DP row against a hypothesis is the elementwise minimum of the rows of the
/// prefixes that reach it, so shared prefixes and shared endings are computed once; and since
/// a node has one depth, the row where sentences end gives the smallest distance among the
/// sentences of that length and class (what γ needs, with |s| known).
#[derive(Clone, Debug)]
struct Graph {
    /// The nodes of depth k are `layers[k]..layers[k + 1]`; node 0 (depth 0) is the root.
    layers: Vec<usize>,
    /// The edges into node i are `edges[into[i]..into[i + 1]]`: (parent, token), the parent
    /// counted from the first node of its layer (its row in the previous layer's buffer).
    into: Vec<usize>,
    edges: Vec<(usize, u8)>,
    /// The nodes where sentences end, in node order: (node, bit `l` set for each class `l`
    /// with a sentence ending there); those of depth k are `ends[ends_at[k]..ends_at[k + 1]]`.
    ends: Vec<(usize, u8)>,
    ends_at: Vec<usize>,
    /// The widest layer.
    width: usize,
}

impl Graph {
    fn new(sentences: &[Sentence]) -> Graph {
        // The trie: children sorted by token, each node's depth and the classes ending there.
        let mut kids: Vec<Vec<(u8, usize)>> = vec![Vec::new()];
        let mut depth = vec![0usize];
        let mut ends = vec![0u8];
        for s in sentences {
            let mut node = 0;
            for p in &s.phones {
                let t = p.index() as u8;
                node = match kids[node].binary_search_by_key(&t, |k| k.0) {
                    Ok(i) => kids[node][i].1,
                    Err(i) => {
                        let child = kids.len();
                        kids[node].insert(i, (t, child));
                        kids.push(Vec::new());
                        depth.push(depth[node] + 1);
                        ends.push(0);
                        child
                    }
                };
            }
            ends[node] |= 1 << s.label.index();
        }
        // Merge equal nodes from the deepest up: a node's key is its depth, its classes and
        // its children after merging.
        let mut order: Vec<usize> = (0..kids.len()).collect();
        order.sort_by_key(|&i| std::cmp::Reverse(depth[i])); // stable: ties in trie order
        let mut merged = vec![0usize; kids.len()];
        // (depth, classes ending, children) → merged node.
        type Key = (usize, u8, Vec<(u8, usize)>);
        let mut register: HashMap<Key, usize> = HashMap::new();
        let mut unique: Vec<usize> = Vec::new(); // a trie node standing for each merged one
        for i in order {
            let key = (
                depth[i],
                ends[i],
                kids[i].iter().map(|&(t, c)| (t, merged[c])).collect(),
            );
            merged[i] = *register.entry(key).or_insert_with(|| {
                unique.push(i);
                unique.len() - 1
            });
        }
        // Number the merged nodes by depth, root first (they were made deepest first).
        let count = unique.len();
        let number = |u: usize| count - 1 - u;
        let max_depth = depth.iter().copied().max().unwrap_or(0);
        let mut layers = vec![0usize; max_depth + 2];
        for &i in &unique {
            layers[depth[i] + 1] += 1;
        }
        for k in 1..layers.len() {
            layers[k] += layers[k - 1];
        }
        let mut incoming: Vec<Vec<(usize, u8)>> = vec![Vec::new(); count];
        let mut node_ends = vec![0u8; count];
        for (u, &i) in unique.iter().enumerate() {
            node_ends[number(u)] = ends[i];
            for &(t, c) in &kids[i] {
                let slot = number(u) - layers[depth[i]];
                incoming[number(merged[c])].push((slot, t));
            }
        }
        let mut into = Vec::with_capacity(count + 1);
        into.push(0);
        let mut edges = Vec::new();
        for e in incoming {
            edges.extend(e);
            into.push(edges.len());
        }
        let mut terminal = Vec::new();
        let mut ends_at = vec![0];
        for k in 0..=max_depth {
            terminal.extend(
                (layers[k]..layers[k + 1])
                    .filter(|&node| node_ends[node] != 0)
                    .map(|node| (node, node_ends[node])),
            );
            ends_at.push(terminal.len());
        }
        let width = layers.windows(2).map(|w| w[1] - w[0]).max().unwrap_or(0);
        Graph {
            layers,
            into,
            edges,
            ends: terminal,
            ends_at,
            width,
        }
    }

    /// For up to [`LANES`] hypotheses (index in the list, phonemes) of at most
    /// [`GRAPH_MAX_TOKENS`] tokens, the smallest distance to the sentences of each class and
    /// length, into `table` (as in [`Docks::table`]).
    fn search(
        &self,
        costs: &Costs,
        hyps: &[(usize, &[Phone])],
        stride: usize,
        table: &mut [usize],
    ) {
        debug_assert!(hyps.len() <= LANES);
        // A row holds the cells j = 0..=m of every hypothesis.
        let w = 1 + hyps.iter().map(|(_, h)| h.len()).max().unwrap_or(0);
        // neq[t * w + j]: 0 in the lanes whose hypothesis has token t at position j − 1, the
        // substitution's cost in the others.
        let mut bytes = vec![[costs.unit; LANES]; Phone::COUNT * w];
        for (lane, (_, h)) in hyps.iter().enumerate() {
            for (j, p) in h.iter().enumerate() {
                bytes[p.index() * w + j + 1][lane] = 0;
            }
        }
        let neq: Vec<Lanes> = bytes.into_iter().map(Lanes::from_array).collect();
        SCRATCH.with_borrow_mut(|(prev, cur)| {
            // Every row is written before it is read: the buffers only grow.
            for buffer in [&mut *prev, &mut *cur] {
                if buffer.len() < self.width * w {
                    buffer.resize(self.width * w, Lanes::splat(0));
                }
            }
            self.layers_from_root(costs, hyps, w, &neq, prev, cur, stride, table);
        });
    }

    /// The search's rows, layer by layer from the root, in two buffers of a layer each.
    #[allow(clippy::too_many_arguments)]
    fn layers_from_root(
        &self,
        costs: &Costs,
        hyps: &[(usize, &[Phone])],
        w: usize,
        neq: &[Lanes],
        prev: &mut Vec<Lanes>,
        cur: &mut Vec<Lanes>,
        stride: usize,
        table: &mut [usize],
    ) {
        // Costs beyond a byte only saturate: the graph is used where every distance that
        // gives γ > 0 fits (`Docks::table_with`).
        let byte = |x: usize| Lanes::splat(x.min(255) as u8);
        let (del, ins) = (Lanes::splat(costs.unit), Lanes::splat(costs.insertion));
        for (j, cell) in prev[..w].iter_mut().enumerate() {
            *cell = byte(j * costs.outside as usize); // D[0][j] = j · outside
        }
        // Where the outside cost is below the insertion cost, a sentence's distance is the
        // best of its row's cells plus the hypothesis's tokens left over after it:
        // tail[j] = (m − j) · outside, none (255) past the hypothesis's end.
        let tail: Option<Vec<Lanes>> = (costs.outside < costs.insertion).then(|| {
            (0..w)
                .map(|j| {
                    Lanes::from_array(std::array::from_fn(|lane| match hyps.get(lane) {
                        Some((_, h)) if j <= h.len() => {
                            ((h.len() - j) * costs.outside as usize).min(255) as u8
                        }
                        _ => 255,
                    }))
                })
                .collect()
        });
        let tail = tail.as_deref();
        self.record(0, prev, w, hyps, tail, stride, table);
        for k in 1..self.layers.len() - 1 {
            let (first, last) = (self.layers[k], self.layers[k + 1]);
            for (row, node) in cur.chunks_exact_mut(w).zip(first..last) {
                // D[k][j] = min over the edges (parent, t) into the node of
                //   min(D'[k−1][j] + 1, D'[k−1][j−1] + [h_j ≠ t]), then min(·, D[k][j−1] + 1).
                let edges = &self.edges[self.into[node]..self.into[node + 1]];
                let (&(parent, t), others) = edges.split_last().expect("only the root has none");
                for (e, &(parent, t)) in others.iter().enumerate() {
                    let (p, ne) = (&prev[parent * w..][..w], &neq[t as usize * w..][..w]);
                    let mut diag = p[0];
                    for j in 1..w {
                        let step = p[j].add(del).min(diag.add(ne[j]));
                        row[j] = if e == 0 { step } else { row[j].min(step) };
                        diag = p[j];
                    }
                }
                // The last edge, the others' steps and the horizontal one, left to right.
                let (p, ne) = (&prev[parent * w..][..w], &neq[t as usize * w..][..w]);
                let mut left = byte(k * costs.unit as usize);
                row[0] = left;
                let mut diag = p[0];
                if others.is_empty() {
                    for j in 1..w {
                        left = p[j].add(del).min(diag.add(ne[j])).min(left.add(ins));
                        row[j] = left;
                        diag = p[j];
                    }
                } else {
                    for j in 1..w {
                        left = p[j].add(del).min(diag.add(ne[j])).min(left.add(ins));
                        left = left.min(row[j]);
                        row[j] = left;
                        diag = p[j];
                    }
                }
            }
            self.record(k, cur, w, hyps, tail, stride, table);
            std::mem::swap(prev, cur);
        }
    }

    /// Keeps the distances of the sentences of length `k` (their rows in `rows`): each
    /// hypothesis's last cell, or with `tail` the best of the row's cells plus the tail.
    #[allow(clippy::too_many_arguments)]
    fn record(
        &self,
        k: usize,
        rows: &[Lanes],
        w: usize,
        hyps: &[(usize, &[Phone])],
        tail: Option<&[Lanes]>,
        stride: usize,
        table: &mut [usize],
    ) {
        for &(node, ends) in &self.ends[self.ends_at[k]..self.ends_at[k + 1]] {
            let row = &rows[(node - self.layers[k]) * w..][..w];
            let best = tail.map(|tail| {
                row.iter()
                    .zip(tail)
                    .fold(Lanes::splat(255), |b, (r, t)| b.min(r.add(*t)))
                    .to_array()
            });
            for (lane, &(h, phones)) in hyps.iter().enumerate() {
                let d = match best {
                    Some(b) => b[lane],
                    None => row[phones.len()].to_array()[lane],
                } as usize;
                let mut labels = ends;
                while labels != 0 {
                    let label = labels.trailing_zeros() as usize;
                    labels &= labels - 1;
                    let cell = &mut table[(h * 8 + label) * stride + k];
                    *cell = (*cell).min(d);
                }
            }
        }
    }
}

thread_local! {
    /// The two layers of rows a search works in, kept from one search to the next.
    static SCRATCH: std::cell::RefCell<(Vec<Lanes>, Vec<Lanes>)> =
        const { std::cell::RefCell::new((Vec::new(), Vec::new())) };
}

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

    /// For every hypothesis, class and sentence length n, the smallest distance from the
    /// hypothesis to a sentence of that class and length, `usize::MAX` where there is none:
    /// `table[(h * 8 + label) * (max_length + 1) + n]`. The graph matches 16 hypotheses at a
    /// time; one too long for it is compared with every sentence.
    fn table(&self, costs: &Costs, phones: &[Vec<Phone>]) -> Vec<usize> {
        let stride = self.max_length + 1;
        let mut table = vec![usize::MAX; phones.len() * 8 * stride];
        let limit = self.graph_limit(costs);
        let (short, long): (Vec<usize>, Vec<usize>) =
            (0..phones.len()).partition(|&h| self.graph.is_some() && phones[h].len() <= limit);
        if let Some(graph) = &self.graph {
            for chunk in short.chunks(LANES) {
                let hyps: Vec<(usize, &[Phone])> =
                    chunk.iter().map(|&h| (h, phones[h].as_slice())).collect();
                graph.search(costs, &hyps, stride, &mut table);
            }
        }
        for h in long {
            for s in &self.sentences {
                let n = s.phones.len();
                let cell = &mut table[(h * 8 + s.label.index()) * stride + n];
                *cell = (*cell).min(s.distance_with(costs, &phones[h]));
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
        let stride = self.max_length + 1;
        let table = self.table(costs, phones);
        let mut overall = [0.0f64; 8];
        let mut each = Vec::with_capacity(phones.len());
        // (distance, γ reversed, hypothesis) of the best pair so far.
        let mut best: Option<(usize, std::cmp::Reverse<Confidence>, usize)> = None;
        for h in 0..phones.len() {
            let mut scores = [0.0f64; 8];
            for (label, score) in scores.iter_mut().enumerate() {
                let row = &table[(h * 8 + label) * stride..(h * 8 + label + 1) * stride];
                for (n, &d) in row.iter().enumerate().filter(|(_, &d)| d != usize::MAX) {
                    let gamma = costs.confidence(d, n); // γA for unit costs
                    *score = score.max(gamma.value());
                    let key = (d, std::cmp::Reverse(gamma), h);
                    if best.is_none_or(|b| key < b) {
                        best = Some(key);
                    }
                }
            }
            for (o, s) in overall.iter_mut().zip(scores) {
                *o = o.max(s);
            }
            each.push(scores);
        }
        let (distance, std::cmp::Reverse(gamma), h) = best?;
        // The first sentence in file order at that distance with that γ.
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
        Some((
            self.build_match(texts, h, s, distance, gamma, overall),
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
    use crate::speech::lexicon::{parse_commands, CommandSentence, Lexicon};
    use proptest::strategy::Strategy as _;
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

    /// The reference: DOCKS as it was before the graph search, every (hypothesis, sentence)
    /// pair whose length does not rule it out, each class's sentences visited outwards from
    /// the hypothesis's length (itself tested against [`Docks::best_match_exhaustive`]).
    fn analyse_by_pairs(
        d: &Docks,
        texts: &[&str],
        phones: &[Vec<Phone>],
    ) -> Option<(DocksMatch, Vec<[f64; 8]>)> {
        let mut by_length = vec![Vec::new(); 8];
        for (i, s) in d.sentences.iter().enumerate() {
            by_length[s.label.index()].push(i);
        }
        for v in &mut by_length {
            v.sort_by_key(|&i| d.sentences[i].phones.len());
        }
        let mut overall = [0.0f64; 8];
        let mut each = Vec::with_capacity(phones.len());
        let mut best: Option<(usize, std::cmp::Reverse<Confidence>, usize, usize)> = None;
        for (h, hp) in phones.iter().enumerate() {
            let m = hp.len();
            let mut scores = [0.0f64; 8];
            for (label, order) in by_length.iter().enumerate() {
                let split = order.partition_point(|&i| d.sentences[i].phones.len() < m);
                let (shorter, longer) = order.split_at(split);
                let mut visit = |s: usize| -> bool {
                    let sentence = &d.sentences[s];
                    let n = sentence.phones.len();
                    let bound = m.abs_diff(n);
                    if best.is_some_and(|(d, ..)| bound > d)
                        && confidence(bound, n).value() < scores[label]
                    {
                        return false;
                    }
                    let distance = sentence.distance(hp);
                    let gamma = confidence(distance, n);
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
            d.build_match(texts, h, s, distance, confidence, overall),
            each,
        ))
    }

    /// The graph search gives exactly what the references give: the pair, its distance, γA,
    /// the sentence chosen among ties, and every hypothesis's class scores.
    fn assert_same_as_by_pairs(
        d: &Docks,
        texts: &[&str],
        phones: &[Vec<Phone>],
    ) -> Result<(), proptest::test_runner::TestCaseError> {
        let fast = d.analyse(texts, phones);
        proptest::prop_assert_eq!(&fast, &analyse_by_pairs(d, texts, phones), "{:?}", texts);
        proptest::prop_assert_eq!(
            fast.map(|(m, _)| m),
            d.best_match_exhaustive(texts, phones),
            "{:?}",
            texts
        );
        Ok(())
    }

    const WORDS: [&str; 24] = [
        "go", "left", "right", "the", "it", "pick", "up", "to", "home", "stop", "clean", "table",
        "what", "time", "please", "can", "you", "a", "drop", "cup", "get", "i", "eye", "moved",
    ];

    fn words(max: usize) -> impl proptest::strategy::Strategy<Value = String> {
        proptest::collection::vec(proptest::sample::select(WORDS.to_vec()), 0..max)
            .prop_map(|w| w.join(" "))
    }

    proptest::proptest! {
        #![proptest_config(proptest::test_runner::Config::with_cases(48))]
        #[test]
        fn the_graph_search_equals_every_pair_on_the_bundled_sentences(
            texts in proptest::collection::vec(words(9), 1..20),
            noise in proptest::collection::vec(proptest::collection::vec(0u8..40, 0..40), 0..3),
        ) {
            let (lex, d) = docks();
            let texts: Vec<&str> = texts.iter().map(String::as_str).collect();
            let mut phones: Vec<Vec<Phone>> = texts.iter().map(|t| lex.phonemes(t)).collect();
            // Phoneme strings no text would give (and no text for them: texts run short).
            phones.extend(noise.iter().map(|v| super::tests::phones(v)));
            assert_same_as_by_pairs(&d, &texts, &phones)?;
        }

        #[test]
        fn the_graph_search_equals_every_pair_on_random_sentence_sets(
            sentences in proptest::collection::vec((1usize..8, words(6)), 1..60),
            texts in proptest::collection::vec(words(7), 1..12),
        ) {
            let commands = sentences
                .iter()
                .map(|(l, text)| CommandSentence { label: Label::ADVICE[*l - 1], text: text.clone() })
                .collect();
            let lex = Lexicon::with_commands(commands, Path::new("random.txt"));
            let d = Docks::new(&lex);
            let texts: Vec<&str> = texts.iter().map(String::as_str).collect();
            let phones: Vec<Vec<Phone>> = texts.iter().map(|t| lex.phonemes(t)).collect();
            assert_same_as_by_pairs(&d, &texts, &phones)?;
        }
    }

    #[test]
    fn the_graph_search_equals_every_pair_on_the_committed_nbest_lists() {
        let (lex, d) = docks();
        let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("recordings/speech");
        let mut lists = 0;
        let mut dirs = vec![root];
        while let Some(dir) = dirs.pop() {
            for entry in std::fs::read_dir(&dir).unwrap() {
                let path = entry.unwrap().path();
                if path.is_dir() {
                    dirs.push(path);
                } else if path.to_string_lossy().ends_with(".nbest.json") {
                    let sidecar = crate::speech::replay::read_sidecar(
                        &path.with_extension("").with_extension("wav"),
                    )
                    .unwrap();
                    let texts: Vec<&str> = sidecar.nbest.iter().map(|h| h.text.as_str()).collect();
                    let phones: Vec<Vec<Phone>> = texts.iter().map(|t| lex.phonemes(t)).collect();
                    let fast = d.analyse(&texts, &phones);
                    let r = analyse_by_pairs(&d, &texts, &phones);
                    assert_eq!(fast, r, "{}", path.display());
                    lists += 1;
                }
            }
        }
        assert!(lists > 300, "{lists} lists");
    }

    /// The best pair (distance, γ, hypothesis, sentence) and every hypothesis's class γs.
    type ByPairs = ((usize, Confidence, usize, String), Vec<[f64; 8]>);

    /// The spotting match by every pair: per hypothesis the best γ of each class, and the
    /// best pair (smallest distance, then higher γ, then earlier hypothesis and sentence).
    fn spotting_by_pairs(d: &Docks, costs: &Costs, phones: &[Vec<Phone>]) -> Option<ByPairs> {
        let mut each = Vec::new();
        let mut best: Option<(usize, std::cmp::Reverse<Confidence>, usize, usize)> = None;
        for (h, hp) in phones.iter().enumerate() {
            let mut scores = [0.0f64; 8];
            for (s, sentence) in d.sentences.iter().enumerate() {
                let distance = costs.distance(&sentence.phones, hp);
                let gamma = costs.confidence(distance, sentence.phones.len());
                let slot = &mut scores[sentence.label.index()];
                *slot = slot.max(gamma.value());
                let key = (distance, std::cmp::Reverse(gamma), h, s);
                if best.is_none_or(|b| key < b) {
                    best = Some(key);
                }
            }
            each.push(scores);
        }
        let (distance, std::cmp::Reverse(gamma), h, s) = best?;
        Some(((distance, gamma, h, d.sentences[s].text.clone()), each))
    }

    proptest::proptest! {
        #![proptest_config(proptest::test_runner::Config::with_cases(32))]
        #[test]
        fn the_weighted_distance_with_unit_costs_is_levenshtein(
            a in proptest::collection::vec(0u8..6, 0..30),
            b in proptest::collection::vec(0u8..6, 0..30),
        ) {
            let (a, b) = (phones(&a), phones(&b));
            proptest::prop_assert_eq!(
                Costs::LEVENSHTEIN.distance(&a, &b),
                strsim::generic_levenshtein(&a, &b)
            );
            proptest::prop_assert_eq!(
                Costs::quarters(4, 4).distance(&a, &b),
                4 * strsim::generic_levenshtein(&a, &b)
            );
        }

        #[test]
        fn the_graph_search_equals_every_pair_under_spotting_costs(
            texts in proptest::collection::vec(words(9), 1..18),
            insertion in 1u8..=4,
            outside in 0u8..=4,
        ) {
            let (lex, d) = docks();
            let costs = Costs::quarters(insertion, outside);
            let texts: Vec<&str> = texts.iter().map(String::as_str).collect();
            let phones: Vec<Vec<Phone>> = texts.iter().map(|t| lex.phonemes(t)).collect();
            let fast = d.analyse_with(&costs, &texts, &phones);
            let slow = spotting_by_pairs(&d, &costs, &phones);
            let fast = fast.map(|(m, each)| {
                ((m.distance, m.confidence, m.hypothesis_index, m.sentence), each)
            });
            proptest::prop_assert_eq!(fast, slow, "{:?} {:?}", texts, costs);
        }
    }

    #[test]
    fn hypotheses_too_long_for_the_graph_are_matched_pair_by_pair() {
        let (lex, d) = docks();
        let long = ["go left please "; 30].concat();
        let texts = ["go lift", long.as_str(), "stop"];
        let phones: Vec<Vec<Phone>> = texts.iter().map(|t| lex.phonemes(t)).collect();
        assert!(phones[1].len() > GRAPH_MAX_TOKENS);
        assert_same_as_by_pairs(&d, &texts, &phones).unwrap();
        // A sentence too long for the graph: everything goes pair by pair.
        let p = Path::new("long.txt");
        let mut commands = vec![CommandSentence {
            label: Label::GoLeft,
            text: long.clone(),
        }];
        commands.push(CommandSentence {
            label: Label::Abort,
            text: "stop".into(),
        });
        let lex = Lexicon::with_commands(commands, p);
        let d = Docks::new(&lex);
        assert!(d.graph.is_none());
        let phones: Vec<Vec<Phone>> = texts.iter().map(|t| lex.phonemes(t)).collect();
        assert_same_as_by_pairs(&d, &texts, &phones).unwrap();
        assert_eq!(d.best_match(&texts, &phones).unwrap().distance, 0);
    }

    #[test]
    fn the_graph_shares_prefixes_and_endings() {
        let (_, d) = docks();
        let g = d.graph.as_ref().unwrap();
        let tokens: usize = d.sentences.iter().map(|s| s.phones.len()).sum();
        // 2,662 sentences of 50,000 tokens: fewer than one edge in ten tokens.
        assert!(
            g.edges.len() * 10 < tokens,
            "{} edges, {tokens} tokens",
            g.edges.len()
        );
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
