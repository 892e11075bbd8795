//! The signal processing apprentice takes from other crates: rubato's FFT resampler (audio at
//! another rate to 16 kHz) and rustfft's scalar FFT (the speech enhancer's). Their code is
//! generic, so it is compiled where it is instantiated: in apprentice's crate it would be
//! compiled again for each of its builds (the library and its unit tests, about a third of their
//! code) and at that crate's optimisation level. Instantiated here, for `f32`, behind functions
//! that are not generic, it is compiled once and fully optimised (the workspace's profiles).
//! Results are the same either way: optimisation does not change floating-point arithmetic.

use std::sync::Arc;

use rubato::{FftFixedIn, Resampler as _};

pub use rubato::{ResampleError, ResamplerConstructionError};
pub use rustfft::num_complex::Complex32;
pub use rustfft::{Fft, FftDirection};

/// rustfft's scalar FFT of `len` points in `direction`: no CPU feature changes a result.
pub fn scalar_fft(len: usize, direction: FftDirection) -> Arc<dyn Fft<f32>> {
    rustfft::FftPlannerScalar::<f32>::new().plan_fft(len, direction)
}

/// rubato's synchronous FFT resampler for one channel: fixed input chunks of `chunk` frames
/// (the last one partial), each split into `sub_chunks` for the FFT.
pub struct Resampler(FftFixedIn<f32>);

impl Resampler {
    pub fn new(
        from_rate: usize,
        to_rate: usize,
        chunk: usize,
        sub_chunks: usize,
    ) -> Result<Resampler, ResamplerConstructionError> {
        FftFixedIn::new(from_rate, to_rate, chunk, sub_chunks, 1).map(Resampler)
    }

    /// Output frames by which the output lags the input.
    pub fn output_delay(&self) -> usize {
        self.0.output_delay()
    }

    /// Input frames the next [`Resampler::process`] takes.
    pub fn input_frames_next(&self) -> usize {
        self.0.input_frames_next()
    }

    /// Resamples exactly [`Resampler::input_frames_next`] frames.
    pub fn process(&mut self, input: &[f32]) -> Result<Vec<f32>, ResampleError> {
        Ok(first(self.0.process(&[input], None)?))
    }

    /// Resamples fewer frames than a chunk (padded with silence), or with `None` flushes what
    /// the filter still holds.
    pub fn process_partial(&mut self, input: Option<&[f32]>) -> Result<Vec<f32>, ResampleError> {
        Ok(first(match input {
            Some(input) => self.0.process_partial(Some(&[input]), None)?,
            None => self.0.process_partial::<&[f32]>(None, None)?,
        }))
    }
}

fn first(channels: Vec<Vec<f32>>) -> Vec<f32> {
    channels.into_iter().next().unwrap_or_default()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_second_at_48_khz_becomes_a_second_at_16_khz_with_the_delay_reported() {
        let mut r = Resampler::new(48_000, 16_000, 1024, 2).unwrap();
        assert_eq!(r.input_frames_next(), 1024);
        let tone: Vec<f32> = (0..48_000).map(|n| (n as f32 * 0.01).sin()).collect();
        let mut out = Vec::new();
        let mut pos = 0;
        while pos + r.input_frames_next() <= tone.len() {
            let n = r.input_frames_next();
            out.extend(r.process(&tone[pos..pos + n]).unwrap());
            pos += n;
        }
        out.extend(r.process_partial(Some(&tone[pos..])).unwrap());
        while out.len() < 16_000 + r.output_delay() {
            let o = r.process_partial(None).unwrap();
            assert!(!o.is_empty());
            out.extend(o);
        }
        assert!(r.output_delay() > 0);
        // A third of the frames, and the tone's level kept.
        let peak = out.iter().fold(0f32, |m, x| m.max(x.abs()));
        assert!((0.9..1.1).contains(&peak), "{peak}");
    }

    #[test]
    fn the_inverse_of_the_forward_fft_gives_the_signal_back_scaled_by_its_length() {
        let (forward, inverse) = (
            scalar_fft(8, FftDirection::Forward),
            scalar_fft(8, FftDirection::Inverse),
        );
        let signal: Vec<Complex32> = (0..8).map(|n| Complex32::new(n as f32, 0.0)).collect();
        let mut buf = signal.clone();
        forward.process(&mut buf);
        assert!((buf[0].re - 28.0).abs() < 1e-4, "{:?}", buf[0]);
        inverse.process(&mut buf);
        for (a, b) in buf.iter().zip(&signal) {
            assert!((a.re / 8.0 - b.re).abs() < 1e-4 && (a.im / 8.0).abs() < 1e-4);
        }
    }
}
