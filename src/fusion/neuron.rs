//! The complex-valued quadratic neuron that implements the model (§IV-C.2, eqs. 6–8).
//!
//! y = X*AX with A ∈ ℂⁿˣⁿ; the fused confidence is Re y. The confidences enter X as unit-modulus
//! phases of each confidence and of its multiples (see [`Encoding`]), so y is a trigonometric
//! polynomial of (γA, γV) and the neuron can fit both surfaces of the paper's Fig. 6. One neuron
//! is trained per case of eq. 4 (agree, differ).

use nalgebra::DMatrix;
use num_complex::Complex64;
use rand::seq::SliceRandom;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use super::model::{model_confidence, Case};

/// The largest real or imaginary part a loaded neuron's weight may have (trained weights stay
/// within a few units); larger ones make the neuron's output overflow to ∞ or NaN.
pub const MAX_WEIGHT: f64 = 1.0e6;

/// The largest number of harmonics an encoding may use (keeps X on the stack: n ≤ 33).
pub const MAX_HARMONICS: usize = 8;
const MAX_INPUTS: usize = 4 * MAX_HARMONICS + 1;

/// How two confidences become the input vector X ∈ ℂⁿ, n = 4K + 1:
/// X = (1, e^{±iωγA}, e^{±2iωγA}, …, e^{±iKωγA}, e^{±iωγV}, …, e^{±iKωγV}).
///
/// Every product x̄ⱼxₖ of eq. 6 is then e^{i(pγA + qγV)ω} with |p|, |q| ≤ K (and up to 2K along
/// one axis), so Re y spans every trigonometric polynomial of degree K in both confidences.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Encoding {
    /// K, the harmonics of each confidence.
    pub harmonics: usize,
    /// ω, the phase (radians) of the first harmonic at confidence 1 (default π: the unit
    /// interval is half a period; of ω ∈ {2, 2.5, π} it fits the *differ* case best).
    pub phase: f64,
}

impl Encoding {
    /// n, the length of X.
    pub fn len(&self) -> usize {
        4 * self.harmonics + 1
    }

    pub fn is_empty(&self) -> bool {
        false
    }

    /// Writes X(γA, γV) into the first n entries of `x`.
    pub fn encode(&self, speech: f64, gesture: f64, x: &mut [Complex64]) {
        x[0] = Complex64::new(1.0, 0.0);
        let k = self.harmonics;
        for (m, gamma) in [speech, gesture].into_iter().enumerate() {
            let (s, c) = (self.phase * gamma).sin_cos();
            let step = Complex64::new(c, s);
            let mut h = step;
            for i in 0..k {
                let base = 1 + m * 2 * k + 2 * i;
                x[base] = h;
                x[base + 1] = h.conj();
                h *= step;
            }
        }
    }
}

impl Encoding {
    /// Writes the real features z(γA, γV) = (1, cos kωγA, sin kωγA, …) into the first n entries
    /// of `z`; X = Cz pairs them as cos ± i sin (see [`Encoding::encode`]).
    pub fn encode_real(&self, speech: f64, gesture: f64, z: &mut [f64]) {
        z[0] = 1.0;
        let k = self.harmonics;
        for (m, gamma) in [speech, gesture].into_iter().enumerate() {
            let (s, c) = (self.phase * gamma).sin_cos();
            let (mut hc, mut hs) = (c, s);
            for i in 0..k {
                let base = 1 + m * 2 * k + 2 * i;
                z[base] = hc;
                z[base + 1] = hs;
                (hc, hs) = (hc * c - hs * s, hc * s + hs * c);
            }
        }
    }
}

/// One complex-valued quadratic neuron: the weight matrix A of y = X*AX.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct QuadraticNeuron {
    pub weights: DMatrix<Complex64>,
}

impl QuadraticNeuron {
    /// A neuron with small random weights, uniform in ±`scale` in both parts (training step 0).
    pub fn random(n: usize, scale: f64, rng: &mut ChaCha8Rng) -> Self {
        let weights = DMatrix::from_fn(n, n, |_, _| {
            Complex64::new(
                rng.random_range(-scale..=scale),
                rng.random_range(-scale..=scale),
            )
        });
        QuadraticNeuron { weights }
    }

    /// y = Σⱼ Σₖ x̄ⱼ xₖ aⱼₖ (eq. 6), evaluated as X*(AX): the columns of A are summed into AX
    /// element by element (no chain of dependent additions), then one dot product.
    pub fn output(&self, x: &[Complex64]) -> Complex64 {
        let n = self.weights.nrows();
        let a = self.weights.as_slice(); // column-major: aⱼₖ = a[k·n + j]
        let mut ax = [Complex64::new(0.0, 0.0); MAX_INPUTS];
        let ax = &mut ax[..n];
        for (column, xk) in a.chunks_exact(n).zip(&x[..n]) {
            for (v, ajk) in ax.iter_mut().zip(column) {
                *v += ajk * xk;
            }
        }
        ax.iter()
            .zip(&x[..n])
            .fold(Complex64::new(0.0, 0.0), |y, (v, xj)| y + xj.conj() * v)
    }

    /// One step of training for input X towards the desired output d (eq. 7): ε = d − y and
    /// Δaⱼₖ = α ε xⱼ x̄ₖ, the gradient step on |ε|² for y of eq. 6. The paper prints
    /// ΔA = α ε X̄ Xᵀ, whose (j, k) entry x̄ⱼ xₖ is this one transposed (exact if eq. 6 read aₖⱼ);
    /// taken literally with eq. 6 it does not learn (see the tests). Returns ε.
    pub fn learn(&mut self, x: &[Complex64], desired: Complex64, rate: f64) -> Complex64 {
        let error = desired - self.output(x);
        let n = self.weights.nrows();
        let step = error * rate;
        for (k, column) in self.weights.as_mut_slice().chunks_exact_mut(n).enumerate() {
            let sk = step * x[k].conj();
            for (ajk, xj) in column.iter_mut().zip(&x[..n]) {
                *ajk += xj * sk;
            }
        }
        error
    }
}

/// Re y of a neuron as a real quadratic form, for fast use: with the encoding's real features
/// z = (1, cos kωγA, sin kωγA, …, cos kωγV, sin kωγV), X = Cz for a fixed C, so
/// Re(X*AX) = zᵀQz with Q = Re(C*AC) (symmetrised). Same value as eq. 6, a quarter of the work.
#[derive(Clone, Debug, PartialEq)]
struct RealForm {
    q: Vec<f64>,
}

impl RealForm {
    fn new(neuron: &QuadraticNeuron) -> RealForm {
        let n = neuron.weights.nrows();
        if neuron.weights.ncols() != n {
            // Not a neuron; loading rejects it (`FusionNeuron::load`), the form stays empty.
            return RealForm { q: Vec::new() };
        }
        // C: x₀ = z₀; each pair (x₂ᵢ₊₁, x₂ᵢ₊₂) = (z₂ᵢ₊₁ + iz₂ᵢ₊₂, z₂ᵢ₊₁ − iz₂ᵢ₊₂).
        let mut c = DMatrix::<Complex64>::zeros(n, n);
        if n > 0 {
            c[(0, 0)] = Complex64::new(1.0, 0.0);
        }
        for p in (1..n.saturating_sub(1)).step_by(2) {
            c[(p, p)] = Complex64::new(1.0, 0.0);
            c[(p, p + 1)] = Complex64::new(0.0, 1.0);
            c[(p + 1, p)] = Complex64::new(1.0, 0.0);
            c[(p + 1, p + 1)] = Complex64::new(0.0, -1.0);
        }
        let m = c.adjoint() * &neuron.weights * &c;
        let q = DMatrix::from_fn(n, n, |j, k| 0.5 * (m[(j, k)].re + m[(k, j)].re));
        RealForm {
            q: q.as_slice().to_vec(),
        }
    }

    /// zᵀQz, as z·(Qz) with Qz summed column by column.
    fn eval(&self, z: &[f64]) -> f64 {
        let n = z.len();
        let mut qz = [0.0; MAX_INPUTS];
        let qz = &mut qz[..n];
        for (column, zk) in self.q.chunks_exact(n).zip(z) {
            for (v, qjk) in qz.iter_mut().zip(column) {
                *v += qjk * zk;
            }
        }
        qz.iter().zip(z).map(|(v, zj)| v * zj).sum()
    }
}

/// Ψ (eq. 8): the nearest corner of the grid with lines 1/δ apart on the complex plane,
/// Ψ(Y) = round(δ Re Y)/δ + i round(δ Im Y)/δ.
pub fn snap(y: Complex64, delta: f64) -> Complex64 {
    Complex64::new(
        (delta * y.re).round() / delta,
        (delta * y.im).round() / delta,
    )
}

/// How the neuron is trained: the paper's grids, the snapping grid and the LMS schedule.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Training {
    pub encoding: Encoding,
    /// δ of eq. 8 (grid lines 1/δ apart).
    pub delta: f64,
    /// α of eq. 7 at the first epoch.
    pub learning_rate: f64,
    /// α falls linearly to `learning_rate · final_rate_fraction` at the last epoch.
    pub final_rate_fraction: f64,
    pub epochs: usize,
    /// Points per side of the training grid of (γA, γV) (the paper: 20).
    pub grid: usize,
    /// Seed of the initial weights and of the presentation order.
    pub seed: u64,
    /// Initial weights are uniform in ±`init_scale`.
    pub init_scale: f64,
}

/// α·n², the default learning rate of eq. 7 times n² (so it holds for any number of harmonics).
pub const DEFAULT_RATE_TIMES_N2: f64 = 0.5;

impl Default for Training {
    fn default() -> Self {
        let encoding = Encoding {
            harmonics: 5,
            phase: std::f64::consts::PI,
        };
        let n = encoding.len() as f64;
        Training {
            encoding,
            delta: 100.0,
            learning_rate: DEFAULT_RATE_TIMES_N2 / (n * n),
            final_rate_fraction: 0.01,
            epochs: 3000,
            grid: 20,
            seed: 2016,
            init_scale: 0.01,
        }
    }
}

/// The confidences of a square grid over [0, 1]², `points` per side, corners included.
pub fn grid(points: usize) -> impl Iterator<Item = (f64, f64)> + Clone {
    let step = 1.0 / (points.max(2) - 1) as f64;
    (0..points).flat_map(move |i| (0..points).map(move |j| (i as f64 * step, j as f64 * step)))
}

/// Mean and maximum absolute error of the neuron against the model over a grid, per case.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Errors {
    pub mean: f64,
    pub max: f64,
}

/// The format version of a saved [`FusionNeuron`]; loading any other version is an error.
pub const FORMAT_VERSION: u32 = 1;

/// The two trained neurons (agree, differ) and how they were made. Saved and loaded with serde
/// (see `FusionNeuron::save`); the fast real forms are rebuilt on load.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(from = "StoredFusionNeuron", into = "StoredFusionNeuron")]
pub struct FusionNeuron {
    format_version: u32,
    training: Training,
    agree: QuadraticNeuron,
    differ: QuadraticNeuron,
    real: [RealForm; 2],
}

/// The saved form of a [`FusionNeuron`].
#[derive(Clone, Serialize, Deserialize)]
struct StoredFusionNeuron {
    format_version: u32,
    training: Training,
    agree: QuadraticNeuron,
    differ: QuadraticNeuron,
}

impl From<StoredFusionNeuron> for FusionNeuron {
    fn from(s: StoredFusionNeuron) -> Self {
        let mut n = FusionNeuron::new(s.training, s.agree, s.differ);
        n.format_version = s.format_version;
        n
    }
}

impl From<FusionNeuron> for StoredFusionNeuron {
    fn from(n: FusionNeuron) -> Self {
        StoredFusionNeuron {
            format_version: n.format_version,
            training: n.training,
            agree: n.agree,
            differ: n.differ,
        }
    }
}

impl FusionNeuron {
    /// Trains one neuron per case on the training grid towards the model's γI snapped by Ψ
    /// (steps 0–3 of the paper's algorithm, repeated for `epochs`). Deterministic in the seed.
    pub fn train(training: &Training) -> FusionNeuron {
        let enc = training.encoding;
        assert!(
            (1..=MAX_HARMONICS).contains(&enc.harmonics),
            "an encoding has 1 to {MAX_HARMONICS} harmonics"
        );
        let mut rng = ChaCha8Rng::seed_from_u64(training.seed);
        let n = enc.len();
        let [agree, differ] = Case::ALL.map(|case| {
            let mut neuron = QuadraticNeuron::random(n, training.init_scale, &mut rng);
            let samples: Vec<([Complex64; MAX_INPUTS], Complex64)> = grid(training.grid)
                .map(|(a, v)| {
                    let mut x = [Complex64::new(0.0, 0.0); MAX_INPUTS];
                    enc.encode(a, v, &mut x);
                    let d = snap(
                        Complex64::new(model_confidence(case, a, v), 0.0),
                        training.delta,
                    );
                    (x, d)
                })
                .collect();
            let mut order: Vec<usize> = (0..samples.len()).collect();
            let last = training.epochs.saturating_sub(1).max(1) as f64;
            for epoch in 0..training.epochs {
                let t = epoch as f64 / last;
                let rate =
                    training.learning_rate * (1.0 - t * (1.0 - training.final_rate_fraction));
                order.shuffle(&mut rng);
                for &i in &order {
                    let (x, d) = &samples[i];
                    neuron.learn(x, *d, rate);
                }
            }
            neuron
        });
        FusionNeuron::new(*training, agree, differ)
    }

    /// Two trained neurons with the training that made them (the current format version).
    fn new(training: Training, agree: QuadraticNeuron, differ: QuadraticNeuron) -> Self {
        let real = [RealForm::new(&agree), RealForm::new(&differ)];
        FusionNeuron {
            format_version: FORMAT_VERSION,
            training,
            agree,
            differ,
            real,
        }
    }

    pub fn format_version(&self) -> u32 {
        self.format_version
    }

    pub fn training(&self) -> &Training {
        &self.training
    }

    /// The neuron of a case of eq. 4.
    pub fn neuron(&self, case: Case) -> &QuadraticNeuron {
        match case {
            Case::Agree => &self.agree,
            Case::Differ => &self.differ,
        }
    }

    /// The raw complex output y = X*AX (eq. 6) of the neuron of `case` at (γA, γV).
    pub fn output(&self, case: Case, speech: f64, gesture: f64) -> Complex64 {
        let mut x = [Complex64::new(0.0, 0.0); MAX_INPUTS];
        self.training.encoding.encode(speech, gesture, &mut x);
        self.neuron(case).output(&x)
    }

    /// The fused confidence: Re y, clamped into [0, 1] (computed by the real form of Re y).
    pub fn confidence(&self, case: Case, speech: f64, gesture: f64) -> f64 {
        let enc = self.training.encoding;
        let mut z = [0.0; MAX_INPUTS];
        enc.encode_real(speech, gesture, &mut z);
        let form = match case {
            Case::Agree => &self.real[0],
            Case::Differ => &self.real[1],
        };
        form.eval(&z[..enc.len()]).clamp(0.0, 1.0)
    }

    /// The paper's average quantisation error e_q(n) = x_q(n) − x(n) (§V, 0.05984 in the
    /// paper): x(n) the neuron's output at a point n of the `valid`² validation grid, x_q(n) its
    /// output at the nearest point of the `train`² training grid, averaged in absolute value.
    pub fn quantisation_error(&self, case: Case, train: usize, valid: usize) -> f64 {
        let step = 1.0 / (train.max(2) - 1) as f64;
        let nearest = |x: f64| (x / step).round() * step;
        let (mut sum, mut count) = (0.0, 0usize);
        for (a, v) in grid(valid) {
            let x = self.confidence(case, a, v);
            let xq = self.confidence(case, nearest(a), nearest(v));
            sum += (xq - x).abs();
            count += 1;
        }
        sum / count as f64
    }

    /// Errors of [`FusionNeuron::confidence`] against the model on a grid of `points`² pairs.
    pub fn errors(&self, case: Case, points: usize) -> Errors {
        let (mut sum, mut max, mut count) = (0.0, 0.0f64, 0usize);
        for (a, v) in grid(points) {
            let e = (self.confidence(case, a, v) - model_confidence(case, a, v)).abs();
            sum += e;
            max = max.max(e);
            count += 1;
        }
        Errors {
            mean: sum / count as f64,
            max,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn small() -> Training {
        let encoding = Encoding {
            harmonics: 2,
            phase: 2.0,
        };
        let n = encoding.len() as f64;
        Training {
            encoding,
            learning_rate: 0.5 / (n * n),
            epochs: 40,
            ..Training::default()
        }
    }

    #[test]
    fn quantisation_error_is_zero_on_the_training_grid_and_small_off_it() {
        let n = FusionNeuron::bundled();
        for case in Case::ALL {
            // Validation points that are training points quantise to themselves.
            assert!(n.quantisation_error(case, 20, 20) < 1e-12);
            let e = n.quantisation_error(case, 20, 100);
            assert!(e > 0.001 && e < 0.1, "{e}");
        }
    }

    #[test]
    fn snap_goes_to_the_nearest_grid_corner() {
        let y = snap(Complex64::new(0.234, -0.071), 10.0);
        assert!((y.re - 0.2).abs() < 1e-12 && (y.im + 0.1).abs() < 1e-12);
        let y = snap(Complex64::new(0.234, 0.004), 100.0);
        assert!((y.re - 0.23).abs() < 1e-12 && y.im == 0.0);
    }

    #[test]
    fn encoding_is_unit_phases_of_each_confidence_and_its_multiples() {
        let enc = Encoding {
            harmonics: 3,
            phase: 2.0,
        };
        let mut x = [Complex64::new(0.0, 0.0); MAX_INPUTS];
        enc.encode(0.3, 0.7, &mut x);
        assert_eq!(x[0], Complex64::new(1.0, 0.0));
        for (m, g) in [(0, 0.3), (1, 0.7)] {
            for i in 0..3 {
                let h = x[1 + m * 6 + 2 * i];
                let expect = Complex64::from_polar(1.0, 2.0 * g * (i + 1) as f64);
                assert!((h - expect).norm() < 1e-12);
                assert!((x[2 + m * 6 + 2 * i] - expect.conj()).norm() < 1e-12);
            }
        }
    }

    #[test]
    fn output_is_the_quadratic_form_of_eq_6() {
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let q = QuadraticNeuron::random(5, 1.0, &mut rng);
        let x: Vec<Complex64> = (0..5)
            .map(|i| Complex64::from_polar(1.0, i as f64))
            .collect();
        let direct: Complex64 = (0..5)
            .flat_map(|j| (0..5).map(move |k| (j, k)))
            .map(|(j, k)| x[j].conj() * x[k] * q.weights[(j, k)])
            .sum();
        assert!((q.output(&x) - direct).norm() < 1e-12);
    }

    #[test]
    fn the_real_form_gives_the_real_part_of_eq_6() {
        let t = small();
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let n = t.encoding.len();
        let a = QuadraticNeuron::random(n, 1.0, &mut rng);
        let d = QuadraticNeuron::random(n, 1.0, &mut rng);
        let f = FusionNeuron::new(t, a, d);
        for (ga, gv) in grid(7) {
            for case in Case::ALL {
                let y = f.output(case, ga, gv);
                let mut z = [0.0; MAX_INPUTS];
                t.encoding.encode_real(ga, gv, &mut z);
                let form = &f.real[case as usize];
                assert!(
                    (form.eval(&z[..n]) - y.re).abs() < 1e-9,
                    "{case:?} {ga} {gv}"
                );
                assert!((f.confidence(case, ga, gv) - y.re.clamp(0.0, 1.0)).abs() < 1e-9);
            }
        }
    }

    #[test]
    fn a_learning_step_moves_the_output_towards_the_target() {
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let enc = Encoding {
            harmonics: 2,
            phase: 2.0,
        };
        let mut q = QuadraticNeuron::random(enc.len(), 0.1, &mut rng);
        let mut x = [Complex64::new(0.0, 0.0); MAX_INPUTS];
        enc.encode(0.4, 0.9, &mut x);
        let d = Complex64::new(0.8, 0.0);
        let before = (d - q.output(&x)).norm();
        q.learn(&x, d, 0.002);
        let after = (d - q.output(&x)).norm();
        assert!(after < before, "{after} !< {before}");
    }

    /// Eq. 7 exactly as printed, Δaⱼₖ = α ε x̄ⱼ xₖ, for the comparison below.
    fn learn_as_printed(q: &mut QuadraticNeuron, x: &[Complex64], d: Complex64, rate: f64) {
        let step = (d - q.output(x)) * rate;
        let n = q.weights.nrows();
        for j in 0..n {
            for k in 0..n {
                q.weights[(j, k)] += step * x[j].conj() * x[k];
            }
        }
    }

    #[test]
    fn eq_7_as_printed_does_not_fit_the_model_and_the_gradient_does() {
        let t = small();
        let n = t.encoding.len();
        let samples: Vec<_> = grid(t.grid)
            .map(|(a, v)| {
                let mut x = [Complex64::new(0.0, 0.0); MAX_INPUTS];
                t.encoding.encode(a, v, &mut x);
                (x, Complex64::new(model_confidence(Case::Agree, a, v), 0.0))
            })
            .collect();
        let mut printed = QuadraticNeuron {
            weights: DMatrix::zeros(n, n),
        };
        let mut gradient = printed.clone();
        for _ in 0..40 {
            for (x, d) in &samples {
                learn_as_printed(&mut printed, x, *d, t.learning_rate);
                gradient.learn(x, *d, t.learning_rate);
            }
        }
        let mse = |q: &QuadraticNeuron| {
            samples
                .iter()
                .map(|(x, d)| (d - q.output(x)).norm_sqr())
                .sum::<f64>()
                / samples.len() as f64
        };
        assert!(mse(&gradient) < 1e-3, "{}", mse(&gradient));
        assert!(mse(&printed) > 10.0 * mse(&gradient), "{}", mse(&printed));
    }

    #[test]
    fn training_is_deterministic_and_learns_the_model() {
        let t = small();
        let a = FusionNeuron::train(&t);
        let b = FusionNeuron::train(&t);
        assert_eq!(a, b);
        let other = FusionNeuron::train(&Training { seed: 3, ..t });
        assert_ne!(a.agree.weights, other.agree.weights);
        let untrained = FusionNeuron::train(&Training { epochs: 0, ..t });
        for case in Case::ALL {
            let (e, e0) = (a.errors(case, 20), untrained.errors(case, 20));
            assert!(
                e.mean < 0.05 && e.mean < e0.mean / 5.0,
                "{case:?}: {e:?} vs {e0:?}"
            );
        }
    }

    #[test]
    fn a_coarse_snapping_grid_limits_the_accuracy() {
        // With lines 1/2 apart the targets are only 0, 0.5, 1: the fit follows the steps.
        let t = small();
        let fine = FusionNeuron::train(&t);
        let coarse = FusionNeuron::train(&Training { delta: 2.0, ..t });
        let (f, c) = (fine.errors(Case::Agree, 20), coarse.errors(Case::Agree, 20));
        assert!(c.mean > 2.0 * f.mean, "coarse {c:?} vs fine {f:?}");
    }
}
