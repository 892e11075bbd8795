//! Microphone capture with cpal: one utterance from the default input device, ended by the
//! trainer (push-to-talk) or by energy-based end-pointing, resampled to 16 kHz mono.
//!
//! No input device is a clear error; alsa-lib's own messages are kept off the terminal (they
//! go into a buffer that is quoted only when capture fails).

use std::io::BufRead as _;
use std::time::{Duration, Instant};

use cpal::traits::{DeviceTrait, HostTrait, StreamTrait};
use crossbeam_channel::{Receiver, RecvTimeoutError};

use super::audio::Audio;
use super::{SpeechChannel, SpeechError, SpeechResult};

/// How to capture one utterance.
#[derive(Clone, Debug, PartialEq)]
pub struct CaptureOptions {
    /// Longest utterance (and longest wait for speech), in seconds.
    pub max_seconds: f64,
    /// Silence that ends the utterance once speech began, in seconds.
    pub silence_seconds: f64,
    /// A 10 ms frame is speech when its RMS is this many dB above the noise floor…
    pub speech_above_floor_db: f64,
    /// …and above this absolute level (dBFS), so digital silence is never speech.
    pub min_speech_dbfs: f64,
    /// Audio kept from before speech started, in seconds.
    pub pre_roll_seconds: f64,
}

impl Default for CaptureOptions {
    fn default() -> Self {
        CaptureOptions {
            max_seconds: 8.0,
            silence_seconds: 0.8,
            speech_above_floor_db: 12.0,
            min_speech_dbfs: -45.0,
            pre_roll_seconds: 0.3,
        }
    }
}

/// Energy-based end-pointing over 10 ms frames: tracks the noise floor until speech starts,
/// then waits for enough silence.
#[derive(Clone, Debug)]
pub struct Endpointer {
    options: CaptureOptions,
    frame: usize,
    rate: u32,
    pending: Vec<f32>,
    samples: Vec<f32>,
    floor_db: Option<f64>,
    speech_start: Option<usize>,
    silent_frames: usize,
    done: bool,
}

fn rms_dbfs(frame: &[f32]) -> f64 {
    let ms = frame.iter().map(|x| (*x as f64).powi(2)).sum::<f64>() / frame.len().max(1) as f64;
    10.0 * ms.max(1e-12).log10()
}

impl Endpointer {
    pub fn new(options: CaptureOptions, rate: u32) -> Endpointer {
        Endpointer {
            frame: (rate as usize / 100).max(1),
            rate,
            options,
            pending: Vec::new(),
            samples: Vec::new(),
            floor_db: None,
            speech_start: None,
            silent_frames: 0,
            done: false,
        }
    }

    /// Feeds mono samples; returns true once the utterance is complete.
    pub fn push(&mut self, mono: &[f32]) -> bool {
        if self.done {
            return true;
        }
        self.pending.extend_from_slice(mono);
        let frame = self.frame;
        while self.pending.len() >= frame && !self.done {
            let f: Vec<f32> = self.pending.drain(..frame).collect();
            let db = rms_dbfs(&f);
            self.samples.extend_from_slice(&f);
            let floor = *self.floor_db.get_or_insert(db);
            let speech = db > floor + self.options.speech_above_floor_db
                && db > self.options.min_speech_dbfs;
            match self.speech_start {
                None if speech => self.speech_start = Some(self.samples.len() - frame),
                // The floor follows the quietest recent level before speech.
                None => {
                    self.floor_db = Some(if db < floor {
                        db
                    } else {
                        0.95 * floor + 0.05 * db
                    })
                }
                Some(_) if speech => self.silent_frames = 0,
                Some(_) => {
                    self.silent_frames += 1;
                    if self.silent_frames as f64 * 0.01 >= self.options.silence_seconds {
                        self.done = true;
                    }
                }
            }
            if self.samples.len() as f64 >= self.options.max_seconds * self.rate as f64 {
                self.done = true;
            }
        }
        self.done
    }

    /// Whether speech was heard.
    pub fn heard_speech(&self) -> bool {
        self.speech_start.is_some()
    }

    /// The utterance: from a little before speech started to the end, at the input rate.
    pub fn utterance(&self) -> &[f32] {
        let pre = (self.options.pre_roll_seconds * self.rate as f64) as usize;
        let start = self.speech_start.map_or(0, |s| s.saturating_sub(pre));
        &self.samples[start..]
    }
}

/// An open input stream sending mono chunks, with its sample rate.
struct Input {
    _stream: cpal::Stream,
    chunks: Receiver<Vec<f32>>,
    rate: u32,
    /// alsa-lib's messages, caught instead of printed.
    #[cfg(target_os = "linux")]
    alsa_log: Option<std::rc::Rc<std::cell::RefCell<alsa::Output>>>,
}

impl Input {
    fn alsa_messages(&self) -> String {
        #[cfg(target_os = "linux")]
        if let Some(log) = &self.alsa_log {
            return log.borrow().to_string().trim().to_string();
        }
        String::new()
    }
}

fn capture_error(what: &str, e: impl std::fmt::Display) -> SpeechError {
    SpeechError::Capture(format!("microphone: {what}: {e}"))
}

fn build_stream<T>(
    device: &cpal::Device,
    config: cpal::StreamConfig,
    tx: crossbeam_channel::Sender<Vec<f32>>,
) -> Result<cpal::Stream, cpal::Error>
where
    T: cpal::SizedSample,
    f32: cpal::FromSample<T>,
{
    let channels = config.channels.max(1) as usize;
    device.build_input_stream::<T, _, _>(
        config,
        move |data: &[T], _: &cpal::InputCallbackInfo| {
            let mono = data
                .chunks(channels)
                .map(|f| {
                    f.iter()
                        .map(|s| <f32 as cpal::FromSample<T>>::from_sample_(*s))
                        .sum::<f32>()
                        / channels as f32
                })
                .collect();
            let _ = tx.send(mono);
        },
        |_err| {}, // stream errors end in a timeout below, reported there
        None,
    )
}

/// Opens the default input device and starts it.
fn open_input() -> Result<Input, SpeechError> {
    #[cfg(target_os = "linux")]
    let alsa_log = alsa::Output::local_error_handler().ok();
    let host = cpal::default_host();
    let device = host.default_input_device().ok_or_else(|| {
        SpeechError::Capture(
            "microphone: no input device found (connect a microphone, or check the sound \
             server; `apprentice recognize FILE.wav` works without one)"
                .into(),
        )
    })?;
    let supported = device
        .default_input_config()
        .map_err(|e| capture_error("no usable input device", e))?;
    let rate = supported.sample_rate();
    let format = supported.sample_format();
    let config = supported.config();
    let (tx, rx) = crossbeam_channel::unbounded();
    let stream = match format {
        cpal::SampleFormat::F32 => build_stream::<f32>(&device, config, tx),
        cpal::SampleFormat::I16 => build_stream::<i16>(&device, config, tx),
        cpal::SampleFormat::I32 => build_stream::<i32>(&device, config, tx),
        cpal::SampleFormat::U16 => build_stream::<u16>(&device, config, tx),
        cpal::SampleFormat::U8 => build_stream::<u8>(&device, config, tx),
        cpal::SampleFormat::I8 => build_stream::<i8>(&device, config, tx),
        cpal::SampleFormat::F64 => build_stream::<f64>(&device, config, tx),
        other => {
            return Err(SpeechError::Capture(format!(
                "microphone: unsupported sample format {other}"
            )))
        }
    }
    .map_err(|e| capture_error("cannot open the input stream", e))?;
    stream
        .play()
        .map_err(|e| capture_error("cannot start the input stream", e))?;
    Ok(Input {
        _stream: stream,
        chunks: rx,
        rate,
        #[cfg(target_os = "linux")]
        alsa_log,
    })
}

fn no_audio(input: &Input) -> SpeechError {
    let alsa = input.alsa_messages();
    let detail = if alsa.is_empty() {
        String::new()
    } else {
        format!(" (ALSA: {})", alsa.lines().last().unwrap_or_default())
    };
    SpeechError::Capture(format!(
        "microphone: the input device delivers no audio{detail}"
    ))
}

/// Captures one utterance with energy end-pointing: waits for speech, stops after
/// `silence_seconds` of silence or at `max_seconds`.
pub fn capture_utterance(options: &CaptureOptions) -> Result<Audio, SpeechError> {
    let input = open_input()?;
    let mut ep = Endpointer::new(options.clone(), input.rate);
    loop {
        match input.chunks.recv_timeout(Duration::from_secs(2)) {
            Ok(chunk) => {
                if ep.push(&chunk) {
                    break;
                }
            }
            Err(RecvTimeoutError::Timeout) | Err(RecvTimeoutError::Disconnected) => {
                return Err(no_audio(&input))
            }
        }
    }
    if !ep.heard_speech() {
        return Err(SpeechError::Capture(format!(
            "microphone: no speech heard within {} s",
            options.max_seconds
        )));
    }
    Audio::from_mono_f32(ep.utterance(), input.rate).map_err(SpeechError::Capture)
}

/// Push-to-talk: records from now until a message on `stop` (the trainer's second key
/// press) or `max_seconds`, whichever comes first.
pub fn capture_push_to_talk(
    options: &CaptureOptions,
    stop: &Receiver<()>,
) -> Result<Audio, SpeechError> {
    let input = open_input()?;
    let mut samples = Vec::new();
    let start = Instant::now();
    let max = Duration::from_secs_f64(options.max_seconds);
    loop {
        crossbeam_channel::select! {
            recv(input.chunks) -> chunk => match chunk {
                Ok(c) => samples.extend_from_slice(&c),
                Err(_) => return Err(no_audio(&input)),
            },
            recv(stop) -> _ => break,
            default(Duration::from_secs(2)) => return Err(no_audio(&input)),
        }
        if start.elapsed() >= max {
            break;
        }
    }
    while let Ok(c) = input.chunks.try_recv() {
        samples.extend_from_slice(&c);
    }
    if samples.is_empty() {
        return Err(no_audio(&input));
    }
    Audio::from_mono_f32(&samples, input.rate).map_err(SpeechError::Capture)
}

/// What one live utterance gave: the result, the audio (16 kHz), and the time from the end
/// of speech (the stop signal, or the end-pointer's decision) to the result.
#[derive(Debug)]
pub struct LiveOutcome {
    pub result: SpeechResult,
    pub audio: Audio,
    pub latency: Duration,
}

/// One utterance from the default input device, recognised while it is spoken: each chunk
/// goes to the decoder as it arrives, `on_partial` hears the partial hypothesis whenever it
/// changes, and once speech ends only the decoder's last pass and DOCKS remain. With `stop`,
/// push-to-talk (the utterance ends on a message or at `max_seconds`); without, energy
/// end-pointing (speech, then `silence_seconds` of silence).
pub fn listen_live(
    options: &CaptureOptions,
    channel: &mut SpeechChannel,
    stop: Option<&Receiver<()>>,
    on_partial: impl FnMut(&str),
) -> Result<LiveOutcome, SpeechError> {
    listen_live_metered(options, channel, stop, on_partial, &mut |_, _| {})
}

/// [`listen_live`], calling `meter` with each block's level (dBFS, RMS) and the time since
/// capture started, for a level meter.
pub fn listen_live_metered(
    options: &CaptureOptions,
    channel: &mut SpeechChannel,
    stop: Option<&Receiver<()>>,
    mut on_partial: impl FnMut(&str),
    meter: &mut dyn FnMut(f64, Duration),
) -> Result<LiveOutcome, SpeechError> {
    let input = open_input()?;
    let mut live = channel.live(input.rate)?;
    let mut ep = Endpointer::new(options.clone(), input.rate);
    let mut fed = 0; // samples of the end-pointer's utterance already fed
    let mut last_partial = String::new();
    let mut push = |live: &mut super::Live, chunk: &[f32]| -> Result<(), SpeechError> {
        live.push(chunk)?;
        if let Some(p) = live.partial().filter(|p| *p != last_partial) {
            on_partial(&p);
            last_partial = p;
        }
        Ok(())
    };
    let start = Instant::now();
    let max = Duration::from_secs_f64(options.max_seconds);
    let no_stop = crossbeam_channel::never();
    let stop = stop.unwrap_or(&no_stop);
    let push_to_talk = !std::ptr::eq(stop, &no_stop);
    loop {
        crossbeam_channel::select! {
            recv(input.chunks) -> chunk => {
                let chunk = chunk.map_err(|_| no_audio(&input))?;
                meter(dbfs(&chunk), start.elapsed());
                if push_to_talk {
                    push(&mut live, &chunk)?;
                } else {
                    let done = ep.push(&chunk);
                    if ep.heard_speech() {
                        let u = ep.utterance();
                        push(&mut live, &u[fed.min(u.len())..])?;
                        fed = u.len();
                    }
                    if done {
                        break;
                    }
                }
            },
            recv(stop) -> _ => break,
            default(Duration::from_secs(2)) => return Err(no_audio(&input)),
        }
        if push_to_talk && start.elapsed() >= max {
            break;
        }
    }
    let ended = Instant::now();
    if push_to_talk {
        // What was already captured when the trainer stopped (not what keeps arriving).
        for _ in 0..input.chunks.len() {
            match input.chunks.try_recv() {
                Ok(c) => live.push(&c)?,
                Err(_) => break,
            }
        }
    } else if !ep.heard_speech() {
        return Err(SpeechError::Capture(format!(
            "microphone: no speech heard within {} s",
            options.max_seconds
        )));
    }
    if live.seconds() == 0.0 {
        return Err(no_audio(&input));
    }
    let (result, audio) = live.finish()?;
    Ok(LiveOutcome {
        result,
        audio,
        latency: ended.elapsed(),
    })
}

/// The RMS level of a block relative to full scale, in dB (−120 for silence).
pub fn dbfs(samples: &[f32]) -> f64 {
    let n = samples.len().max(1) as f64;
    let ms = samples
        .iter()
        .map(|&s| f64::from(s) * f64::from(s))
        .sum::<f64>()
        / n;
    (10.0 * ms.log10()).max(-120.0)
}

/// A stop signal sent when the next line arrives on standard input (Enter).
pub fn enter_pressed() -> Receiver<()> {
    let (tx, rx) = crossbeam_channel::bounded(1);
    std::thread::spawn(move || {
        let mut line = String::new();
        let _ = std::io::stdin().lock().read_line(&mut line);
        let _ = tx.send(());
    });
    rx
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tone(amplitude: f32, seconds: f64, rate: u32) -> Vec<f32> {
        (0..(seconds * rate as f64) as usize)
            .map(|i| amplitude * (i as f32 * 0.3).sin())
            .collect()
    }

    #[test]
    fn the_level_meter_reads_a_full_scale_sine_at_minus_3_dbfs() {
        let sine: Vec<f32> = (0..48_000)
            .map(|i| (i as f32 * 2.0 * std::f32::consts::PI * 440.0 / 48_000.0).sin())
            .collect();
        assert!((dbfs(&sine) + 3.01).abs() < 0.05, "{}", dbfs(&sine));
        let quiet: Vec<f32> = sine.iter().map(|s| s * 0.01).collect();
        assert!((dbfs(&quiet) + 43.01).abs() < 0.05);
        assert_eq!(dbfs(&[0.0; 100]), -120.0);
    }

    #[test]
    fn end_pointing_finds_the_speech_between_silences() {
        let rate = 48_000;
        let mut ep = Endpointer::new(CaptureOptions::default(), rate);
        assert!(
            !ep.push(&tone(0.001, 0.5, rate)),
            "quiet room: keep listening"
        );
        assert!(!ep.heard_speech());
        assert!(!ep.push(&tone(0.3, 1.0, rate)));
        assert!(ep.heard_speech());
        assert!(
            !ep.push(&tone(0.001, 0.5, rate)),
            "a short pause is not the end"
        );
        assert!(!ep.push(&tone(0.3, 0.2, rate)));
        assert!(ep.push(&tone(0.001, 1.0, rate)), "0.8 s of silence ends it");
        // 0.3 s pre-roll + 1.0 + 0.5 + 0.2 s + 0.8 s of trailing silence.
        let secs = ep.utterance().len() as f64 / rate as f64;
        assert!((secs - 2.8).abs() < 0.05, "{secs}");
    }

    #[test]
    fn end_pointing_stops_at_the_maximum() {
        let options = CaptureOptions {
            max_seconds: 1.0,
            ..CaptureOptions::default()
        };
        let mut ep = Endpointer::new(options, 16_000);
        assert!(ep.push(&tone(0.0, 1.5, 16_000)));
        assert!(!ep.heard_speech(), "digital silence is never speech");
    }
}
