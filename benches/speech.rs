//! Speed targets of the speech channel (issue: DOCKS on a 10-best list ≤ 50 µs; offline
//! decode plus DOCKS of a 1-second command ≤ 0.5 s once the model is loaded).

use std::path::Path;

use criterion::{black_box, criterion_group, criterion_main, Criterion};

use apprentice::speech::audio::read_wav;
use apprentice::speech::{Backend, Docks, Lexicon, SpeechChannel};

/// A realistic 10-best list (PocketSphinx's, for "move to the left" with noise).
const TEN_BEST: [&str; 10] = [
    "move to the left",
    "moved to the left",
    "i moved to the left",
    "move to the left eye",
    "move to the west",
    "move to the left i",
    "note to the left",
    "i move to the left",
    "moved to the left eye",
    "move to the left or",
];

fn docks(c: &mut Criterion) {
    let lexicon = Lexicon::bundled();
    let docks = Docks::new(lexicon);
    c.bench_function("docks_10best_text", |b| {
        b.iter(|| docks.match_texts(lexicon, black_box(&TEN_BEST)))
    });
    let phones: Vec<_> = TEN_BEST.iter().map(|t| lexicon.phonemes(t)).collect();
    c.bench_function("docks_10best_phonemes", |b| {
        b.iter(|| docks.best_match(black_box(&TEN_BEST), black_box(&phones)))
    });
}

fn decode(c: &mut Criterion) {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    // "get": 0.83 s of speech in 1.33 s of audio (0.25 s of silence either side), so the
    // figure is, if anything, pessimistic for a 1-second command.
    let audio =
        read_wav(&root.join("recordings/speech/festival-kal/get-1.wav")).expect("recording");
    let mut channel = SpeechChannel::new(Backend::Pocketsphinx).expect("PocketSphinx loads");
    let mut group = c.benchmark_group("decode");
    group.sample_size(10);
    group.bench_function("pocketsphinx_docks_1s", |b| {
        b.iter(|| {
            channel
                .recognize_audio(black_box(&audio))
                .expect("recognised")
        })
    });
    group.finish();
}

criterion_group!(benches, docks, decode);
criterion_main!(benches);
