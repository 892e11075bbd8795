//! Speed targets of the speech channel: DOCKS over the expanded templates for a 10-best list
//! ≤ 100 µs; loading the templates ≤ 50 ms; offline decode plus DOCKS of a 1-second command
//! ≤ 0.5 s once the model is loaded; the result ≤ 250 ms after the end of speech when the
//! decoder was fed while the trainer spoke; the speech enhancer ≪ 10 ms per second of audio;
//! the heard-word-for-word rule ≤ 20 µs added to a 10-best match.

use std::path::Path;

use criterion::{black_box, criterion_group, criterion_main, Criterion};

use apprentice::speech::audio::read_wav;
use apprentice::speech::{
    Backend, ConfidenceParams, Decoded, Docks, DomainDecode, Heard, Hypothesis, Lexicon,
    OneBestParams, SpeechChannel,
};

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
    // The product's 1-best matching (spotting costs): the same 10-best list under them, and
    // what the 1-best rule does for one text (phonemes and the match).
    let spotting = OneBestParams::default().matching;
    c.bench_function("docks_10best_spotting", |b| {
        b.iter(|| docks.analyse_with(&spotting.costs, black_box(&TEN_BEST), black_box(&phones)))
    });
    let whisper = Hypothesis::new("Could you head over to the left now?", None);
    c.bench_function("docks_1best_spotting", |b| {
        b.iter(|| {
            let h = black_box(&whisper);
            spotting.evidence(&docks, h, &lexicon.phonemes(&h.text))
        })
    });
}

/// The product's whole matching of one decoded utterance after the decoders are done: the
/// 10-best list through DOCKS (the paper's γA), again under the N-best rule's costs, its
/// 1-best spotted, and the verified rule's verdict with the second evidence.
fn channel_match(c: &mut Criterion) {
    let channel = SpeechChannel::with_recognizer(
        Box::new(apprentice::speech::replay::Replay),
        Lexicon::bundled().clone(),
    );
    let nbest: Vec<Hypothesis> = TEN_BEST
        .iter()
        .enumerate()
        .map(|(k, t)| Hypothesis::new(*t, Some(-26_000.0 - 150.0 * k as f64)))
        .collect();
    let domain = DomainDecode {
        nbest: vec![
            Hypothesis::new("move to the left", Some(-25_000.0)),
            Hypothesis::new("move to the right", Some(-25_600.0)),
        ],
        acoustic: -19_800.0,
        frames: 130,
        open_acoustic: -20_000.0,
        open_frames: 130,
    };
    c.bench_function("channel_match_10best_verified", |b| {
        b.iter(|| {
            let decoded = Decoded {
                nbest: nbest.clone(),
                domain: Some(domain.clone()),
            };
            channel.match_decoded(black_box(decoded))
        })
    });
    // The same match without the heard-word-for-word rule: the difference is what it adds.
    let unheard = SpeechChannel::with_recognizer(
        Box::new(apprentice::speech::replay::Replay),
        Lexicon::bundled().clone(),
    )
    .with_params(ConfidenceParams {
        heard_word_for_word: None,
        ..ConfidenceParams::default()
    });
    c.bench_function("channel_match_10best_verified_unheard", |b| {
        b.iter(|| {
            let decoded = Decoded {
                nbest: nbest.clone(),
                domain: Some(domain.clone()),
            };
            unheard.match_decoded(black_box(decoded))
        })
    });
    // The rule's look-up over all ten hypotheses (the product reads the first), for a list
    // none of which is a sentence: every span between fillers is tried.
    let heard = Heard::new(Lexicon::bundled());
    let unrelated: Vec<String> = TEN_BEST
        .iter()
        .map(|t| format!("um so okay {t} over there now please"))
        .collect();
    c.bench_function("heard_10best_none", |b| {
        b.iter(|| {
            black_box(&unrelated)
                .iter()
                .filter_map(|t| heard.sentence(t))
                .count()
        })
    });
}

fn decode(c: &mut Criterion) {
    let root = Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/.."));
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

/// What is left once the trainer stops speaking: the audio was fed to the decoder while it
/// was spoken (not timed), then the decoder's last pass, the N-best list and DOCKS (timed).
fn live(c: &mut Criterion) {
    let root = Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/.."));
    let audio =
        read_wav(&root.join("recordings/speech/festival-kal/get-1.wav")).expect("recording");
    // The end-pointer's 0.8 s of silence after speech is part of what the decoder hears.
    let mut samples: Vec<f32> = audio.samples.iter().map(|&s| s as f32 / 32768.0).collect();
    samples.extend(std::iter::repeat_n(0.0, 8_000));
    let mut channel = SpeechChannel::new(Backend::Pocketsphinx).expect("PocketSphinx loads");
    let mut group = c.benchmark_group("live");
    group.sample_size(10);
    group.bench_function("finish_after_speech_1s", |b| {
        b.iter_custom(|iters| {
            let mut total = std::time::Duration::ZERO;
            for _ in 0..iters {
                let mut live = channel.live(16_000).expect("live utterance");
                for chunk in samples.chunks(1_600) {
                    live.push(chunk).expect("fed");
                }
                let t = std::time::Instant::now();
                black_box(live.finish().expect("recognised"));
                total += t.elapsed();
            }
            total
        })
    });
    group.finish();
}

/// The speech enhancer in front of the decoder, on one second of a recording in white noise at
/// 10 dB SNR: whole, and fed in 20 ms chunks as the microphone path does (≪ 10 ms a second).
fn denoise(c: &mut Criterion) {
    use apprentice::speech::denoise::{enhance, DenoiseParams, Enhancer};
    let root = Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/.."));
    let audio = read_wav(&root.join("recordings/speech/tune/festival-kal/go_right-2-white10.wav"))
        .expect("recording");
    let second: Vec<i16> = audio.samples.iter().copied().cycle().take(16_000).collect();
    let params = DenoiseParams::default();
    let mut group = c.benchmark_group("denoise");
    group.bench_function("enhance_1s", |b| {
        b.iter(|| enhance(black_box(&second), &params))
    });
    group.bench_function("stream_1s_in_20ms_chunks", |b| {
        let mut out = Vec::with_capacity(16_000);
        b.iter(|| {
            let mut e = Enhancer::new(params.clone());
            out.clear();
            for chunk in second.chunks(320) {
                e.push(black_box(chunk), &mut out);
            }
            e.finish(&mut out);
            out.len()
        })
    });
    group.finish();
}

/// Loading the bundled sentence templates: parsing, expansion, phonemes (≤ 50 ms).
fn load(c: &mut Criterion) {
    use apprentice::speech::lexicon::{parse_commands, BUNDLED_COMMANDS};
    Lexicon::bundled(); // the dictionary is parsed once per process, before
    c.bench_function("templates_load", |b| {
        b.iter(|| {
            let commands = parse_commands(black_box(BUNDLED_COMMANDS), Path::new("s.txt"))
                .expect("bundled templates");
            let lex = Lexicon::with_commands(commands, Path::new("s.txt"));
            Docks::new(black_box(&lex)).len()
        })
    });
}

criterion_group!(benches, docks, channel_match, load, denoise, decode, live);
criterion_main!(benches);
