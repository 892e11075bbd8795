//! The graph search behind DOCKS: the command sentences' phoneme sequences as one graph,
//! matched against up to [`LANES`] hypotheses at once, one byte of a vector each.

use std::collections::HashMap;

use super::{Costs, Sentence};
use crate::speech::lexicon::Phone;

/// How many hypotheses the graph search matches at once: one per byte of a 16-byte vector.
pub(super) const LANES: usize = 16;
/// The longest hypothesis or sentence (in tokens) the graph search takes, its distances being
/// bytes; a longer hypothesis is matched pair by pair.
pub(super) const GRAPH_MAX_TOKENS: usize = 250;

/// One hypothesis of a search: its row in the table, its edit costs and its phonemes.
#[derive(Clone, Copy)]
pub(super) struct Row<'a> {
    pub row: usize,
    pub costs: Costs,
    pub phones: &'a [Phone],
}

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
pub(super) struct Graph {
    /// The nodes of depth k are `layers[k]..layers[k + 1]`; node 0 (depth 0) is the root.
    layers: Vec<usize>,
    /// The edges into node i are `edges[into[i]..into[i + 1]]`: (parent, token), the parent
    /// counted from the first node of its layer (its row in the previous layer's buffer).
    into: Vec<usize>,
    pub(super) edges: Vec<(usize, u8)>,
    /// The nodes where sentences end, in node order: (node, bit `l` set for each class `l`
    /// with a sentence ending there); those of depth k are `ends[ends_at[k]..ends_at[k + 1]]`.
    ends: Vec<(usize, u8)>,
    ends_at: Vec<usize>,
    /// The widest layer.
    width: usize,
}

impl Graph {
    pub(super) fn new(sentences: &[Sentence]) -> Graph {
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

    /// For up to [`LANES`] hypotheses (row in the table, edit costs, phonemes), each of at
    /// most [`GRAPH_MAX_TOKENS`] tokens and within its costs' byte limit, the smallest distance
    /// to the sentences of each class and length, into `table` (as in [`Docks::table`]). Each
    /// lane has its own costs, and no lane's cells depend on another's: a hypothesis's
    /// distances are those of searching it alone.
    pub(super) fn search(&self, hyps: &[Row], stride: usize, table: &mut [usize]) {
        debug_assert!(hyps.len() <= LANES);
        // A row holds the cells j = 0..=m of every hypothesis.
        let w = 1 + hyps.iter().map(|r| r.phones.len()).max().unwrap_or(0);
        // Each lane's costs (an unused lane's are never read).
        let lane = |f: fn(&Costs) -> u8| -> [u8; LANES] {
            std::array::from_fn(|l| hyps.get(l).map_or(1, |r| f(&r.costs)))
        };
        let unit = lane(|c| c.unit);
        // neq[t * w + j]: 0 in the lanes whose hypothesis has token t at position j − 1, the
        // substitution's cost in the others.
        let mut bytes = vec![unit; Phone::COUNT * w];
        for (lane, r) in hyps.iter().enumerate() {
            for (j, p) in r.phones.iter().enumerate() {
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
            self.layers_from_root(hyps, w, &neq, prev, cur, stride, table);
        });
    }

    /// The search's rows, layer by layer from the root, in two buffers of a layer each.
    #[allow(clippy::too_many_arguments)]
    fn layers_from_root(
        &self,
        hyps: &[Row],
        w: usize,
        neq: &[Lanes],
        prev: &mut Vec<Lanes>,
        cur: &mut Vec<Lanes>,
        stride: usize,
        table: &mut [usize],
    ) {
        // Costs beyond a byte only saturate: the graph is used where every distance that
        // gives γ > 0 fits (`Docks::graph_limit`). `by_lane(f)`: f of each lane's costs.
        let by_lane = |f: &dyn Fn(&Costs) -> usize| {
            Lanes::from_array(std::array::from_fn(|l| {
                hyps.get(l).map_or(255, |r| f(&r.costs).min(255) as u8)
            }))
        };
        let del = by_lane(&|c| c.unit as usize);
        let ins = by_lane(&|c| c.insertion as usize);
        for (j, cell) in prev[..w].iter_mut().enumerate() {
            *cell = by_lane(&|c| j * c.outside as usize); // D[0][j] = j · outside
        }
        // Where the outside cost is below the insertion cost, a sentence's distance is the
        // best of its row's cells plus the hypothesis's tokens left over after it:
        // tail[j] = (m − j) · outside, none (255) past the hypothesis's end. A lane whose
        // outside cost is its insertion cost takes its last cell alone (tail 0 at j = m, none
        // elsewhere), as when the whole search has no tail.
        let tail: Option<Vec<Lanes>> = hyps
            .iter()
            .any(|r| r.costs.outside < r.costs.insertion)
            .then(|| {
                (0..w)
                    .map(|j| {
                        Lanes::from_array(std::array::from_fn(|lane| match hyps.get(lane) {
                            Some(r)
                                if r.costs.outside < r.costs.insertion && j <= r.phones.len() =>
                            {
                                ((r.phones.len() - j) * r.costs.outside as usize).min(255) as u8
                            }
                            Some(r) if j == r.phones.len() => 0,
                            _ => 255,
                        }))
                    })
                    .collect()
            });
        let tail = tail.as_deref();
        self.record(0, prev, w, hyps, tail, stride, table);
        for k in 1..self.layers.len() - 1 {
            let (first, last) = (self.layers[k], self.layers[k + 1]);
            let column = by_lane(&|c| k * c.unit as usize); // D[k][0] = k · unit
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
                let mut left = column;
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
        hyps: &[Row],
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
            for (lane, r) in hyps.iter().enumerate() {
                let d = match best {
                    Some(b) => b[lane],
                    None => row[r.phones.len()].to_array()[lane],
                } as usize;
                let mut labels = ends;
                while labels != 0 {
                    let label = labels.trailing_zeros() as usize;
                    labels &= labels - 1;
                    let cell = &mut table[(r.row * 8 + label) * stride + k];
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
