//! The trainer screen's channel threads: each recognition channel on its own thread, the microphone
//! (push-to-talk), the speech recogniser (model loaded once), the gesture player (a file
//! replayed in real time through the streaming classifier) and a live skeleton stream
//! (`stream.rs`). A failure, even a panic, stays in
//! its channel's panel.

use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use crossbeam_channel::{Receiver, Sender};

use super::msg::{ChannelUpdate, HypothesisMatch, Update};
use super::stream::{stream_thread, StreamOptions};
use super::worker::catch;
use crate::evidence::SpeechEvidence;
use crate::gesture::{GestureModel, StreamClassifier, WindowOutput};
use crate::speech::{
    mic, Backend, BackendConfig, Docks, Hypothesis, Lexicon, SpeechChannel, SpeechResult,
};

enum SpeechJob {
    Wav(PathBuf),
    /// Push-to-talk: record until `stop`, decoding live, and save the utterance at `path`.
    Talk {
        stop: Receiver<()>,
        path: PathBuf,
    },
}

/// Handles to the channel threads of a live session.
pub struct ChannelThreads {
    speech: Sender<SpeechJob>,
    gesture: Sender<PathBuf>,
    /// Set to stop the file playing; the player clears it when it starts the next one.
    stop_gesture: Arc<AtomicBool>,
    updates: Sender<Update>,
    recording: Option<Sender<()>>,
    utterances: u32,
    utterance_stem: PathBuf,
}

/// How often the speech thread, while idle, looks whether its recogniser's server still runs.
const HEALTH_POLL: Duration = Duration::from_millis(500);

/// Level reports per second while recording.
const LEVELS_PER_SECOND: f64 = 20.0;

impl ChannelThreads {
    /// Starts the speech and gesture threads. The recogniser is the one `preloaded` (loaded
    /// before the screen took the terminal) or loads at once; the gesture model on first use.
    pub fn start(
        asr: Backend,
        speech_config: BackendConfig,
        preloaded: Option<Result<SpeechChannel, String>>,
        gesture_model: Option<PathBuf>,
        stream: Option<StreamOptions>,
        utterance_stem: PathBuf,
        updates: Sender<Update>,
    ) -> ChannelThreads {
        if let Some(options) = stream {
            spawn(
                "gesture stream",
                updates.clone(),
                ChannelUpdate::GestureFailed,
                {
                    let u = updates.clone();
                    move || stream_thread(options, u)
                },
            );
        }
        let (speech_tx, speech_rx) = crossbeam_channel::unbounded();
        spawn("speech", updates.clone(), ChannelUpdate::SpeechFailed, {
            let u = updates.clone();
            move || speech_thread(asr, &speech_config, preloaded, speech_rx, u)
        });
        let (gesture_tx, gesture_rx) = crossbeam_channel::unbounded();
        let stop_gesture = Arc::new(AtomicBool::new(false));
        spawn("gesture", updates.clone(), ChannelUpdate::GestureFailed, {
            let (u, stop) = (updates.clone(), Arc::clone(&stop_gesture));
            move || gesture_thread(gesture_model, gesture_rx, stop, u)
        });
        ChannelThreads {
            speech: speech_tx,
            gesture: gesture_tx,
            stop_gesture,
            updates,
            recording: None,
            utterances: 0,
            utterance_stem,
        }
    }

    /// Recognise a recorded utterance.
    pub fn say(&self, wav: PathBuf) {
        let _ = self.speech.send(SpeechJob::Wav(wav));
    }

    /// Push-to-talk: the first call starts recording from the microphone, the second stops.
    pub fn talk(&mut self) {
        if let Some(stop) = self.recording.take() {
            let _ = stop.send(());
            return;
        }
        let (stop_tx, stop_rx) = crossbeam_channel::bounded(1);
        self.recording = Some(stop_tx);
        self.utterances += 1;
        let path = PathBuf::from(format!(
            "{}-utterance-{}.wav",
            self.utterance_stem.display(),
            self.utterances
        ));
        let _ = self.updates.send(Update::Channel(ChannelUpdate::SpeechBusy(
            "recording… press t to stop".into(),
        )));
        let _ = self.speech.send(SpeechJob::Talk {
            stop: stop_rx,
            path,
        });
    }

    /// Whether the microphone is recording.
    pub fn recording(&self) -> bool {
        self.recording.is_some()
    }

    /// Replay a gesture file in real time.
    pub fn play(&self, file: PathBuf) {
        let _ = self.gesture.send(file);
    }

    /// Stops the gesture file playing, if one is.
    pub fn stop_gesture(&self) {
        self.stop_gesture.store(true, Ordering::SeqCst);
    }

    /// Stops what would keep a channel busy at quit: the recording and the gesture playing.
    pub fn stop_all(&mut self) {
        if let Some(stop) = self.recording.take() {
            let _ = stop.send(());
        }
        self.stop_gesture();
    }
}

/// Starts a channel thread whose panic is reported as that channel's failure.
fn spawn(
    name: &str,
    updates: Sender<Update>,
    failed: fn(String) -> ChannelUpdate,
    body: impl FnOnce() + Send + 'static,
) {
    let what = format!("the {name} channel");
    std::thread::Builder::new()
        .name(name.into())
        .spawn(move || {
            if let Err(e) = catch(&what, body) {
                let _ = updates.send(Update::Channel(failed(e)));
            }
        })
        .expect("a channel thread starts");
}

/// Records from the microphone and recognises at once: the decoder hears the audio as it
/// comes (its partial hypothesis and the level go to the screen), so the advice is ready as
/// soon as the trainer stops. The utterance is saved at `path`.
fn live_utterance(
    ch: &mut SpeechChannel,
    stop: &Receiver<()>,
    path: &std::path::Path,
    updates: &Sender<Update>,
) -> Result<SpeechResult, crate::speech::SpeechError> {
    let send = |u: ChannelUpdate| {
        let _ = updates.send(Update::Channel(u));
    };
    let mut last: Option<Duration> = None;
    let mut meter = |dbfs: f64, elapsed: Duration| {
        if last.is_none_or(|l| (elapsed - l).as_secs_f64() >= 1.0 / LEVELS_PER_SECOND) {
            last = Some(elapsed);
            send(ChannelUpdate::SpeechLevel { dbfs, elapsed });
        }
    };
    let options = mic::CaptureOptions::default();
    let mut outcome = mic::listen_live_metered(
        &options,
        ch,
        Some(stop),
        |p| send(ChannelUpdate::SpeechPartial(p.to_string())),
        &mut meter,
    )?;
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        let _ = std::fs::create_dir_all(dir);
    }
    if let Err(e) = outcome.audio.save_wav(path) {
        send(ChannelUpdate::SpeechFailed(format!(
            "{}: cannot save: {e}",
            path.display()
        )));
    }
    outcome.result.file = Some(path.to_path_buf());
    Ok(outcome.result)
}

/// Each hypothesis of an utterance with the sentence DOCKS matches it to on its own (for a
/// journal's utterance; the channel keeps them from its own search, [`SpeechChannel::take_matches`]).
pub fn hypothesis_matches(
    docks: &Docks,
    lexicon: &Lexicon,
    nbest: &[Hypothesis],
) -> Vec<HypothesisMatch> {
    nbest
        .iter()
        .filter_map(|h| {
            let m = docks.match_texts(lexicon, &[h.text.as_str()])?;
            Some(HypothesisMatch {
                text: h.text.clone(),
                sentence: m.sentence.clone(),
                distance: m.distance,
                confidence: m.confidence.value(),
            })
        })
        .collect()
}

fn speech_thread(
    asr: Backend,
    config: &BackendConfig,
    preloaded: Option<Result<SpeechChannel, String>>,
    jobs: Receiver<SpeechJob>,
    updates: Sender<Update>,
) {
    let send = |u: ChannelUpdate| updates.send(Update::Channel(u)).is_ok();
    // The recogniser is ready before the first utterance; a failure shows in the panel and
    // loading is tried again at the next job. Starting a Whisper server takes seconds.
    let starting = match asr {
        Backend::Whisper => "starting Whisper…".to_string(),
        Backend::PocketsphinxWhisper => "loading pocketsphinx, starting Whisper…".to_string(),
        _ => format!("loading {asr}…"),
    };
    let load = || {
        send(ChannelUpdate::SpeechBusy(starting.clone()));
        match SpeechChannel::with_config(asr, config, Lexicon::bundled().clone()) {
            Ok(c) => {
                send(ChannelUpdate::SpeechReady);
                Some(c)
            }
            Err(e) => {
                send(ChannelUpdate::SpeechFailed(e.to_string()));
                None
            }
        }
    };
    let mut channel = match preloaded {
        Some(Ok(c)) => Some(c),
        Some(Err(e)) => {
            send(ChannelUpdate::SpeechFailed(e));
            None
        }
        None => load(),
    };
    // A server that stops between utterances is said in the panel when it happens, once.
    let mut down = false;
    loop {
        let job = match jobs.recv_timeout(HEALTH_POLL) {
            Ok(job) => job,
            Err(crossbeam_channel::RecvTimeoutError::Timeout) => {
                if let Some(Err(e)) = channel.as_mut().filter(|_| !down).map(|c| c.health()) {
                    down = true;
                    send(ChannelUpdate::SpeechFailed(e.to_string()));
                }
                continue;
            }
            Err(crossbeam_channel::RecvTimeoutError::Disconnected) => return,
        };
        if channel.as_mut().is_some_and(|c| c.health().is_err()) {
            // Its server stopped: the next utterance starts it again.
            channel = None;
        }
        if channel.is_none() {
            down = false;
            channel = load();
        }
        let Some(ch) = channel.as_mut() else {
            continue;
        };
        let result = match job {
            SpeechJob::Wav(p) => {
                send(ChannelUpdate::SpeechBusy(format!(
                    "recognising {}",
                    p.display()
                )));
                ch.recognize_wav(&p)
            }
            SpeechJob::Talk { stop, path } => live_utterance(ch, &stop, &path, &updates),
        };
        let ok = match result {
            Ok(result) => {
                let matches = ch.take_matches();
                send(ChannelUpdate::Speech {
                    evidence: Box::new(SpeechEvidence::from(&result).with_matches(matches.clone())),
                    matches,
                })
            }
            Err(e) => send(ChannelUpdate::SpeechFailed(e.to_string())),
        };
        if !ok {
            return;
        }
    }
}

/// How often the player looks at the stop flag while waiting for the next frame.
const STOP_POLL: Duration = Duration::from_millis(20);

fn gesture_thread(
    model_path: Option<PathBuf>,
    files: Receiver<PathBuf>,
    stop: Arc<AtomicBool>,
    updates: Sender<Update>,
) {
    let send = |u: ChannelUpdate| updates.send(Update::Channel(u)).is_ok();
    let mut model: Option<Arc<GestureModel>> = None;
    for file in files {
        stop.store(false, Ordering::SeqCst);
        if model.is_none() {
            match crate::advisor::load_gesture_model(model_path.as_deref()) {
                Ok(m) => model = Some(Arc::new(m)),
                Err(e) => {
                    send(ChannelUpdate::GestureFailed(e.to_string()));
                    continue;
                }
            }
        }
        let recording = match crate::gesture::import::read_skeleton(&file) {
            Ok(r) => r,
            Err(e) => {
                send(ChannelUpdate::GestureFailed(e.to_string()));
                continue;
            }
        };
        send(ChannelUpdate::GestureBusy(format!(
            "playing {} (f or Esc stops)",
            file.display()
        )));
        let mut stream = StreamClassifier::new(Arc::clone(model.as_ref().expect("loaded above")));
        let start = Instant::now();
        let t0 = recording.frames.first().map_or(0.0, |f| f.t);
        let mut cancelled = false;
        let mut last = None;
        'frames: for frame in &recording.frames {
            let due = Duration::from_secs_f64((frame.t - t0).max(0.0));
            while let Some(wait) = due.checked_sub(start.elapsed()) {
                if stop.load(Ordering::SeqCst) {
                    cancelled = true;
                    break 'frames;
                }
                std::thread::sleep(wait.min(STOP_POLL));
            }
            if !send(ChannelUpdate::GestureFrame(*frame)) {
                return;
            }
            if let Some(output) = stream.push(frame) {
                last = Some(output);
                if !send(ChannelUpdate::GestureLive {
                    file: file.clone(),
                    output,
                    stream: None,
                }) {
                    return;
                }
            }
        }
        // A gesture still under way when the file ends: the emission rule's end-of-stream flush.
        let cancelled = cancelled || stop.load(Ordering::SeqCst);
        if let (false, Some((time, advice)), Some(last)) = (cancelled, stream.finish(), last) {
            if !send(ChannelUpdate::GestureLive {
                file: file.clone(),
                output: WindowOutput::flushed(last, time, advice),
                stream: None,
            }) {
                return;
            }
        }
        send(if cancelled {
            ChannelUpdate::GestureCancelled(file)
        } else {
            ChannelUpdate::GestureDone(file)
        });
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_panicking_channel_thread_reports_in_its_own_panel() {
        let (tx, rx) = crossbeam_channel::unbounded();
        spawn("gesture", tx, ChannelUpdate::GestureFailed, || {
            panic!("frame 12 has no joints")
        });
        match rx.recv_timeout(Duration::from_secs(10)) {
            Ok(Update::Channel(ChannelUpdate::GestureFailed(e))) => {
                assert_eq!(e, "the gesture channel panicked: frame 12 has no joints")
            }
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn a_gesture_file_plays_frame_by_frame_and_stops_when_asked() {
        let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
        let file = root.join("recordings/gestures/continuous/session-1.csv");
        let (tx, rx) = crossbeam_channel::unbounded();
        let channels = ChannelThreads::start(
            Backend::Replay,
            BackendConfig::default(),
            None,
            None,
            None,
            "unused".into(),
            tx,
        );
        channels.play(file.clone());
        let mut frames = 0;
        loop {
            match rx
                .recv_timeout(Duration::from_secs(30))
                .expect("the player reports")
            {
                Update::Channel(ChannelUpdate::GestureFrame(_)) => {
                    frames += 1;
                    if frames == 10 {
                        channels.stop_gesture();
                    }
                }
                Update::Channel(ChannelUpdate::GestureCancelled(f)) => {
                    assert_eq!(f, file);
                    break;
                }
                Update::Channel(ChannelUpdate::GestureDone(_)) => panic!("played to the end"),
                Update::Channel(ChannelUpdate::GestureFailed(e)) => panic!("{e}"),
                _ => {}
            }
        }
        assert!(
            (10..20).contains(&frames),
            "{frames} frames before the stop"
        );
    }
}
