//! Captures from a virtual microphone: a PulseAudio null sink (started by
//! `scripts/virtual-mic`), a recording played into it, its monitor captured through cpal as the
//! default input device, and the command recognised by PocketSphinx and DOCKS.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::thread::JoinHandle;
use std::time::Duration;

use apprentice::advice::Label;
use apprentice::speech::mic::{
    capture_push_to_talk, capture_utterance, listen_live, CaptureOptions,
};
use apprentice::speech::{Backend, SpeechChannel};

/// One virtual microphone for the whole test binary: its tests take turns.
static MIC: std::sync::Mutex<()> = std::sync::Mutex::new(());

fn start_virtual_mic() -> &'static Path {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let status = Command::new(root.join("scripts/virtual-mic"))
        .arg("start")
        .status()
        .expect("run scripts/virtual-mic");
    assert!(
        status.success(),
        "scripts/virtual-mic start failed (is pulseaudio installed?)"
    );
    root
}

/// Plays a recording into the virtual microphone after a delay.
fn play_later(wav: PathBuf, delay_ms: u64) -> JoinHandle<bool> {
    std::thread::spawn(move || {
        std::thread::sleep(Duration::from_millis(delay_ms));
        Command::new("paplay")
            .args(["-d", "apprentice_mic"])
            .arg(&wav)
            .status()
            .expect("run paplay")
            .success()
    })
}

#[test]
fn a_command_played_into_the_virtual_microphone_is_recognised() {
    let _turn = MIC.lock().unwrap_or_else(|e| e.into_inner());
    let root = start_virtual_mic();
    // Load the model first: capture must be running when the recording plays.
    let mut channel = SpeechChannel::new(Backend::Pocketsphinx).expect("PocketSphinx loads");
    let player = play_later(
        root.join("recordings/speech/festival-kal/go_right-1.wav"),
        1500,
    );
    let options = CaptureOptions {
        max_seconds: 10.0,
        ..CaptureOptions::default()
    };
    let audio = capture_utterance(&options).expect("capture from the virtual microphone");
    assert!(player.join().unwrap());
    // End-pointing cut the utterance: not the 10 s maximum.
    assert!(
        audio.seconds() > 0.8 && audio.seconds() < 6.0,
        "{} s",
        audio.seconds()
    );
    let r = channel.recognize_audio(&audio).expect("recognised");
    assert_eq!(r.label, Label::GO_RIGHT, "{:?}", r.nbest);
    assert!(r.confidence.value() > 0.5, "{}", r.confidence);
}

#[test]
fn push_to_talk_records_until_the_stop_signal() {
    let _turn = MIC.lock().unwrap_or_else(|e| e.into_inner());
    let root = start_virtual_mic();
    let mut channel = SpeechChannel::new(Backend::Pocketsphinx).expect("PocketSphinx loads");
    let player = play_later(root.join("recordings/speech/festival-ked/drop-1.wav"), 1000);
    let (stop_tx, stop_rx) = crossbeam_channel::bounded(1);
    let stopper = std::thread::spawn(move || {
        std::thread::sleep(Duration::from_millis(6000));
        stop_tx.send(()).expect("the capture is listening");
    });
    let options = CaptureOptions {
        max_seconds: 30.0,
        ..CaptureOptions::default()
    };
    let started = std::time::Instant::now();
    let audio = capture_push_to_talk(&options, &stop_rx).expect("capture");
    let took = started.elapsed().as_secs_f64();
    stopper.join().unwrap();
    assert!(player.join().unwrap());
    // Stopped by the signal after 6 s (the stream starts with some latency), not at 30 s.
    assert!((5.5..12.0).contains(&took), "{took} s");
    assert!(
        audio.seconds() > 2.0 && audio.seconds() <= took + 0.5,
        "{} s",
        audio.seconds()
    );
    let r = channel.recognize_audio(&audio).expect("recognised");
    assert_eq!(r.label, Label::DROP, "{:?}", r.nbest);
}

#[test]
fn live_recognition_shows_partial_hypotheses_and_is_ready_as_speech_ends() {
    let _turn = MIC.lock().unwrap_or_else(|e| e.into_inner());
    let root = start_virtual_mic();
    let mut channel = SpeechChannel::new(Backend::Pocketsphinx).expect("PocketSphinx loads");
    // The microphone's own decoder loads on first use, while capture already runs (the
    // audio waits in the queue), before the recording plays.
    let player = play_later(
        root.join("recordings/speech/festival-kal/go_left-2.wav"),
        2500,
    );
    let options = CaptureOptions {
        max_seconds: 10.0,
        ..CaptureOptions::default()
    };
    let mut partials = Vec::new();
    let outcome = listen_live(&options, &mut channel, None, |p| {
        partials.push(p.to_string())
    })
    .expect("live recognition from the virtual microphone");
    assert!(player.join().unwrap());
    let r = &outcome.result;
    assert_eq!(r.label, Label::GO_LEFT, "{:?}", r.nbest);
    assert!(r.accepted, "{r:?}");
    // The decoder heard the words while they were spoken, not only at the end.
    assert!(!partials.is_empty(), "no partial hypothesis");
    assert!(
        outcome.audio.seconds() > 0.8 && outcome.audio.seconds() < 6.0,
        "{} s",
        outcome.audio.seconds()
    );
    // The target is 250 ms (measured by `cargo bench --bench speech`, live/finish); the bound
    // here is generous so that a loaded machine does not fail the test, and still far below
    // the ≈ 0.4 s that decoding the whole utterance after the stop takes.
    let ms = outcome.latency.as_secs_f64() * 1000.0;
    assert!(ms < 1000.0, "result {ms:.0} ms after the end of speech");
    eprintln!("live: result {ms:.0} ms after the end of speech; partials {partials:?}");
}
