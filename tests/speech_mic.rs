//! Captures from a virtual microphone: a PulseAudio null sink (started by
//! `scripts/virtual-mic`), a recording played into it, its monitor captured through cpal as the
//! default input device, and the command recognised by PocketSphinx and DOCKS.

use std::path::Path;
use std::process::Command;
use std::time::Duration;

use apprentice::advice::Label;
use apprentice::speech::mic::{capture_utterance, CaptureOptions};
use apprentice::speech::{Backend, SpeechChannel};

#[test]
fn a_command_played_into_the_virtual_microphone_is_recognised() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let status = Command::new(root.join("scripts/virtual-mic"))
        .arg("start")
        .status()
        .expect("run scripts/virtual-mic");
    assert!(
        status.success(),
        "scripts/virtual-mic start failed (is pulseaudio installed?)"
    );
    // Load the model first: capture must be running when the recording plays.
    let mut channel = SpeechChannel::new(Backend::Pocketsphinx).expect("PocketSphinx loads");
    let wav = root.join("recordings/speech/festival-kal/go_right-1.wav");
    let player = std::thread::spawn(move || {
        std::thread::sleep(Duration::from_millis(1500));
        Command::new("paplay")
            .args(["-d", "apprentice_mic"])
            .arg(&wav)
            .status()
            .expect("run paplay")
    });
    let options = CaptureOptions {
        max_seconds: 10.0,
        ..CaptureOptions::default()
    };
    let audio = capture_utterance(&options).expect("capture from the virtual microphone");
    assert!(player.join().unwrap().success());
    assert!(
        audio.seconds() > 0.8 && audio.seconds() < 6.0,
        "{} s",
        audio.seconds()
    );
    let r = channel.recognize_audio(&audio).expect("recognised");
    assert_eq!(r.label, Label::GoRight, "{:?}", r.nbest);
    assert!(r.confidence.value() > 0.5, "{}", r.confidence);
}
