//! Trimming of leading and trailing non-speech before the decoder, chunk by chunk, from the
//! speech enhancer's view of each frame (`denoise.rs`).
//!
//! The enhanced audio comes in blocks of one hop (16 ms), each with a value of its frame: the
//! a-posteriori SNR over 300–3400 Hz against the noise estimate the enhancer tracks with its
//! speech presence probability, so stationary noise of any level sits near 0 dB and speech
//! above it. A block is speech at or above a threshold; speech
//! *counts* once a run of `run` speech blocks is reached, so a click or a burst of noise does
//! not. The output is the audio from `pad` before the first run that counts to `pad` after the
//! last one; what lies between runs is kept whole. An utterance with no run at all comes out
//! whole (nothing to trim to). Trailing non-speech is held back until more speech comes or
//! the stream ends, so the result is the same however the audio is cut into chunks.

/// The trimmer's settings, in blocks of one hop.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TrimParams {
    /// A block whose value is at least this is speech.
    pub threshold: f32,
    /// Speech blocks in a row that count.
    pub run: usize,
    /// Blocks kept before the first and after the last run that counts.
    pub pad: usize,
}

/// The streaming trimmer: [`Trimmer::push`] enhanced samples and their blocks' values,
/// [`Trimmer::finish`] at the end.
pub struct Trimmer {
    params: TrimParams,
    hop: usize,
    /// Samples of the current block, not yet a whole hop.
    block: Vec<i16>,
    /// Values of the blocks still to come (one per hop of samples).
    values: std::collections::VecDeque<f32>,
    /// Whether a run of speech has counted yet.
    started: bool,
    /// Speech blocks in a row so far.
    run: usize,
    /// Before the first run: every block (emitted whole if none ever counts). After it: the
    /// blocks since the last run that counted.
    held: Vec<Vec<i16>>,
}

impl Trimmer {
    pub fn new(params: TrimParams, hop: usize) -> Trimmer {
        Trimmer {
            params,
            hop,
            block: Vec::with_capacity(hop),
            values: Default::default(),
            started: false,
            run: 0,
            held: Vec::new(),
        }
    }

    /// Takes enhanced samples and the values of the blocks emitted with them; appends to
    /// `out` what is sure to be kept.
    pub fn push(&mut self, samples: &[i16], values: &[f32], out: &mut Vec<i16>) {
        self.values.extend(values);
        for &s in samples {
            self.block.push(s);
            if self.block.len() == self.hop {
                self.close_block(out);
            }
        }
    }

    /// Ends the stream: the last partial block, then the padding after the last speech (or,
    /// when no speech ever counted, everything).
    pub fn finish(&mut self, out: &mut Vec<i16>) {
        if !self.block.is_empty() {
            self.close_block(out);
        }
        let keep = match self.started {
            true => self.params.pad,
            false => self.held.len(),
        };
        for b in self.held.drain(..).take(keep) {
            out.extend_from_slice(&b);
        }
    }

    fn close_block(&mut self, out: &mut Vec<i16>) {
        let block = std::mem::replace(&mut self.block, Vec::with_capacity(self.hop));
        let speech = self
            .values
            .pop_front()
            .is_some_and(|p| p >= self.params.threshold);
        self.run = if speech { self.run + 1 } else { 0 };
        self.held.push(block);
        if self.run >= self.params.run.max(1) {
            // Speech counts: keep what was held (before the first run, only its padding).
            let from = match self.started {
                true => 0,
                false => self.held.len().saturating_sub(self.run + self.params.pad),
            };
            self.started = true;
            for b in self.held.drain(..).skip(from) {
                out.extend_from_slice(&b);
            }
        }
    }
}

/// Trims a whole utterance (what the streaming trimmer gives for it, in one push).
pub fn trim(samples: &[i16], values: &[f32], params: TrimParams, hop: usize) -> Vec<i16> {
    let mut t = Trimmer::new(params, hop);
    let mut out = Vec::with_capacity(samples.len());
    t.push(samples, values, &mut out);
    t.finish(&mut out);
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    const P: TrimParams = TrimParams {
        threshold: 0.5,
        run: 3,
        pad: 2,
    };

    /// Blocks of 4 samples numbered by block, one per value.
    fn blocks(values: &[f32]) -> Vec<i16> {
        (0..values.len())
            .flat_map(|b| std::iter::repeat_n(b as i16, 4))
            .collect()
    }

    fn kept(out: &[i16]) -> Vec<i16> {
        let mut b: Vec<i16> = out.to_vec();
        b.dedup();
        b
    }

    #[test]
    fn non_speech_is_cut_to_the_padding_and_short_bursts_do_not_count() {
        // 0–3 noise, 4 a click, 5–6 noise, 7–10 speech, 11 a pause, 12–14 speech, 15–19 noise.
        let p = [
            0.1, 0.1, 0.1, 0.1, 0.9, 0.1, 0.2, 0.8, 0.9, 0.9, 0.7, 0.1, 0.6, 0.9, 0.9, 0.1, 0.2,
            0.1, 0.9, 0.1,
        ];
        let out = trim(&blocks(&p), &p, P, 4);
        assert_eq!(kept(&out), (5..=16).collect::<Vec<_>>());
        assert_eq!(out.len(), 12 * 4);
    }

    #[test]
    fn without_speech_the_utterance_comes_out_whole() {
        let p = [0.1, 0.9, 0.9, 0.1, 0.2];
        let x = blocks(&p);
        assert_eq!(trim(&x, &p, P, 4), x);
        assert!(trim(&[], &[], P, 4).is_empty());
    }

    #[test]
    fn chunk_by_chunk_equals_the_whole_utterance() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        for _ in 0..50 {
            let n = rng.random_range(0..60);
            let p: Vec<f32> = (0..n).map(|_| rng.random_range(0.0..1.0)).collect();
            let mut x = blocks(&p);
            x.truncate(x.len().saturating_sub(rng.random_range(0..4)));
            let whole = trim(&x, &p, P, 4);
            let mut t = Trimmer::new(P, 4);
            let (mut out, mut at, mut given) = (Vec::new(), 0, 0);
            while at < x.len() {
                let k = rng.random_range(0..=9).min(x.len() - at);
                at += k;
                // A block's value arrives with its samples (or before the block is whole).
                let ready = at.div_ceil(4).min(p.len());
                t.push(&x[at - k..at], &p[given..ready], &mut out);
                given = ready;
            }
            t.push(&[], &p[given..], &mut out);
            t.finish(&mut out);
            assert_eq!(out, whole);
        }
    }
}
