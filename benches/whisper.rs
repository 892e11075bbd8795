//! Latency target of `--asr whisper`: from the end of a 1.5 s command to its advice (the whole
//! utterance goes to the server when it ends: upload, decode, DOCKS and the 1-best rule)
//! ≤ 1.0 s with base and ≤ 0.5 s with tiny.en, on the server this program starts itself.
//! Needs the Whisper environment (`make whisper-install`, ~700 MB): without it, says so and
//! measures nothing. `cargo bench --bench whisper`.

use std::path::Path;
use std::time::Duration;

use criterion::{criterion_group, criterion_main, Criterion};

use apprentice::speech::audio::read_wav;
use apprentice::speech::whisper::WhisperModel;
use apprentice::speech::{Backend, BackendConfig, Lexicon, SpeechChannel};

/// A 1.53 s command ("drop", espeak-ng).
const COMMAND: &str = "recordings/speech/espeak-en-us/drop-1.wav";

fn whisper(c: &mut Criterion) {
    let audio = read_wav(&Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/..")).join(COMMAND))
        .expect("the recording");
    for model in [WhisperModel::TinyEn, WhisperModel::Base] {
        let config = BackendConfig {
            whisper_model: model,
            ..BackendConfig::default()
        };
        let mut ch =
            match SpeechChannel::with_config(Backend::Whisper, &config, Lexicon::bundled().clone())
            {
                Ok(ch) => ch,
                Err(e) => {
                    eprintln!("whisper {model}: skipped, no server: {e}");
                    continue;
                }
            };
        let mut group = c.benchmark_group("whisper");
        group
            .sample_size(10)
            .warm_up_time(Duration::from_secs(2))
            .measurement_time(Duration::from_secs(15));
        group.bench_function(format!("end_of_speech_to_advice_{model}"), |b| {
            b.iter(|| ch.recognize_audio(&audio).expect("the server answers"))
        });
        group.finish();
    }
}

criterion_group!(benches, whisper);
criterion_main!(benches);
