//! The two hierarchically arranged GWR networks (paper §IV-B, Fig. 4B): layer 1 learns feature
//! vectors; layer 2 learns trajectories of 3 consecutive layer-1 best-matching weight vectors
//! (eq. 1) and carries the gesture labels.

use serde::{Deserialize, Serialize};

use super::features::FEATURE_DIM;
use super::gwr::{Gwr, GwrParams};
use crate::advice::Label;

/// Length of a layer-2 trajectory, in layer-1 best matches (eq. 1).
pub const TRAJECTORY: usize = 3;

/// How much nearer a `still` neuron must be than the nearest gesture neuron for layer 2 to say
/// `still`: a factor of 1 + this on the distance (docs/gesture.md, *The still class*). The
/// training set's still vectors include every gesture's preparation and retraction, so a small,
/// quick stroke's trajectory can fall just nearer a still neuron than its own class's.
pub const STILL_MARGIN: f64 = 0.3;

/// Both networks, and how layer 2 labels a trajectory.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Hierarchy {
    pub layer1: Gwr,
    pub layer2: Gwr,
    /// Layer 2 says `still` only if its nearest still neuron is nearer than its nearest gesture
    /// neuron by a factor of 1 + this on the distance; 0: the nearest neuron's label, the
    /// paper's rule (and that of models saved before it).
    #[serde(default)]
    pub still_margin: f64,
}

/// Eq. 1: Ω(x_i) = {w_b(x_i), w_b(x_{i−1}), w_b(x_{i−2})}, concatenated; `bmus` newest first.
pub fn trajectory(layer1: &Gwr, bmus: [usize; TRAJECTORY]) -> Vec<f64> {
    let mut v = Vec::with_capacity(TRAJECTORY * layer1.dim());
    for b in bmus {
        v.extend_from_slice(layer1.weight(b));
    }
    v
}

/// Labelled, normalised feature sequences, one per recording (trajectories never span two).
pub type Sequences = [Vec<([f64; FEATURE_DIM], Label)>];

impl Hierarchy {
    /// Trains layer 1 on every feature vector, then layer 2 on the trajectories of layer-1
    /// best matches within each recording, and attaches each trajectory's label (that of its
    /// newest vector) to its layer-2 best match.
    pub fn train(sequences: &Sequences, p1: GwrParams, p2: GwrParams, seed: u64) -> Hierarchy {
        let inputs1: Vec<Vec<f64>> = sequences
            .iter()
            .flatten()
            .map(|(x, _)| x.to_vec())
            .collect();
        let layer1 = Gwr::train(p1, &inputs1, seed);
        let (inputs2, labels2) = Self::trajectories(&layer1, sequences);
        let mut layer2 = Gwr::train(p2, &inputs2, seed.wrapping_add(1));
        layer2.attach_labels(
            inputs2
                .iter()
                .map(Vec::as_slice)
                .zip(labels2.iter().copied()),
        );
        Hierarchy {
            layer1,
            layer2,
            still_margin: STILL_MARGIN,
        }
    }

    /// Continues training both layers on new sequences (enrolment): layer 1 on their vectors,
    /// layer 2 on their trajectories; their labels are added to the votes there are, weighted
    /// so the new trainer's few recordings count as much as the whole original training set
    /// (else a neuron the new trainer shares with another class keeps its old label).
    pub fn continue_training(&mut self, sequences: &Sequences, epochs: usize, seed: u64) {
        let inputs1: Vec<Vec<f64>> = sequences
            .iter()
            .flatten()
            .map(|(x, _)| x.to_vec())
            .collect();
        if inputs1.is_empty() {
            return;
        }
        self.layer1.continue_training(&inputs1, epochs, seed);
        let (inputs2, labels2) = Self::trajectories(&self.layer1, sequences);
        if inputs2.is_empty() {
            return;
        }
        self.layer2
            .continue_training(&inputs2, epochs, seed.wrapping_add(1));
        let weight = (self.layer2.votes() / inputs2.len() as u64).clamp(1, u64::from(u32::MAX));
        self.layer2.add_labels(
            inputs2
                .iter()
                .map(Vec::as_slice)
                .zip(labels2.iter().copied()),
            weight as u32,
        );
    }

    /// The layer-2 inputs of labelled sequences, with their labels.
    pub fn trajectories(layer1: &Gwr, sequences: &Sequences) -> (Vec<Vec<f64>>, Vec<Label>) {
        let mut inputs = Vec::new();
        let mut labels = Vec::new();
        for seq in sequences {
            let bmus: Vec<usize> = seq.iter().map(|(x, _)| layer1.best_match(x).0).collect();
            for i in TRAJECTORY - 1..seq.len() {
                inputs.push(trajectory(layer1, [bmus[i], bmus[i - 1], bmus[i - 2]]));
                labels.push(seq[i].1);
            }
        }
        (inputs, labels)
    }

    /// The label layer 2 gives a trajectory of layer-1 best matches (newest first): its
    /// nearest neuron's, but a gesture neuron within [`Hierarchy::still_margin`] of a nearest
    /// still neuron wins.
    pub fn predict(&self, bmus: [usize; TRAJECTORY]) -> Label {
        let x = trajectory(&self.layer1, bmus);
        let (Some((_, d, label)), gesture) = self.layer2.nearest_labelled(&x) else {
            return Label::Still;
        };
        if label.is_advice() || self.still_margin <= 0.0 {
            return label;
        }
        let reach = (1.0 + self.still_margin).powi(2) * d;
        match gesture {
            Some((_, g, gesture)) if g < reach => gesture,
            _ => label,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Layer 1 of two neurons (0 at the origin, 1 far away) and layer 2 of a still neuron and a
    /// `go_right` neuron, at `still` and `gesture` from the trajectory of three neuron-0 matches.
    fn hierarchy(still: f64, gesture: f64, still_margin: f64) -> Hierarchy {
        let origin = [0.0; FEATURE_DIM];
        let layer1 = Gwr::new(GwrParams::layer1(), &origin, &[5.0; FEATURE_DIM]);
        let at = |d: f64, axis: usize| {
            let mut w = vec![0.0; TRAJECTORY * FEATURE_DIM];
            w[axis] = d;
            w
        };
        let (s, g) = (at(still, 0), at(gesture, 1));
        let mut layer2 = Gwr::new(GwrParams::layer2(), &s, &g);
        layer2.attach_labels([
            (s.as_slice(), Label::Still),
            (g.as_slice(), Label::GO_RIGHT),
        ]);
        Hierarchy {
            layer1,
            layer2,
            still_margin,
        }
    }

    #[test]
    fn a_gesture_neuron_within_the_margin_of_the_nearest_still_one_wins() {
        // The gesture neuron 25 % farther than the still one: still by the paper's rule, the
        // gesture with a margin of 30 %.
        assert_eq!(hierarchy(1.0, 1.25, 0.0).predict([0; 3]), Label::Still);
        assert_eq!(hierarchy(1.0, 1.25, 0.3).predict([0; 3]), Label::GO_RIGHT);
        // 35 % farther: still either way; nearer: the gesture either way.
        assert_eq!(hierarchy(1.0, 1.35, 0.3).predict([0; 3]), Label::Still);
        assert_eq!(hierarchy(1.0, 0.9, 0.0).predict([0; 3]), Label::GO_RIGHT);
    }
}
