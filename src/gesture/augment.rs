//! Training-set augmentation: more trainers out of the recordings there are. A mirrored copy
//! of every recording (left and right swapped, `go_left` ↔ `go_right`) makes one-hand gestures
//! hand-independent, and seeded variants change speed, amplitude, position, tracking noise and
//! dropped frames within the ranges a new trainer shows (issue 9: speed ×0.6–1.6, amplitude
//! ×0.7–1.3, noise up to σ = 15 mm, dropouts up to 5 %), and the trainer's height with the
//! same reach: features are scaled by the person's height (the depth of a hanging hand), and a
//! taller or shorter trainer's sideways and forward reach need not scale with it.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use super::skeleton::{Frame, Point};
use crate::advice::Label;

/// How the training set is augmented; saved with the model.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Augmentation {
    /// Add a mirrored copy of every recording.
    pub mirror: bool,
    /// Make each mirrored copy a seeded variant too (speed, amplitude, shift, noise, dropouts
    /// drawn from the ranges below), so the one extra copy per recording covers both the other
    /// hand and the ranges. Absent in models saved before it: plain mirrors.
    #[serde(default)]
    pub vary_mirrors: bool,
    /// Seeded variants per recording (and per mirrored copy).
    pub variants: usize,
    pub speed: (f64, f64),
    pub amplitude: (f64, f64),
    /// Added tracking noise, standard deviation in metres, drawn up to this.
    pub noise: f64,
    /// Share of frames dropped, drawn up to this.
    pub dropouts: f64,
    /// Sideways and depth shift of the whole person, metres, drawn up to ± this.
    pub shift: f64,
    /// A variant's performer's height relative to the recording's, drawn log-uniformly in
    /// this range, with the same sideways and forward reach ([`scale_height`]). Absent in
    /// models saved before it: (1, 1), the recordings' heights.
    #[serde(default = "same_height")]
    pub height: (f64, f64),
}

fn same_height() -> (f64, f64) {
    (1.0, 1.0)
}

impl Default for Augmentation {
    fn default() -> Self {
        Augmentation {
            mirror: true,
            // The issue asks for robustness to these ranges by training-time augmentation, so
            // the default covers them: every mirrored copy is a variant. Extra variants of
            // every copy (`--variants N`) would cost 3-4× the training time, over the 2 s
            // target (docs/gesture.md).
            vary_mirrors: true,
            variants: 0,
            speed: (0.6, 1.6),
            amplitude: (0.7, 1.3),
            noise: 0.015,
            dropouts: 0.05,
            shift: 0.5,
            // The training set's bodies span ×0.92–1.08 and new trainers' ×0.66–1.40
            // (recordings/gestures/*.toml with each repetition's ±8 %): the varied copies cover
            // that (docs/gesture.md: *Very tall and very short trainers*).
            height: (0.7, 1.4),
        }
    }
}

impl Augmentation {
    /// No augmentation: the recordings as they are.
    pub fn none() -> Self {
        Augmentation {
            mirror: false,
            vary_mirrors: false,
            variants: 0,
            ..Augmentation::same_height()
        }
    }

    /// The default without other heights (`--same-height`): variants keep the recordings'
    /// heights.
    pub fn same_height() -> Self {
        Augmentation {
            height: same_height(),
            ..Augmentation::default()
        }
    }

    /// The recordings, their mirrored (and, with `vary_mirrors`, varied) copies and the
    /// variants of both, in a fixed order.
    pub fn apply(&self, recordings: &[Vec<Frame>], seed: u64) -> Vec<Vec<Frame>> {
        let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0xA06_3E47);
        let mut base: Vec<Vec<Frame>> = recordings.to_vec();
        if self.mirror {
            for r in recordings {
                let m = mirror(r);
                base.push(if self.vary_mirrors {
                    self.vary(&m, &mut rng)
                } else {
                    m
                });
            }
        }
        let mut out = base.clone();
        for r in &base {
            for _ in 0..self.variants {
                out.push(self.vary(r, &mut rng));
            }
        }
        out
    }

    /// One variant: a random speed, amplitude, height, shift, noise and dropouts.
    pub fn vary(&self, frames: &[Frame], rng: &mut ChaCha8Rng) -> Vec<Frame> {
        let speed = rng.random_range(self.speed.0..=self.speed.1);
        let amplitude = rng.random_range(self.amplitude.0..=self.amplitude.1);
        let height = draw_height(self.height, rng);
        let shift = [
            rng.random_range(-self.shift..=self.shift),
            0.0,
            rng.random_range(-self.shift..=self.shift),
        ];
        let noise = rng.random_range(0.0..=self.noise);
        let dropouts = rng.random_range(0.0..=self.dropouts);
        let mut out = scale_height(
            &scale_amplitude(&resample(frames, speed), amplitude),
            height,
        );
        for f in &mut out {
            for p in f.joints.iter_mut().flatten() {
                for k in 0..3 {
                    p[k] += shift[k] + noise * gauss(rng);
                }
            }
        }
        let last = out.len().saturating_sub(1);
        let mut i = 0;
        out.retain(|_| {
            i += 1;
            i == 1 || i - 1 == last || !rng.random_bool(dropouts)
        });
        out
    }
}

/// A height factor drawn log-uniformly from `range` (as likely ×k as ×1/k about its middle);
/// drawn only when the range is not a single value, so `--same-height` trains the model that
/// was trained before heights were varied.
fn draw_height(range: (f64, f64), rng: &mut ChaCha8Rng) -> f64 {
    if range.0 < range.1 {
        rng.random_range(range.0.ln()..=range.1.ln()).exp()
    } else {
        range.0
    }
}

/// A standard normal draw (Box–Muller).
fn gauss(rng: &mut ChaCha8Rng) -> f64 {
    let u1: f64 = rng.random_range(f64::EPSILON..1.0);
    let u2: f64 = rng.random();
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

/// The label a gesture has when performed mirrored: left and right swap.
pub fn mirrored_label(label: Label) -> Label {
    match label {
        Label::GO_LEFT => Label::GO_RIGHT,
        Label::GO_RIGHT => Label::GO_LEFT,
        other => other,
    }
}

/// The recording mirrored about the head's vertical plane: each hand takes the other's place
/// (x' = 2·head_x − x) and `go_left` ↔ `go_right`.
pub fn mirror(frames: &[Frame]) -> Vec<Frame> {
    frames
        .iter()
        .map(|f| {
            let cx = f.joints[0].map_or(0.0, |h| h[0]);
            let m = |p: Option<Point>| p.map(|p| [2.0 * cx - p[0], p[1], p[2]]);
            Frame {
                t: f.t,
                joints: [m(f.joints[0]), m(f.joints[2]), m(f.joints[1])],
                label: f.label.map(mirrored_label),
            }
        })
        .collect()
}

/// The recording played `speed` times faster, at the same frame rate (linear interpolation).
pub fn resample(frames: &[Frame], speed: f64) -> Vec<Frame> {
    let (Some(first), Some(last)) = (frames.first(), frames.last()) else {
        return Vec::new();
    };
    let step = 1.0 / super::synth::FPS;
    let n = ((last.t - first.t) / speed / step).floor() as usize + 1;
    let mut j = 0;
    (0..n)
        .map(|i| {
            let src = first.t + i as f64 * step * speed;
            while j + 1 < frames.len() && frames[j + 1].t <= src {
                j += 1;
            }
            let (a, b) = (&frames[j], &frames[(j + 1).min(frames.len() - 1)]);
            let u = if b.t > a.t {
                ((src - a.t) / (b.t - a.t)).clamp(0.0, 1.0)
            } else {
                0.0
            };
            let joints = std::array::from_fn(|k| match (a.joints[k], b.joints[k]) {
                (Some(p), Some(q)) => Some(std::array::from_fn(|d| p[d] + u * (q[d] - p[d]))),
                (p, q) => p.or(q),
            });
            Frame {
                t: first.t + i as f64 * step,
                joints,
                label: if u < 0.5 { a.label } else { b.label },
            }
        })
        .collect()
}

/// Each hand's movement away from where it starts (its rest) scaled by `amplitude`.
pub fn scale_amplitude(frames: &[Frame], amplitude: f64) -> Vec<Frame> {
    let rest: [Option<Point>; 3] = std::array::from_fn(|k| frames.iter().find_map(|f| f.joints[k]));
    frames
        .iter()
        .map(|f| {
            let mut g = *f;
            for (joint, rest) in g.joints.iter_mut().zip(&rest).skip(1) {
                if let (Some(p), Some(r)) = (joint.as_mut(), rest) {
                    *p = std::array::from_fn(|d| r[d] + amplitude * (p[d] - r[d]));
                }
            }
            g
        })
        .collect()
}

/// The same performance by a person `height` times as tall whose arms reach as far sideways
/// and forward: every hand's height relative to the head ×`height`, its x and z as they are.
/// Features divide every length by the person's height, so to them this is the recording's
/// trainer with sideways and forward reach ×1/`height`: what a trainer of another build shows.
/// A frame whose head was lost uses the last head seen.
pub fn scale_height(frames: &[Frame], height: f64) -> Vec<Frame> {
    if height == 1.0 {
        return frames.to_vec();
    }
    let mut head = frames.iter().find_map(|f| f.joints[0]);
    frames
        .iter()
        .map(|f| {
            let mut g = *f;
            head = f.joints[0].or(head);
            if let Some(head) = head {
                for p in g.joints.iter_mut().skip(1).flatten() {
                    p[1] = head[1] + height * (p[1] - head[1]);
                }
            }
            g
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::gesture::features::{FeatureExtractor, FeatureOptions};
    use crate::gesture::synth::{repetition, Hand};

    #[test]
    fn mirroring_swaps_hands_and_go_left_with_go_right() {
        let frames = repetition(Label::GO_LEFT, 3, Some(Hand::Right));
        let m = mirror(&frames);
        assert_eq!(m.len(), frames.len());
        assert!(m.iter().any(|f| f.label == Some(Label::GO_RIGHT)));
        assert!(m.iter().all(|f| f.label != Some(Label::GO_LEFT)));
        let (f, g) = (&frames[10], &m[10]);
        let (h, r) = (f.joints[0].unwrap(), f.joints[2].unwrap());
        let l2 = g.joints[1].unwrap();
        assert!((l2[0] - (2.0 * h[0] - r[0])).abs() < 1e-12 && l2[1] == r[1]);
        let twice = mirror(&m);
        let close = twice.iter().zip(&frames).all(|(a, b)| {
            a.label == b.label
                && a.joints.iter().zip(&b.joints).all(|(p, q)| match (p, q) {
                    (Some(p), Some(q)) => p.iter().zip(q).all(|(x, y)| (x - y).abs() < 1e-9),
                    (p, q) => p.is_none() && q.is_none(),
                })
        });
        assert!(close, "mirroring twice is the identity");
    }

    /// The size the features are scaled by, as the stream estimates it.
    fn size(frames: &[Frame]) -> f64 {
        let mut fx = FeatureExtractor::new(FeatureOptions::default());
        frames.iter().for_each(|f| {
            fx.push(f);
        });
        fx.size()
    }

    /// A trainer of another height with the same reach: heights below the head scale (so
    /// does the size the features divide by), sideways and forward positions do not.
    #[test]
    fn a_variant_of_another_height_keeps_the_reach() {
        let frames = repetition(Label::DROP, 5, Some(Hand::Right));
        let tall = scale_height(&frames, 1.3);
        assert!((size(&tall) / size(&frames) - 1.3).abs() < 0.01);
        for (a, b) in frames.iter().zip(&tall) {
            let (Some(p), Some(q), Some([_, head, _])) = (a.joints[2], b.joints[2], a.joints[0])
            else {
                continue;
            };
            assert!(p[0] == q[0] && p[2] == q[2]);
            assert!((q[1] - head - 1.3 * (p[1] - head)).abs() < 1e-9);
        }
        assert_eq!(scale_height(&frames, 1.0), frames);
    }

    /// The training set's bodies span ×0.92–1.08, new trainers' ×0.66–1.40: the varied
    /// copies cover the new trainers' heights; the recordings stay as they are.
    #[test]
    fn varied_copies_span_the_new_trainers_heights() {
        let recordings: Vec<Vec<Frame>> = (0..8)
            .map(|seed| repetition(Label::GET, seed, Some(Hand::Right)))
            .collect();
        let span = |a: Augmentation| {
            let copies = a.apply(&recordings, 3);
            assert_eq!(copies[..8], recordings[..]);
            let sizes: Vec<f64> = copies[8..].iter().map(|r| size(r)).collect();
            let lo = sizes.iter().copied().fold(f64::MAX, f64::min);
            let hi = sizes.iter().copied().fold(f64::MIN, f64::max);
            (lo, hi)
        };
        let (lo, hi) = span(Augmentation::same_height());
        assert!(lo > 0.85 && hi < 1.15, "{lo} {hi}");
        let (lo, hi) = span(Augmentation::default());
        assert!(lo < 0.8 && hi > 1.2, "{lo} {hi}");
    }

    #[test]
    fn resampling_changes_the_duration_by_the_speed() {
        let frames = repetition(Label::GET, 4, None);
        let d = |f: &[Frame]| f.last().unwrap().t - f[0].t;
        let fast = resample(&frames, 1.5);
        assert!((d(&fast) - d(&frames) / 1.5).abs() < 0.05);
        let slow = resample(&frames, 0.6);
        assert!((d(&slow) - d(&frames) / 0.6).abs() < 0.05);
        assert!(slow.iter().any(|f| f.label == Some(Label::GET)));
    }

    #[test]
    fn variants_are_seeded_and_stay_in_range() {
        let frames = vec![repetition(Label::DROP, 5, None)];
        let a = Augmentation::default();
        let x = a.apply(&frames, 1);
        assert_eq!(x.len(), 2, "the original and its varied mirror");
        assert_eq!(x[0], frames[0]);
        assert_ne!(x[1], mirror(&frames[0]), "the mirrored copy is a variant");
        assert_eq!(x, a.apply(&frames, 1));
        assert_ne!(x[1], a.apply(&frames, 2)[1]);
        let plain = Augmentation {
            vary_mirrors: false,
            ..a
        };
        assert_eq!(plain.apply(&frames, 1)[1], mirror(&frames[0]));
        let a = Augmentation { variants: 1, ..a };
        let x = a.apply(&frames, 1);
        assert_eq!(x.len(), 4, "original, mirror, and one variant of each");
        assert_eq!(x, a.apply(&frames, 1));
        assert_ne!(x[2], a.apply(&frames, 2)[2]);
        assert_eq!(Augmentation::none().apply(&frames, 1), frames);
    }
}
