//! The recognition channels of the trainer screen, each on its own thread: the microphone
//! (push-to-talk), the speech recogniser (model loaded once) and the gesture player (a file
//! replayed in real time through the streaming classifier). A failure stays in its channel.

use std::path::PathBuf;
use std::sync::Arc;
use std::time::{Duration, Instant};

use crossbeam_channel::{Receiver, Sender};

use super::worker::Update;
use crate::gesture::{GestureModel, StreamClassifier, WindowOutput};
use crate::speech::{mic, Backend, SpeechChannel, SpeechResult};

/// What a channel reports to the screen.
#[derive(Debug)]
pub enum ChannelUpdate {
    SpeechBusy(String),
    /// The recogniser's best hypothesis so far, while the trainer speaks.
    SpeechPartial(String),
    Speech(SpeechResult),
    SpeechFailed(String),
    GestureBusy(String),
    /// A window of the streaming classifier, while a file plays.
    GestureLive {
        file: PathBuf,
        output: WindowOutput,
    },
    GestureDone(PathBuf),
    GestureFailed(String),
}

enum SpeechJob {
    Wav(PathBuf),
}

/// Handles to the channel threads.
pub struct Channels {
    asr: Backend,
    speech: Sender<SpeechJob>,
    gesture: Sender<PathBuf>,
    updates: Sender<Update>,
    recording: Option<Sender<()>>,
    utterances: u32,
    utterance_stem: PathBuf,
}

impl Channels {
    /// Starts the speech and gesture threads. Nothing heavy happens until first use.
    pub fn start(
        asr: Backend,
        gesture_model: Option<PathBuf>,
        utterance_stem: PathBuf,
        updates: Sender<Update>,
    ) -> Channels {
        let (speech_tx, speech_rx) = crossbeam_channel::unbounded();
        let u = updates.clone();
        std::thread::Builder::new()
            .name("speech".into())
            .spawn(move || speech_thread(asr, speech_rx, u))
            .expect("the speech thread starts");
        let (gesture_tx, gesture_rx) = crossbeam_channel::unbounded();
        let u = updates.clone();
        std::thread::Builder::new()
            .name("gesture".into())
            .spawn(move || gesture_thread(gesture_model, gesture_rx, u))
            .expect("the gesture thread starts");
        Channels {
            asr,
            speech: speech_tx,
            gesture: gesture_tx,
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
        let asr = self.asr;
        let updates = self.updates.clone();
        let _ = updates.send(Update::Channel(ChannelUpdate::SpeechBusy(
            "recording… press t to stop".into(),
        )));
        std::thread::Builder::new()
            .name("microphone".into())
            .spawn(move || mic_thread(asr, stop_rx, path, updates))
            .expect("the microphone thread starts");
    }

    /// Whether the microphone is recording.
    pub fn recording(&self) -> bool {
        self.recording.is_some()
    }

    /// Replay a gesture file in real time.
    pub fn play(&self, file: PathBuf) {
        let _ = self.gesture.send(file);
    }
}

/// Records and recognises at once: the decoder hears the audio as it comes (its partial
/// hypothesis goes to the screen), so the advice is ready as soon as the trainer stops.
fn mic_thread(asr: Backend, stop: Receiver<()>, path: PathBuf, updates: Sender<Update>) {
    let send = |u: ChannelUpdate| {
        let _ = updates.send(Update::Channel(u));
    };
    let options = mic::CaptureOptions::default();
    let outcome = SpeechChannel::new(asr).and_then(|mut ch| {
        mic::listen_live(&options, &mut ch, Some(&stop), |p| {
            send(ChannelUpdate::SpeechPartial(p.to_string()))
        })
    });
    match outcome {
        Ok(mut outcome) => {
            if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
                let _ = std::fs::create_dir_all(dir);
            }
            outcome.result.file = Some(path.clone());
            send(ChannelUpdate::Speech(outcome.result));
            if let Err(e) = outcome.audio.save_wav(&path) {
                send(ChannelUpdate::SpeechFailed(format!(
                    "{}: cannot save: {e}",
                    path.display()
                )));
            }
        }
        Err(e) => send(ChannelUpdate::SpeechFailed(e.to_string())),
    }
}

fn speech_thread(asr: Backend, jobs: Receiver<SpeechJob>, updates: Sender<Update>) {
    let send = |u: ChannelUpdate| updates.send(Update::Channel(u)).is_ok();
    let mut channel: Option<SpeechChannel> = None;
    for job in jobs {
        if channel.is_none() {
            send(ChannelUpdate::SpeechBusy(format!("loading {asr}…")));
            match SpeechChannel::new(asr) {
                Ok(c) => channel = Some(c),
                Err(e) => {
                    send(ChannelUpdate::SpeechFailed(e.to_string()));
                    continue;
                }
            }
        }
        let ch = channel.as_mut().expect("built above");
        let result = match job {
            SpeechJob::Wav(p) => {
                send(ChannelUpdate::SpeechBusy(format!(
                    "recognising {}",
                    p.display()
                )));
                ch.recognize_wav(&p)
            }
        };
        let ok = match result {
            Ok(r) => send(ChannelUpdate::Speech(r)),
            Err(e) => send(ChannelUpdate::SpeechFailed(e.to_string())),
        };
        if !ok {
            return;
        }
    }
}

fn gesture_thread(model_path: Option<PathBuf>, files: Receiver<PathBuf>, updates: Sender<Update>) {
    let send = |u: ChannelUpdate| updates.send(Update::Channel(u)).is_ok();
    let mut model: Option<Arc<GestureModel>> = None;
    for file in files {
        if model.is_none() {
            match crate::channels::load_gesture_model(model_path.as_deref()) {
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
            "playing {}",
            file.display()
        )));
        let mut stream = StreamClassifier::new(Arc::clone(model.as_ref().expect("loaded above")));
        let start = Instant::now();
        let t0 = recording.frames.first().map_or(0.0, |f| f.t);
        for frame in &recording.frames {
            let due = Duration::from_secs_f64((frame.t - t0).max(0.0));
            if let Some(wait) = due.checked_sub(start.elapsed()) {
                std::thread::sleep(wait);
            }
            if let Some(output) = stream.push(frame) {
                if !send(ChannelUpdate::GestureLive {
                    file: file.clone(),
                    output,
                }) {
                    return;
                }
            }
        }
        send(ChannelUpdate::GestureDone(file));
    }
}
