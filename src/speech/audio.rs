//! Audio in the form every recogniser takes: 16 kHz, mono, 16-bit samples (SPEC §3.1).
//!
//! Any WAV that hound reads (8–32-bit integer or float, any rate, any channel count) is mixed
//! down to mono and resampled with rubato's FFT resampler.

use std::path::Path;

use apprentice_dsp::{ResampleError, Resampler};

use crate::error::InputError;

/// The sample rate of the recognisers' audio.
pub const SAMPLE_RATE: u32 = 16_000;

/// Sample rates accepted in WAV files and from microphones (the resampler sizes its tables by
/// the rate, so an absurd one would exhaust memory).
pub const RATES: std::ops::RangeInclusive<u32> = 4_000..=384_000;

/// The longest recording accepted: an utterance of advice lasts seconds…
pub const MAX_SECONDS: u32 = 120;
/// …and at most this many samples over all channels (64 MB as 32-bit floats).
pub const MAX_SAMPLES: u64 = 1 << 24;

/// One utterance: 16 kHz mono 16-bit samples.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Audio {
    pub samples: Vec<i16>,
}

impl Audio {
    /// Duration in seconds.
    pub fn seconds(&self) -> f64 {
        self.samples.len() as f64 / SAMPLE_RATE as f64
    }

    /// The audio as a 16 kHz mono 16-bit WAV file's bytes.
    pub fn to_wav_bytes(&self) -> Vec<u8> {
        let spec = hound::WavSpec {
            channels: 1,
            sample_rate: SAMPLE_RATE,
            bits_per_sample: 16,
            sample_format: hound::SampleFormat::Int,
        };
        let mut cursor = std::io::Cursor::new(Vec::new());
        {
            let mut w = hound::WavWriter::new(&mut cursor, spec)
                .expect("writing a WAV header to memory cannot fail");
            for &s in &self.samples {
                w.write_sample(s).expect("writing to memory cannot fail");
            }
            w.finalize().expect("writing to memory cannot fail");
        }
        cursor.into_inner()
    }

    /// Saves the audio as a 16 kHz mono 16-bit WAV (atomically).
    pub fn save_wav(&self, path: &Path) -> std::io::Result<()> {
        crate::io::write_atomic(path, &self.to_wav_bytes())
    }

    /// Audio from samples at any rate, mixed to mono already, in [-1, 1].
    pub fn from_mono_f32(samples: &[f32], rate: u32) -> Result<Audio, String> {
        let resampled = resample(samples, rate)?;
        Ok(Audio {
            samples: resampled.iter().map(|&x| to_i16(x)).collect(),
        })
    }
}

fn to_i16(x: f32) -> i16 {
    (x.clamp(-1.0, 1.0) * i16::MAX as f32).round() as i16
}

/// Reads a WAV file and converts it to 16 kHz mono 16-bit. Unreadable, malformed or empty
/// files are an [`InputError`] naming the file.
pub fn read_wav(path: &Path) -> Result<Audio, InputError> {
    let bad = |m: String| InputError::new(path, m);
    let mut reader = hound::WavReader::open(path).map_err(|e| match e {
        hound::Error::IoError(io) => InputError::io(path, &io),
        other => bad(format!("not a readable WAV file ({other})")),
    })?;
    let spec = reader.spec();
    if spec.channels == 0 || spec.channels > 64 {
        return Err(bad(format!(
            "WAV header with {} channels; expected 1 to 64",
            spec.channels
        )));
    }
    check_rate(spec.sample_rate).map_err(bad)?;
    let seconds = reader.duration() as u64 / spec.sample_rate as u64;
    if seconds > MAX_SECONDS as u64 {
        return Err(bad(format!(
            "{seconds} s of audio; recordings of advice are at most {MAX_SECONDS} s"
        )));
    }
    let samples = reader.duration() as u64 * spec.channels as u64;
    if samples > MAX_SAMPLES {
        return Err(bad(format!(
            "{samples} samples ({} channels at {} Hz); at most {MAX_SAMPLES} are read",
            spec.channels, spec.sample_rate
        )));
    }
    let interleaved: Vec<f32> = match spec.sample_format {
        hound::SampleFormat::Float => reader
            .samples::<f32>()
            .collect::<Result<_, _>>()
            .map_err(|e| bad(format!("malformed WAV data ({e})")))?,
        hound::SampleFormat::Int => {
            let scale = 1.0 / (1u64 << (spec.bits_per_sample.clamp(1, 32) - 1)) as f32;
            reader
                .samples::<i32>()
                .map(|s| s.map(|v| v as f32 * scale))
                .collect::<Result<_, _>>()
                .map_err(|e| bad(format!("malformed WAV data ({e})")))?
        }
    };
    let channels = spec.channels as usize;
    let mono: Vec<f32> = interleaved
        .chunks_exact(channels)
        .map(|frame| frame.iter().sum::<f32>() / channels as f32)
        .collect();
    if mono.is_empty() {
        return Err(bad("empty WAV file: no samples".into()));
    }
    if spec.sample_format == hound::SampleFormat::Int
        && spec.bits_per_sample == 16
        && spec.sample_rate == SAMPLE_RATE
        && channels == 1
    {
        // Already in the recognisers' format: keep the samples bit for bit.
        return Ok(Audio {
            samples: mono.iter().map(|&x| (x * 32768.0).round() as i16).collect(),
        });
    }
    Audio::from_mono_f32(&mono, spec.sample_rate).map_err(bad)
}

/// Whether a sample rate is in [`RATES`].
pub fn check_rate(rate: u32) -> Result<(), String> {
    match RATES.contains(&rate) {
        true => Ok(()),
        false => Err(format!(
            "sample rate {rate} Hz; expected {} to {} Hz",
            RATES.start(),
            RATES.end()
        )),
    }
}

/// Resamples mono audio from `rate` (in [`RATES`]) to 16 kHz, keeping the duration (delay
/// removed).
pub fn resample(input: &[f32], rate: u32) -> Result<Vec<f32>, String> {
    check_rate(rate)?;
    if rate == SAMPLE_RATE || input.is_empty() {
        return Ok(input.to_vec());
    }
    let mut r = Resampler::new(rate as usize, SAMPLE_RATE as usize, 1024, 2)
        .map_err(|e| format!("cannot resample from {rate} Hz: {e}"))?;
    let err = |e: ResampleError| format!("resampling failed: {e}");
    let delay = r.output_delay();
    let expected = (input.len() as u64 * SAMPLE_RATE as u64 / rate as u64) as usize;
    let mut out = Vec::with_capacity(expected + delay + 2048);
    let mut pos = 0;
    while pos + r.input_frames_next() <= input.len() {
        let n = r.input_frames_next();
        out.extend(r.process(&input[pos..pos + n]).map_err(err)?);
        pos += n;
    }
    if pos < input.len() {
        out.extend(r.process_partial(Some(&input[pos..])).map_err(err)?);
    }
    while out.len() < expected + delay {
        let o = r.process_partial(None).map_err(err)?;
        if o.is_empty() {
            break;
        }
        out.extend(o);
    }
    let end = (delay + expected).min(out.len());
    Ok(out[delay.min(end)..end].to_vec())
}

/// Resampling to 16 kHz chunk by chunk, for audio that arrives while it is spoken. The
/// output is the batch [`resample`]'s up to the filter's rounding: the delay is dropped at
/// the start and flushed out at the end.
pub struct StreamResampler {
    inner: Option<Resampler>,
    pending: Vec<f32>,
    skip: usize,
    seen: usize,
    written: usize,
    rate: u32,
}

impl StreamResampler {
    pub fn new(rate: u32) -> Result<StreamResampler, String> {
        let inner = (rate != SAMPLE_RATE)
            .then(|| Resampler::new(rate as usize, SAMPLE_RATE as usize, 1024, 2))
            .transpose()
            .map_err(|e| format!("cannot resample from {rate} Hz: {e}"))?;
        let skip = inner.as_ref().map_or(0, |r| r.output_delay());
        Ok(StreamResampler {
            inner,
            pending: Vec::new(),
            skip,
            seen: 0,
            written: 0,
            rate,
        })
    }

    fn emit(&mut self, mut out: &[f32], sink: &mut Vec<f32>) {
        let drop = self.skip.min(out.len());
        self.skip -= drop;
        out = &out[drop..];
        self.written += out.len();
        sink.extend_from_slice(out);
    }

    /// Takes samples at the input rate; returns the 16 kHz samples ready so far.
    pub fn push(&mut self, input: &[f32]) -> Result<Vec<f32>, String> {
        self.seen += input.len();
        let Some(r) = self.inner.as_mut() else {
            return Ok(input.to_vec());
        };
        self.pending.extend_from_slice(input);
        let mut chunks = Vec::new();
        let mut pos = 0;
        while pos + r.input_frames_next() <= self.pending.len() {
            let n = r.input_frames_next();
            let o = r
                .process(&self.pending[pos..pos + n])
                .map_err(|e| format!("resampling failed: {e}"))?;
            chunks.push(o);
            pos += n;
        }
        self.pending.drain(..pos);
        let mut out = Vec::new();
        for c in chunks {
            self.emit(&c, &mut out);
        }
        Ok(out)
    }

    /// The rest, once the input has ended: as many samples in all as the duration holds.
    pub fn flush(&mut self) -> Result<Vec<f32>, String> {
        let expected = (self.seen as u64 * SAMPLE_RATE as u64 / self.rate as u64) as usize;
        let Some(r) = self.inner.as_mut() else {
            return Ok(Vec::new());
        };
        let err = |e: ResampleError| format!("resampling failed: {e}");
        let mut chunks = Vec::new();
        let pending = std::mem::take(&mut self.pending);
        if !pending.is_empty() {
            chunks.push(r.process_partial(Some(&pending[..])).map_err(err)?);
        }
        let mut produced: usize = chunks.iter().map(Vec::len).sum();
        while self.written + produced < expected + self.skip {
            let o = r.process_partial(None).map_err(err)?;
            if o.is_empty() {
                break;
            }
            produced += o.len();
            chunks.push(o);
        }
        let mut out = Vec::new();
        for c in chunks {
            self.emit(&c, &mut out);
        }
        let excess = self.written.saturating_sub(expected);
        out.truncate(out.len().saturating_sub(excess));
        self.written -= excess.min(self.written);
        Ok(out)
    }
}

/// A 16 kHz sample in [-1, 1] as a 16-bit one.
pub fn sample_i16(x: f32) -> i16 {
    to_i16(x)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn write(path: &Path, rate: u32, channels: u16, frames: usize) {
        let spec = hound::WavSpec {
            channels,
            sample_rate: rate,
            bits_per_sample: 16,
            sample_format: hound::SampleFormat::Int,
        };
        let mut w = hound::WavWriter::create(path, spec).unwrap();
        for i in 0..frames {
            let t = i as f32 / rate as f32;
            let v = (0.5 * (2.0 * std::f32::consts::PI * 440.0 * t).sin() * 32767.0) as i16;
            for _ in 0..channels {
                w.write_sample(v).unwrap();
            }
        }
        w.finalize().unwrap();
    }

    #[test]
    fn streaming_resampling_matches_the_batch_one() {
        let rate = 48_000;
        let input: Vec<f32> = (0..rate + 777)
            .map(|i| 0.5 * (i as f32 * 2.0 * std::f32::consts::PI * 300.0 / rate as f32).sin())
            .collect();
        let batch = resample(&input, rate).unwrap();
        let mut r = StreamResampler::new(rate).unwrap();
        let mut streamed = Vec::new();
        for chunk in input.chunks(480) {
            streamed.extend(r.push(chunk).unwrap());
        }
        streamed.extend(r.flush().unwrap());
        assert_eq!(streamed.len(), batch.len());
        let worst = streamed
            .iter()
            .zip(&batch)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0f32, f32::max);
        assert!(worst < 1e-3, "{worst}");
        let mut same = StreamResampler::new(SAMPLE_RATE).unwrap();
        assert_eq!(same.push(&input[..10]).unwrap(), &input[..10]);
        assert!(same.flush().unwrap().is_empty());
    }

    #[test]
    fn stereo_44k_becomes_16k_mono_of_the_same_duration() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("a.wav");
        write(&p, 44_100, 2, 44_100);
        let a = read_wav(&p).unwrap();
        assert!(
            (a.samples.len() as i64 - 16_000).abs() <= 1,
            "{}",
            a.samples.len()
        );
        // The 440 Hz tone keeps its amplitude (about 0.5 of full scale).
        let peak = a.samples[2000..14000]
            .iter()
            .map(|s| s.abs())
            .max()
            .unwrap();
        assert!((15_000..17_500).contains(&peak), "{peak}");
    }

    #[test]
    fn native_format_is_kept_bit_for_bit_and_round_trips() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("a.wav");
        write(&p, 16_000, 1, 800);
        let a = read_wav(&p).unwrap();
        let q = dir.path().join("b.wav");
        a.save_wav(&q).unwrap();
        assert_eq!(read_wav(&q).unwrap(), a);
        assert_eq!(std::fs::read(&p).unwrap(), std::fs::read(&q).unwrap());
    }

    #[test]
    fn malformed_and_empty_files_are_input_errors() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("junk.wav");
        std::fs::write(&p, b"RIFF this is no wave").unwrap();
        let e = read_wav(&p).unwrap_err();
        assert!(
            e.to_string()
                .starts_with(&format!("{}: not a readable WAV", p.display())),
            "{e}"
        );
        let empty = dir.path().join("empty.wav");
        write(&empty, 16_000, 1, 0);
        assert!(read_wav(&empty).unwrap_err().message.contains("empty"));
        let missing = dir.path().join("nope.wav");
        assert!(read_wav(&missing)
            .unwrap_err()
            .message
            .contains("cannot read"));
    }

    /// A WAV header with any rate, channel count and frame count, and no samples after it.
    fn header_only(path: &Path, rate: u32, channels: u16, frames: u32) {
        let block = 2 * channels as u32;
        let data = frames.saturating_mul(block);
        let mut b = Vec::new();
        b.extend_from_slice(b"RIFF");
        b.extend_from_slice(&(36u32.saturating_add(data)).to_le_bytes());
        b.extend_from_slice(b"WAVEfmt ");
        b.extend_from_slice(&16u32.to_le_bytes());
        b.extend_from_slice(&1u16.to_le_bytes());
        b.extend_from_slice(&channels.to_le_bytes());
        b.extend_from_slice(&rate.to_le_bytes());
        b.extend_from_slice(&rate.wrapping_mul(block).to_le_bytes());
        b.extend_from_slice(&(block as u16).to_le_bytes());
        b.extend_from_slice(&16u16.to_le_bytes());
        b.extend_from_slice(b"data");
        b.extend_from_slice(&data.to_le_bytes());
        b.extend_from_slice(&[0u8; 64]);
        std::fs::write(path, b).unwrap();
    }

    #[test]
    fn absurd_rates_and_durations_are_refused_naming_the_file() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("odd.wav");
        for (rate, channels, frames, want) in [
            (
                2_147_483_647,
                1,
                16,
                "sample rate 2147483647 Hz; expected 4000 to 384000 Hz",
            ),
            (1_000, 1, 16, "sample rate 1000 Hz"),
            (16_000, 1, 16_000 * 121, "121 s of audio"),
            (
                384_000,
                64,
                384_000,
                "24576000 samples (64 channels at 384000 Hz)",
            ),
        ] {
            header_only(&p, rate, channels, frames);
            let e = read_wav(&p).unwrap_err().to_string();
            assert!(e.starts_with(&format!("{}: ", p.display())), "{e}");
            assert!(e.contains(want), "{e}");
        }
        // The edges of the range are accepted.
        for rate in [4_000, 384_000] {
            write(&p, rate, 1, rate as usize / 10);
            let a = read_wav(&p).unwrap();
            assert!(
                (a.samples.len() as i64 - 1600).abs() <= 2,
                "{rate}: {}",
                a.samples.len()
            );
        }
        assert!(resample(&[0.0; 8], 0).is_err());
    }
}
