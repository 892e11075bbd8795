//! A Growing When Required network (Marsland, Shapiro & Nehmzow 2002), as used by both layers
//! of the gesture hierarchy (paper §IV-B, Table I).
//!
//! On the firing threshold: with the habituation rule h ← h + τ(κ(1 − h) − 1), κ = 1.05, a
//! counter falls geometrically towards its floor 1 − 1/κ ≈ 0.048 and never below it, so the
//! printed f_T = 0.01 read literally would forbid every insertion. The paper's intent is to
//! insert "for a well-trained best-matching neuron"; we honour it by measuring the counter from
//! its floor: insertion needs h_b − (1 − 1/κ) < f_T, which a neuron reaches after about 13
//! wins as best match with τ_b = 0.3 ([`FiringRule::AboveFloor`], the default). The literal
//! reading is kept as [`FiringRule::Literal`] to show the pitfall.

use rand::seq::SliceRandom;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use super::search::{dist2_below, Blocks};
use crate::advice::Label;

/// A neuron found by a search: its index, squared distance and label.
pub type Nearest = (usize, f64, Label);

/// How the firing threshold f_T is compared with a best-matching neuron's counter.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FiringRule {
    /// h_b − (1 − 1/κ) < f_T: well trained means within f_T of the counter's floor.
    AboveFloor,
    /// h_b < f_T, as printed; with κ > 1 this never holds.
    Literal,
}

/// Training parameters of one GWR layer; defaults are Table I's layer 1.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct GwrParams {
    /// a_T: insert when the activity exp(−‖x − w_b‖) is below this.
    pub activity_threshold: f64,
    /// f_T: … and the best match's firing counter is this close to fully habituated.
    pub firing_threshold: f64,
    pub firing_rule: FiringRule,
    /// τ_b, τ_n: habituation rates of the best match and of its neighbours.
    pub tau_b: f64,
    pub tau_n: f64,
    /// κ of the habituation rule.
    pub kappa: f64,
    /// ε_b, ε_n: learning rates of the best match and of its neighbours.
    pub epsilon_b: f64,
    pub epsilon_n: f64,
    pub max_edge_age: u32,
    pub epochs: usize,
    /// A guard against runaway growth (not in the paper): no insertion beyond this many neurons.
    pub max_nodes: usize,
}

impl Default for GwrParams {
    fn default() -> Self {
        GwrParams {
            activity_threshold: 0.85,
            firing_threshold: 0.01,
            firing_rule: FiringRule::AboveFloor,
            tau_b: 0.3,
            tau_n: 0.1,
            kappa: 1.05,
            epsilon_b: 0.1,
            epsilon_n: 0.01,
            max_edge_age: 200,
            epochs: 100,
            max_nodes: 5000,
        }
    }
}

impl GwrParams {
    /// Table I, layer 1 (a_T = 0.85).
    pub fn layer1() -> Self {
        GwrParams::default()
    }

    /// Table I, layer 2 (a_T = 0.65).
    pub fn layer2() -> Self {
        GwrParams {
            activity_threshold: 0.65,
            ..GwrParams::default()
        }
    }

    /// The value habituating counters approach and never pass: 1 − 1/κ.
    pub fn counter_floor(&self) -> f64 {
        1.0 - 1.0 / self.kappa
    }

    fn well_trained(&self, h: f64) -> bool {
        match self.firing_rule {
            FiringRule::AboveFloor => h - self.counter_floor() < self.firing_threshold,
            FiringRule::Literal => h < self.firing_threshold,
        }
    }
}

/// A GWR network: neurons with weight vectors, habituating firing counters and label
/// histograms, linked by ageing edges.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Gwr {
    pub params: GwrParams,
    dim: usize,
    /// Weight vectors, one row of `dim` per neuron.
    weights: Vec<f64>,
    counters: Vec<f64>,
    /// Adjacency lists of (neighbour, age), kept symmetric.
    edges: Vec<Vec<(usize, u32)>>,
    /// How often each label's training inputs had this neuron as best match.
    histograms: Vec<[u32; 8]>,
}

#[cfg(test)]
fn dist2(a: &[f64], b: &[f64]) -> f64 {
    dist2_below(a, b, f64::INFINITY)
}

impl Gwr {
    /// A network of two neurons at the given weights (Marsland: start with two nodes).
    pub fn new(params: GwrParams, a: &[f64], b: &[f64]) -> Self {
        assert_eq!(a.len(), b.len(), "weights of one network share a dimension");
        let mut weights = a.to_vec();
        weights.extend_from_slice(b);
        Gwr {
            params,
            dim: a.len(),
            weights,
            counters: vec![1.0, 1.0],
            edges: vec![Vec::new(), Vec::new()],
            histograms: vec![[0; 8]; 2],
        }
    }

    /// Trains a network on `data` (rows of equal length, at least one), presenting them in a
    /// fresh random order each epoch (SPEC §4.3) drawn from `seed`.
    pub fn train(params: GwrParams, data: &[Vec<f64>], seed: u64) -> Self {
        assert!(!data.is_empty(), "training needs at least one input");
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut order: Vec<usize> = (0..data.len()).collect();
        order.shuffle(&mut rng);
        let second = order.get(1).copied().unwrap_or(order[0]);
        let mut net = Gwr::new(params, &data[order[0]], &data[second]);
        net.run_epochs(data, params.epochs, &mut order, &mut rng);
        net
    }

    /// Continues training a trained network on new `data` for `epochs`: neurons move towards
    /// it and new ones grow where it is far from every neuron (enrolment of a new trainer).
    pub fn continue_training(&mut self, data: &[Vec<f64>], epochs: usize, seed: u64) {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut order: Vec<usize> = (0..data.len()).collect();
        self.run_epochs(data, epochs, &mut order, &mut rng);
    }

    fn run_epochs(
        &mut self,
        data: &[Vec<f64>],
        epochs: usize,
        order: &mut [usize],
        rng: &mut ChaCha8Rng,
    ) {
        let mut blocks = Blocks::new(self.dim, &self.weights);
        for _ in 0..epochs {
            order.shuffle(rng);
            for &i in order.iter() {
                self.step_in(&data[i], &mut blocks);
            }
        }
    }

    /// Checks a network read from a file: consistent lengths, edges between existing neurons,
    /// finite weights. Every other method may then index freely.
    pub fn validate(&self) -> Result<(), String> {
        let n = self.counters.len();
        if self.dim == 0 || self.weights.len() != n * self.dim {
            return Err(format!(
                "{} weights for {n} neurons of dimension {}",
                self.weights.len(),
                self.dim
            ));
        }
        if self.edges.len() != n || self.histograms.len() != n {
            return Err(format!(
                "{n} neurons but {} edge lists and {} label histograms",
                self.edges.len(),
                self.histograms.len()
            ));
        }
        if !self.weights.iter().all(|w| w.is_finite()) {
            return Err("a weight is not a finite number".into());
        }
        if self.edges.iter().flatten().any(|&(j, _)| j >= n) {
            return Err("an edge leads to a neuron that does not exist".into());
        }
        Ok(())
    }

    pub fn len(&self) -> usize {
        self.counters.len()
    }

    pub fn is_empty(&self) -> bool {
        self.counters.is_empty()
    }

    pub fn dim(&self) -> usize {
        self.dim
    }

    pub fn weight(&self, i: usize) -> &[f64] {
        &self.weights[i * self.dim..(i + 1) * self.dim]
    }

    pub fn counter(&self, i: usize) -> f64 {
        self.counters[i]
    }

    pub fn histogram(&self, i: usize) -> &[u32; 8] {
        &self.histograms[i]
    }

    /// Neighbours of neuron `i` with the ages of their edges.
    pub fn neighbours(&self, i: usize) -> &[(usize, u32)] {
        &self.edges[i]
    }

    pub fn edge_count(&self) -> usize {
        self.edges.iter().map(Vec::len).sum::<usize>() / 2
    }

    /// The best-matching neuron b(x) = argmin_j ‖x − w_j‖ and its squared distance.
    pub fn best_match(&self, x: &[f64]) -> (usize, f64) {
        let mut best = (0, f64::INFINITY);
        for (j, w) in self.weights.chunks_exact(self.dim).enumerate() {
            let d = dist2_below(x, w, best.1);
            if d < best.1 {
                best = (j, d);
            }
        }
        best
    }

    fn edge_index(&self, a: usize, b: usize) -> Option<usize> {
        self.edges[a].iter().position(|&(n, _)| n == b)
    }

    fn connect(&mut self, a: usize, b: usize) {
        for (x, y) in [(a, b), (b, a)] {
            match self.edge_index(x, y) {
                Some(k) => self.edges[x][k].1 = 0,
                None => self.edges[x].push((y, 0)),
            }
        }
    }

    fn disconnect(&mut self, a: usize, b: usize) {
        self.edges[a].retain(|&(n, _)| n != b);
        self.edges[b].retain(|&(n, _)| n != a);
    }

    /// One presentation of input `x` (Marsland 2002, steps 3–9).
    pub fn step(&mut self, x: &[f64]) {
        let mut blocks = Blocks::new(self.dim, &self.weights);
        self.step_in(x, &mut blocks);
    }

    /// [`Gwr::step`] with the training search's copy of the weights, `blocks`, kept equal to
    /// them (`run_epochs` keeps one for all its steps).
    fn step_in(&mut self, x: &[f64], blocks: &mut Blocks) {
        let p = self.params;
        let (s, ds, t) = blocks.two_best(x);
        if s != t {
            self.connect(s, t);
        }
        let activity = (-ds.sqrt()).exp();
        if activity < p.activity_threshold
            && p.well_trained(self.counters[s])
            && self.len() < p.max_nodes
            && s != t
        {
            // A new neuron halfway between the best match and the input.
            let r = self.len();
            let w: Vec<f64> = self
                .weight(s)
                .iter()
                .zip(x)
                .map(|(w, x)| (w + x) / 2.0)
                .collect();
            self.weights.extend_from_slice(&w);
            blocks.push(&w);
            self.counters.push(1.0);
            self.edges.push(Vec::new());
            self.histograms.push([0; 8]);
            self.connect(r, s);
            self.connect(r, t);
            self.disconnect(s, t);
        } else {
            // Move the best match and its neighbours towards the input, scaled by their counters.
            let dim = self.dim;
            let rate = p.epsilon_b * self.counters[s];
            for (w, xi) in self.weights[s * dim..(s + 1) * dim].iter_mut().zip(x) {
                *w += rate * (xi - *w);
            }
            blocks.set(s, self.weight(s));
            for k in 0..self.edges[s].len() {
                let n = self.edges[s][k].0;
                let rate = p.epsilon_n * self.counters[n];
                for (w, xi) in self.weights[n * dim..(n + 1) * dim].iter_mut().zip(x) {
                    *w += rate * (xi - *w);
                }
                blocks.set(n, self.weight(n));
            }
        }
        // Age the best match's edges.
        for k in 0..self.edges[s].len() {
            let n = self.edges[s][k].0;
            self.edges[s][k].1 += 1;
            if let Some(m) = self.edge_index(n, s) {
                self.edges[n][m].1 += 1;
            }
        }
        // Habituate: h ← h + τ(κ(1 − h) − 1).
        let hab = |h: f64, tau: f64| h + tau * (p.kappa * (1.0 - h) - 1.0);
        self.counters[s] = hab(self.counters[s], p.tau_b);
        for k in 0..self.edges[s].len() {
            let n = self.edges[s][k].0;
            self.counters[n] = hab(self.counters[n], p.tau_n);
        }
        // Remove edges older than the maximum age, then neurons left without edges.
        let old: Vec<usize> = self.edges[s]
            .iter()
            .filter(|&&(_, age)| age > p.max_edge_age)
            .map(|&(n, _)| n)
            .collect();
        for n in &old {
            self.disconnect(s, *n);
        }
        let mut isolated: Vec<usize> = old
            .into_iter()
            .chain([s])
            .filter(|&n| self.edges[n].is_empty())
            .collect();
        isolated.sort_unstable();
        isolated.dedup();
        for n in isolated.into_iter().rev() {
            if self.len() > 2 {
                self.remove(n, blocks);
            }
        }
    }

    /// Removes neuron `i` (which has no edges): the last neuron takes its index.
    fn remove(&mut self, i: usize, blocks: &mut Blocks) {
        debug_assert!(self.edges[i].is_empty());
        let last = self.len() - 1;
        let dim = self.dim;
        blocks.swap_remove(i, self.weight(last));
        if i != last {
            let (head, tail) = self.weights.split_at_mut(last * dim);
            head[i * dim..(i + 1) * dim].copy_from_slice(&tail[..dim]);
            for k in 0..self.edges[last].len() {
                let n = self.edges[last][k].0;
                for e in &mut self.edges[n] {
                    if e.0 == last {
                        e.0 = i;
                    }
                }
            }
        }
        self.weights.truncate(last * dim);
        self.counters.swap_remove(i);
        self.edges.swap_remove(i);
        self.histograms.swap_remove(i);
    }

    /// Attaches labels: every labelled input votes for its best-matching neuron.
    pub fn attach_labels<'a>(&mut self, inputs: impl IntoIterator<Item = (&'a [f64], Label)>) {
        self.histograms = vec![[0; 8]; self.len()];
        self.add_labels(inputs, 1);
    }

    /// Adds the votes of more labelled inputs, each counting `weight` times, to the
    /// histograms there are.
    pub fn add_labels<'a>(
        &mut self,
        inputs: impl IntoIterator<Item = (&'a [f64], Label)>,
        weight: u32,
    ) {
        for (x, label) in inputs {
            let (b, _) = self.best_match(x);
            self.histograms[b][label.index()] += weight;
        }
    }

    /// All votes the histograms hold.
    pub fn votes(&self) -> u64 {
        self.histograms
            .iter()
            .flatten()
            .map(|&c| u64::from(c))
            .sum()
    }

    /// The label of the best-matching neuron that carries labels (its histogram's mode), with
    /// that neuron's index; `None` if no neuron carries labels.
    pub fn classify(&self, x: &[f64]) -> Option<(Label, usize)> {
        self.nearest_labelled(x).0.map(|(j, _, l)| (l, j))
    }

    /// In one pass, the nearest labelled neuron and the nearest whose label is a gesture (not
    /// still): each as its index, squared distance and label (its histogram's mode; ties: the
    /// lower index); `None` where there is none. A neuron farther than both so far is left as
    /// soon as its partial distance shows it.
    pub fn nearest_labelled(&self, x: &[f64]) -> (Option<Nearest>, Option<Nearest>) {
        let (mut any, mut gesture): (Option<Nearest>, Option<Nearest>) = (None, None);
        for (j, w) in self.weights.chunks_exact(self.dim).enumerate() {
            if self.histograms[j].iter().all(|&c| c == 0) {
                continue;
            }
            let bound = match (any, gesture) {
                (Some(a), Some(g)) => a.1.max(g.1),
                _ => f64::INFINITY,
            };
            let d = dist2_below(x, w, bound);
            let nearer = |n: Option<Nearest>| n.is_none_or(|(_, b, _)| d < b);
            if !(nearer(any) || nearer(gesture)) {
                continue;
            }
            let Some(label) = self.label(j) else {
                continue;
            };
            if nearer(any) {
                any = Some((j, d, label));
            }
            if label.is_advice() && nearer(gesture) {
                gesture = Some((j, d, label));
            }
        }
        (any, gesture)
    }

    /// Neuron `j`'s label: its histogram's mode (ties: the label first in [`Label::GESTURE`]);
    /// `None` if no training input voted for it.
    pub fn label(&self, j: usize) -> Option<Label> {
        let h = self.histograms.get(j)?;
        if h.iter().all(|&c| c == 0) {
            return None;
        }
        let k = (0..8).max_by_key(|&k| (h[k], std::cmp::Reverse(k)))?;
        Some(Label::GESTURE[k])
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::Rng;

    const CENTRES: [[f64; 2]; 3] = [[0.0, 0.0], [4.0, 0.0], [0.0, 4.0]];

    fn clusters(n: usize, seed: u64) -> Vec<Vec<f64>> {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        (0..n)
            .map(|i| {
                let c = CENTRES[i % 3];
                vec![
                    c[0] + rng.random_range(-0.3..0.3),
                    c[1] + rng.random_range(-0.3..0.3),
                ]
            })
            .collect()
    }

    fn cluster_of(w: &[f64]) -> usize {
        (0..3)
            .min_by(|&a, &b| dist2(w, &CENTRES[a]).total_cmp(&dist2(w, &CENTRES[b])))
            .unwrap()
    }

    fn params() -> GwrParams {
        GwrParams {
            epochs: 20,
            max_edge_age: 50,
            ..GwrParams::layer1()
        }
    }

    #[test]
    fn grows_into_separate_clusters_whose_edges_do_not_cross() {
        let data = clusters(300, 1);
        let p = GwrParams {
            epochs: 30,
            max_edge_age: 20,
            ..params()
        };
        let net = Gwr::train(p, &data, 7);
        assert!(net.len() > 10, "grew to {} neurons", net.len());
        // Edges age only when one of their ends wins, so a neuron no input selects any more
        // may keep a stale edge; every living neuron's edges stay inside its cluster.
        let mut wins = vec![0; net.len()];
        for x in &data {
            wins[net.best_match(x).0] += 1;
        }
        assert!(wins.iter().filter(|&&w| w == 0).count() * 10 < net.len());
        let mut per_cluster = [0; 3];
        for i in 0..net.len() {
            let c = cluster_of(net.weight(i));
            assert!(
                dist2(net.weight(i), &CENTRES[c]) < 0.5 * 0.5,
                "neuron {i} lies between clusters"
            );
            per_cluster[c] += 1;
            for &(n, age) in net.neighbours(i) {
                if wins[i] > 0 && wins[n] > 0 {
                    assert_eq!(
                        cluster_of(net.weight(n)),
                        c,
                        "edge across clusters survived"
                    );
                }
                assert!(age <= net.params.max_edge_age);
            }
        }
        assert!(per_cluster.iter().all(|&c| c > 0), "{per_cluster:?}");
        // the network is symmetric and every neuron has an edge
        for i in 0..net.len() {
            assert!(!net.neighbours(i).is_empty());
            for &(n, age) in net.neighbours(i) {
                assert!(net.neighbours(n).contains(&(i, age)));
            }
        }
    }

    #[test]
    fn edges_age_out_and_isolated_neurons_are_removed() {
        // Two far inputs, one presented only at first: its edge ages out and the neuron left
        // alone is pruned, except that a network keeps at least two neurons.
        let p = GwrParams {
            max_edge_age: 5,
            ..params()
        };
        let mut net = Gwr::new(p, &[0.0, 0.0], &[1.0, 0.0]);
        let far = [10.0, 10.0];
        for _ in 0..20 {
            net.step(&[0.0, 0.0]);
            net.step(&[1.0, 0.0]);
        }
        let n_before = net.len();
        net.step(&far); // new neuron near `far`, linked to the two best
        net.step(&far);
        let near_far = |net: &Gwr| (0..net.len()).filter(|&i| net.weight(i)[0] > 2.0).count();
        assert_eq!(net.len(), n_before + 1);
        assert_eq!(near_far(&net), 1);
        for _ in 0..30 {
            net.step(&[0.0, 0.0]);
            net.step(&[1.0, 0.0]);
        }
        assert_eq!(
            near_far(&net),
            0,
            "the neuron whose edges aged out was removed"
        );
        for i in 0..net.len() {
            for &(_, age) in net.neighbours(i) {
                assert!(age <= 5);
            }
        }
    }

    #[test]
    fn counters_never_pass_their_floor_so_the_literal_threshold_blocks_insertion() {
        let data = clusters(150, 2);
        let literal = GwrParams {
            firing_rule: FiringRule::Literal,
            ..params()
        };
        let net = Gwr::train(literal, &data, 3);
        assert_eq!(net.len(), 2, "no insertion under the literal f_T");
        let floor = literal.counter_floor();
        assert!((floor - 0.047619).abs() < 1e-5);
        assert!((0..net.len()).all(|i| net.counter(i) >= floor));
        assert!(Gwr::train(params(), &data, 3).len() > 2);
    }

    #[test]
    fn the_training_searchs_copy_of_the_weights_follows_every_step() {
        // Insertions, moves and removals (edges ageing out fast) on inputs of layer 2's width:
        // after every step the blocks the search reads equal the network's weights.
        let p = GwrParams {
            max_edge_age: 4,
            ..GwrParams::layer2()
        };
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        let inputs: Vec<Vec<f64>> = (0..400)
            .map(|i| {
                let c = (i % 5) as f64;
                (0..33).map(|_| c + rng.random_range(-0.2..0.2)).collect()
            })
            .collect();
        let mut net = Gwr::new(p, &inputs[0], &inputs[1]);
        let mut blocks = Blocks::new(net.dim, &net.weights);
        let (mut grew, mut shrank) = (false, false);
        for x in inputs.iter().cycle().take(4000) {
            let before = net.len();
            net.step_in(x, &mut blocks);
            grew |= net.len() > before;
            shrank |= net.len() < before;
            assert_eq!(blocks, Blocks::new(net.dim, &net.weights));
        }
        assert!(grew && shrank, "the steps inserted and removed neurons");
    }

    #[test]
    fn training_is_deterministic_under_a_seed() {
        let data = clusters(90, 4);
        assert_eq!(
            Gwr::train(params(), &data, 5),
            Gwr::train(params(), &data, 5)
        );
    }

    #[test]
    fn labels_attach_to_best_matches() {
        let data = clusters(90, 5);
        let mut net = Gwr::train(params(), &data, 6);
        let labels = [Label::GO_LEFT, Label::GET, Label::Still];
        net.attach_labels(
            data.iter()
                .enumerate()
                .map(|(i, x)| (x.as_slice(), labels[i % 3])),
        );
        for (c, l) in CENTRES.iter().zip(labels) {
            assert_eq!(net.classify(c).unwrap().0, l);
        }
    }
}
