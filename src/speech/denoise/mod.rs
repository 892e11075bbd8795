//! A speech-enhancement front end before the decoder: short-time spectral suppression of
//! stationary background noise, chunk by chunk.
//!
//! Per frame of 32 ms (hop 16 ms, square-root Hann windows, overlap-add): a noise power
//! estimate per frequency bin, started from the first frames (recordings and the microphone's
//! pre-roll begin before speech) and then tracked with the speech presence probability of
//! Gerkmann & Hendriks (2012, "Unbiased MMSE-based noise power estimation with low complexity
//! and low tracking delay"); the a-priori SNR by Ephraim & Malah's decision-directed rule
//! (1984, eq. 51); the gain of Ephraim & Malah's log-spectral amplitude estimator (1985,
//! eq. 20) or Wiener's, floored so that the residual noise stays smooth (no "musical" tones).
//!
//! The same samples give the same output however they are cut into chunks ([`Enhancer::push`]
//! then [`Enhancer::finish`] equals [`enhance`]), the output is as long as the input and aligned
//! with it, and the FFT is rustfft's scalar one, so no CPU feature changes a result.

use std::str::FromStr;
use std::sync::Arc;

use apprentice_dsp::{scalar_fft, Complex32, Fft, FftDirection};

use super::audio::Audio;
use super::recognizer::{Decoded, Hypothesis, Recognizer, Utterance};
use super::SpeechError;

/// Frame length in samples (32 ms at 16 kHz).
pub const FRAME: usize = 512;
/// Hop in samples (16 ms): half a frame, where square-root Hann windows add up to one.
pub const HOP: usize = FRAME / 2;
const BINS: usize = FRAME / 2 + 1;

/// The suppression rule applied to each bin.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum GainRule {
    /// G = ξ / (1 + ξ).
    Wiener,
    /// Ephraim & Malah's log-spectral amplitude estimator (1985, eq. 20).
    LogMmse,
}

impl FromStr for GainRule {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "wiener" => Ok(GainRule::Wiener),
            "logmmse" => Ok(GainRule::LogMmse),
            _ => Err(format!("unknown gain rule {s:?} (wiener or logmmse)")),
        }
    }
}

/// The enhancer's settings (chosen on the tuning set only, docs/speech.md).
#[derive(Clone, Debug, PartialEq)]
pub struct DenoiseParams {
    /// Off: the decoder hears the audio as it came.
    pub enabled: bool,
    pub rule: GainRule,
    /// Frames averaged for the first noise estimate (each frame until then uses the mean of
    /// the frames so far).
    pub init_frames: usize,
    /// Decision-directed smoothing of the a-priori SNR (Ephraim & Malah's α).
    pub dd_alpha: f32,
    /// Lowest a-priori SNR, in dB.
    pub xi_min_db: f32,
    /// Lowest gain (of the amplitude), in dB: the residual noise floor. A deep floor (−20 dB
    /// and below) removes more noise but also the quiet parts of speech the decoder needs.
    pub gain_floor_db: f32,
    /// The a-priori SNR assumed when speech is present, in dB (Gerkmann & Hendriks' ξ_H1).
    pub spp_xi_db: f32,
    /// Smoothing of the noise power update (their α_pow).
    pub noise_alpha: f32,
    /// Gerkmann & Hendriks' guard against a stalled noise estimate (presence probability
    /// capped at 0.99 where it has stayed high): it lets the estimate creep into long
    /// stretches of speech.
    pub stagnation_guard: bool,
}

impl Default for DenoiseParams {
    fn default() -> Self {
        DenoiseParams {
            enabled: true,
            rule: GainRule::LogMmse,
            init_frames: 8,
            dd_alpha: 0.95,
            xi_min_db: -25.0,
            gain_floor_db: -12.0,
            spp_xi_db: 15.0,
            noise_alpha: 0.8,
            stagnation_guard: false,
        }
    }
}

impl DenoiseParams {
    /// Settings from the text of `APPRENTICE_DENOISE`: `off`, `on`, or `key=value` pairs
    /// separated by commas (`rule=wiener,floor=-15`) over the defaults.
    pub fn parse(text: &str) -> Result<DenoiseParams, String> {
        let mut p = DenoiseParams::default();
        for item in text.split(',').map(str::trim).filter(|s| !s.is_empty()) {
            match item {
                "off" | "no" | "0" => p.enabled = false,
                "on" | "yes" | "1" => p.enabled = true,
                _ => {
                    let (key, value) = item
                        .split_once('=')
                        .ok_or_else(|| format!("{item:?} is not off, on or key=value"))?;
                    let num = |v: &str| {
                        v.parse::<f32>()
                            .ok()
                            .filter(|x| x.is_finite())
                            .ok_or_else(|| format!("{key}={v}: not a number"))
                    };
                    match key {
                        "rule" => p.rule = value.parse()?,
                        "init" => {
                            p.init_frames = value
                                .parse()
                                .map_err(|_| format!("init={value}: not a count"))?
                        }
                        "dd" => p.dd_alpha = num(value)?,
                        "ximin" => p.xi_min_db = num(value)?,
                        "floor" => p.gain_floor_db = num(value)?,
                        "spp" => p.spp_xi_db = num(value)?,
                        "noise" => p.noise_alpha = num(value)?,
                        "guard" => p.stagnation_guard = num(value)? != 0.0,
                        _ => return Err(format!("unknown setting {key:?}")),
                    }
                }
            }
        }
        p.validate()?;
        Ok(p)
    }

    fn validate(&self) -> Result<(), String> {
        let unit = |name: &str, x: f32| match (0.0..1.0).contains(&x) {
            true => Ok(()),
            false => Err(format!("{name}={x}: must be in [0, 1)")),
        };
        unit("dd", self.dd_alpha)?;
        unit("noise", self.noise_alpha)?;
        match self.init_frames {
            1..=1000 => Ok(()),
            n => Err(format!("init={n}: must be 1 to 1000 frames")),
        }
    }
}

/// A power ratio from dB.
fn from_db(db: f32) -> f32 {
    10f32.powf(db / 10.0)
}

/// The exponential integral E1(x) for x > 0 (series below 1, continued fraction above).
fn expint_e1(x: f64) -> f64 {
    const EULER: f64 = 0.577_215_664_901_532_9;
    if x <= 0.0 {
        return f64::INFINITY;
    }
    if x < 1.0 {
        let (mut sum, mut term) = (0.0, 1.0);
        for k in 1..60 {
            term *= -x / k as f64;
            let add = term / k as f64;
            sum += add;
            if add.abs() < 1e-16 * sum.abs().max(1e-300) {
                break;
            }
        }
        return -EULER - x.ln() - sum;
    }
    // Modified Lentz on the continued fraction E1(x) = e^-x / (x + 1 / (1 + 1 / (x + 2 / …))).
    let tiny = 1e-300;
    let mut b = x + 1.0;
    let mut c = 1.0 / tiny;
    let mut d = 1.0 / b;
    let mut h = d;
    for i in 1..200 {
        let a = -((i * i) as f64);
        b += 2.0;
        d = 1.0 / (a * d + b);
        c = b + a / c;
        let delta = c * d;
        h *= delta;
        if (delta - 1.0).abs() < 1e-15 {
            break;
        }
    }
    h * (-x).exp()
}

/// The log-spectral amplitude gain G = ξ/(1+ξ) · exp(½ E1(v)), v = ξγ/(1+ξ) (Ephraim & Malah
/// 1985, eq. 20), from the Wiener gain ξ/(1+ξ), before the floor `g_min` is applied.
fn lsa_gain_exact(wiener: f32, gamma: f32) -> f32 {
    let v = (wiener * gamma).max(1e-10) as f64;
    (wiener as f64 * (0.5 * expint_e1(v)).exp()).min(1.0) as f32
}

/// [`lsa_gain_exact`] where it can exceed the floor, and the floor where it cannot: most bins
/// of noise alone are floored, and E1 is the costly part. The same result once floored.
fn lsa_gain(wiener: f32, gamma: f32, g_min: f32) -> f32 {
    let v = (wiener * gamma).max(1e-10) as f64;
    if v >= 40.0 {
        // E1(v) < 1e-19: the factor is exactly 1 in f64.
        return wiener;
    }
    // E1(v) < e^-v ln(1 + 1/v) (Abramowitz & Stegun 5.1.20).
    let bound = wiener as f64 * (0.5 * (-v).exp() * (1.0 + 1.0 / v).ln()).exp();
    match bound < 0.999 * g_min as f64 {
        true => g_min,
        false => lsa_gain_exact(wiener, gamma),
    }
}

/// The streaming enhancer: feed 16 kHz samples as they come, take the enhanced ones out.
pub struct Enhancer {
    params: DenoiseParams,
    forward: Arc<dyn Fft<f32>>,
    inverse: Arc<dyn Fft<f32>>,
    window: Vec<f32>,
    /// Samples not yet consumed by a frame (starts with a hop of zeros, see `skip`).
    pending: Vec<f32>,
    /// The overlap-add sum of the frames so far, from the next sample to emit.
    acc: Vec<f32>,
    /// Noise power per bin, and the sum of the first frames' powers while it is being started.
    noise: Vec<f32>,
    /// The previous frame's |Ĝ·Y|² / λ (the decision-directed rule's memory).
    prev_clean_snr: Vec<f32>,
    /// Smoothed speech presence probability per bin (to avoid the noise estimate stalling).
    spp_smooth: Vec<f32>,
    /// ξ_H1 and ξ_min as ratios, and the gain floor as an amplitude.
    limits: (f32, f32, f32),
    frames: usize,
    /// Output samples still to drop: the leading hop of zeros.
    skip: usize,
    pushed: usize,
    emitted: usize,
    buf: Vec<Complex32>,
    scratch: Vec<Complex32>,
}

impl Enhancer {
    pub fn new(params: DenoiseParams) -> Enhancer {
        let forward = scalar_fft(FRAME, FftDirection::Forward);
        let inverse = scalar_fft(FRAME, FftDirection::Inverse);
        let scratch_len = forward
            .get_inplace_scratch_len()
            .max(inverse.get_inplace_scratch_len());
        // Periodic square-root Hann: sin² + cos² = 1 over two frames at half overlap.
        let window = (0..FRAME)
            .map(|n| (std::f32::consts::PI * n as f32 / FRAME as f32).sin())
            .collect();
        let limits = (
            from_db(params.spp_xi_db),
            from_db(params.xi_min_db),
            10f32.powf(params.gain_floor_db / 20.0),
        );
        Enhancer {
            limits,
            params,
            forward,
            inverse,
            window,
            pending: vec![0.0; HOP],
            acc: vec![0.0; FRAME],
            noise: vec![0.0; BINS],
            prev_clean_snr: vec![0.0; BINS],
            spp_smooth: vec![0.0; BINS],
            frames: 0,
            skip: HOP,
            pushed: 0,
            emitted: 0,
            buf: vec![Complex32::new(0.0, 0.0); FRAME],
            scratch: vec![Complex32::new(0.0, 0.0); scratch_len],
        }
    }

    /// Feeds samples; appends the enhanced samples that are complete to `out` (the output
    /// lags the input by less than a frame).
    pub fn push(&mut self, samples: &[i16], out: &mut Vec<i16>) {
        self.pushed += samples.len();
        self.pending
            .extend(samples.iter().map(|&s| s as f32 / 32768.0));
        self.run(out);
    }

    /// Ends the stream: the rest of the enhanced samples, so that the output is exactly as
    /// long as the input.
    pub fn finish(&mut self, out: &mut Vec<i16>) {
        while self.emitted < self.pushed {
            self.pending.resize(self.pending.len().max(FRAME), 0.0);
            self.run(out);
        }
        out.truncate(out.len() - (self.emitted - self.pushed));
        self.emitted = self.pushed;
    }

    fn run(&mut self, out: &mut Vec<i16>) {
        // Frames are read in place and the consumed samples dropped once: a whole file is not
        // moved again for every frame.
        let mut at = 0;
        while self.pending.len() - at >= FRAME {
            self.frame(at);
            at += HOP;
            let done = self.acc.drain(..HOP);
            let drop = self.skip.min(HOP);
            self.skip -= drop;
            for x in done.skip(drop) {
                out.push((x * 32768.0).round().clamp(-32768.0, 32767.0) as i16);
                self.emitted += 1;
            }
            self.acc.resize(FRAME, 0.0);
        }
        self.pending.drain(..at);
    }

    /// One frame: analysis, noise estimate, gain, synthesis into `acc`.
    fn frame(&mut self, at: usize) {
        for (b, (&x, &w)) in self
            .buf
            .iter_mut()
            .zip(self.pending[at..at + FRAME].iter().zip(&self.window))
        {
            *b = Complex32::new(x * w, 0.0);
        }
        self.forward
            .process_with_scratch(&mut self.buf, &mut self.scratch);
        let p = &self.params;
        let (xi_h1, xi_min, g_min) = self.limits;
        let starting = self.frames < p.init_frames;
        let n = self.frames as f32;
        for k in 0..BINS {
            let power = self.buf[k].norm_sqr();
            if starting {
                // The mean of the frames so far: causal, so streaming gives the same output.
                self.noise[k] = (self.noise[k] * n + power) / (n + 1.0);
            } else {
                // Speech presence probability with equal priors (Gerkmann & Hendriks, eq. 8),
                // optionally kept below 0.99 when it has been high for long (their stagnation
                // guard).
                let lambda = self.noise[k].max(1e-20);
                let mut spp =
                    1.0 / (1.0 + (1.0 + xi_h1) * (-(power / lambda) * xi_h1 / (1.0 + xi_h1)).exp());
                self.spp_smooth[k] = 0.9 * self.spp_smooth[k] + 0.1 * spp;
                if p.stagnation_guard && self.spp_smooth[k] > 0.99 {
                    spp = spp.min(0.99);
                }
                let expected = (1.0 - spp) * power + spp * lambda;
                self.noise[k] = p.noise_alpha * lambda + (1.0 - p.noise_alpha) * expected;
            }
            let lambda = self.noise[k].max(1e-20);
            let gamma = power / lambda;
            // Decision-directed a-priori SNR (Ephraim & Malah 1984, eq. 51).
            let xi = (p.dd_alpha * self.prev_clean_snr[k]
                + (1.0 - p.dd_alpha) * (gamma - 1.0).max(0.0))
            .max(xi_min);
            let wiener = xi / (1.0 + xi);
            let gain = match p.rule {
                GainRule::Wiener => wiener,
                GainRule::LogMmse => lsa_gain(wiener, gamma, g_min),
            }
            .max(g_min);
            self.prev_clean_snr[k] = gain * gain * gamma;
            self.buf[k] *= gain;
            if k > 0 && k < FRAME / 2 {
                self.buf[FRAME - k] = self.buf[k].conj();
            }
        }
        self.frames += 1;
        self.inverse
            .process_with_scratch(&mut self.buf, &mut self.scratch);
        let scale = 1.0 / FRAME as f32;
        for (a, (b, &w)) in self.acc.iter_mut().zip(self.buf.iter().zip(&self.window)) {
            *a += b.re * scale * w;
        }
    }
}

/// The enhanced version of a whole utterance (as long as it).
pub fn enhance(samples: &[i16], params: &DenoiseParams) -> Vec<i16> {
    let mut e = Enhancer::new(params.clone());
    let mut out = Vec::with_capacity(samples.len());
    e.push(samples, &mut out);
    e.finish(&mut out);
    out
}

/// A recogniser that hears the enhanced audio (files whole, the microphone chunk by chunk).
pub struct Denoised {
    inner: Box<dyn Recognizer>,
    params: DenoiseParams,
}

impl Denoised {
    /// `inner` behind the enhancer, or `inner` alone when the enhancer is off.
    pub fn wrap(inner: Box<dyn Recognizer>, params: &DenoiseParams) -> Box<dyn Recognizer> {
        match params.enabled {
            true => Box::new(Denoised {
                inner,
                params: params.clone(),
            }),
            false => inner,
        }
    }
}

impl Recognizer for Denoised {
    fn name(&self) -> &'static str {
        self.inner.name()
    }

    fn recognize(&mut self, audio: &Audio) -> Result<Vec<Hypothesis>, SpeechError> {
        let samples = enhance(&audio.samples, &self.params);
        self.inner.recognize(&Audio { samples })
    }

    fn decode(&mut self, audio: &Audio) -> Result<Decoded, SpeechError> {
        let samples = enhance(&audio.samples, &self.params);
        self.inner.decode(&Audio { samples })
    }

    fn start_utterance(&mut self) -> Result<Option<Box<dyn Utterance>>, SpeechError> {
        Ok(self.inner.start_utterance()?.map(|inner| {
            Box::new(DenoisedUtterance {
                inner,
                front: Enhancer::new(self.params.clone()),
                out: Vec::new(),
            }) as Box<dyn Utterance>
        }))
    }
}

/// An utterance decoded while spoken, fed through the enhancer.
struct DenoisedUtterance {
    inner: Box<dyn Utterance>,
    front: Enhancer,
    out: Vec<i16>,
}

impl Utterance for DenoisedUtterance {
    fn feed(&mut self, samples: &[i16]) -> Result<(), SpeechError> {
        self.out.clear();
        self.front.push(samples, &mut self.out);
        match self.out.is_empty() {
            true => Ok(()),
            false => self.inner.feed(&self.out),
        }
    }

    fn partial(&mut self) -> Option<String> {
        self.inner.partial()
    }

    fn finish(mut self: Box<Self>) -> Result<Decoded, SpeechError> {
        self.out.clear();
        self.front.finish(&mut self.out);
        if !self.out.is_empty() {
            self.inner.feed(&self.out)?;
        }
        self.inner.finish()
    }
}

#[cfg(test)]
mod tests;
