use super::*;
use rand::{Rng, SeedableRng};

/// A 440 Hz tone in the middle of white noise, as 16-bit samples.
fn noisy_tone(seconds: f64, snr_db: f64, seed: u64) -> (Vec<i16>, Vec<i16>) {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let n = (seconds * 16_000.0) as usize;
    let noise_rms = 3000.0 / 10f64.powf(snr_db / 20.0);
    let mut clean = vec![0i16; n];
    let mut noisy = vec![0i16; n];
    for i in 0..n {
        let on = i > n / 3 && i < 2 * n / 3;
        let s = if on {
            3000.0 * 2f64.sqrt() * (2.0 * std::f64::consts::PI * 440.0 * i as f64 / 16e3).sin()
        } else {
            0.0
        };
        let w: f64 = rng.random_range(-1.0..1.0) * noise_rms * 3f64.sqrt();
        clean[i] = s as i16;
        noisy[i] = (s + w).round() as i16;
    }
    (clean, noisy)
}

fn rms(x: &[i16]) -> f64 {
    (x.iter().map(|&s| (s as f64).powi(2)).sum::<f64>() / x.len().max(1) as f64).sqrt()
}

#[test]
fn the_exponential_integral_matches_known_values() {
    for (x, e1) in [
        (0.01, 4.037_929_576_538_1),
        (0.5, 0.559_773_594_776_16),
        (1.0, 0.219_383_934_395_52),
        (2.0, 0.048_900_510_708_06),
        (10.0, 4.156_968_929_685_3e-6),
    ] {
        let got = expint_e1(x);
        assert!(
            (got - e1).abs() < 1e-9 * e1.max(1.0),
            "E1({x}) = {got}, not {e1}"
        );
    }
}

#[test]
fn the_fast_gain_is_the_exact_one_once_floored() {
    let g_min = 10f32.powf(DenoiseParams::default().gain_floor_db / 20.0);
    for i in 0..=120 {
        let xi = 10f32.powf((i as f32 - 40.0) / 10.0); // −40 … +80 dB
        for j in 0..=120 {
            let gamma = 10f32.powf((j as f32 - 40.0) / 10.0);
            let wiener = xi / (1.0 + xi);
            assert_eq!(
                lsa_gain(wiener, gamma, g_min).max(g_min),
                lsa_gain_exact(wiener, gamma).max(g_min),
                "ξ {xi}, γ {gamma}"
            );
        }
    }
}

#[test]
fn noise_is_suppressed_and_the_tone_kept() {
    let (clean, noisy) = noisy_tone(3.0, 5.0, 1);
    let out = enhance(&noisy, &DenoiseParams::parse("floor=-30").unwrap());
    assert_eq!(out.len(), noisy.len());
    let n = noisy.len();
    let (quiet, tone) = (n / 6..n / 3 - FRAME, n / 3 + FRAME..2 * n / 3 - FRAME);
    // The noise alone drops by more than 10 dB…
    assert!(
        rms(&out[quiet.clone()]) < rms(&noisy[quiet.clone()]) / 3.0,
        "{} against {}",
        rms(&out[quiet.clone()]),
        rms(&noisy[quiet])
    );
    // …and the error against the clean tone shrinks.
    let err = |x: &[i16]| {
        let d: Vec<i16> = x[tone.clone()]
            .iter()
            .zip(&clean[tone.clone()])
            .map(|(a, b)| a.saturating_sub(*b))
            .collect();
        rms(&d)
    };
    assert!(
        err(&out) < 0.7 * err(&noisy),
        "{} against {}",
        err(&out),
        err(&noisy)
    );
    // The default's shallower floor still takes the noise down by more than 6 dB.
    let out = enhance(&noisy, &DenoiseParams::default());
    let quiet = n / 6..n / 3 - FRAME;
    assert!(rms(&out[quiet.clone()]) < rms(&noisy[quiet]) / 2.0);
}

/// A recogniser that keeps the samples it was given, whole or fed while spoken.
#[derive(Clone, Default)]
struct Heard(std::sync::Arc<std::sync::Mutex<Vec<i16>>>);

impl Recognizer for Heard {
    fn name(&self) -> &'static str {
        "heard"
    }
    fn recognize(&mut self, audio: &Audio) -> Result<Vec<Hypothesis>, SpeechError> {
        *self.0.lock().unwrap() = audio.samples.clone();
        Ok(vec![Hypothesis::new("go left", None)])
    }
    fn start_utterance(&mut self) -> Result<Option<Box<dyn Utterance>>, SpeechError> {
        self.0.lock().unwrap().clear();
        Ok(Some(Box::new(self.clone())))
    }
}

impl Utterance for Heard {
    fn feed(&mut self, samples: &[i16]) -> Result<(), SpeechError> {
        self.0.lock().unwrap().extend_from_slice(samples);
        Ok(())
    }
    fn partial(&mut self) -> Option<String> {
        None
    }
    fn finish(self: Box<Self>) -> Result<Decoded, SpeechError> {
        Ok(vec![Hypothesis::new("go left", None)].into())
    }
}

#[test]
fn the_decoder_hears_the_same_enhanced_audio_from_a_file_and_from_the_microphone() {
    let (_, noisy) = noisy_tone(1.5, 10.0, 4);
    let params = DenoiseParams::default();
    let heard = Heard::default();
    let mut r = Denoised::wrap(Box::new(heard.clone()), &params);
    r.recognize(&Audio {
        samples: noisy.clone(),
    })
    .unwrap();
    let whole = heard.0.lock().unwrap().clone();
    assert_eq!(whole, enhance(&noisy, &params));
    assert_ne!(whole, noisy);
    // The channel asks for the whole decoding (both searches): the same enhanced audio.
    heard.0.lock().unwrap().clear();
    r.decode(&Audio {
        samples: noisy.clone(),
    })
    .unwrap();
    assert_eq!(*heard.0.lock().unwrap(), whole);
    let mut u = r.start_utterance().unwrap().expect("incremental");
    for chunk in noisy.chunks(700) {
        u.feed(chunk).unwrap();
    }
    u.finish().unwrap();
    assert_eq!(*heard.0.lock().unwrap(), whole);
    // Off, the recogniser hears the audio as it came.
    let mut off = Denoised::wrap(
        Box::new(heard.clone()),
        &DenoiseParams::parse("off").unwrap(),
    );
    off.recognize(&Audio {
        samples: noisy.clone(),
    })
    .unwrap();
    assert_eq!(*heard.0.lock().unwrap(), noisy);
}

#[test]
fn off_or_at_unit_gain_the_audio_comes_back_unchanged() {
    let (_, noisy) = noisy_tone(1.0, 10.0, 2);
    // A gain floor of 0 dB passes every bin whole: analysis + synthesis alone.
    let p = DenoiseParams::parse("floor=0").unwrap();
    let out = enhance(&noisy, &p);
    let worst = out
        .iter()
        .zip(&noisy)
        .map(|(a, b)| (*a as i32 - *b as i32).abs())
        .max();
    assert!(worst <= Some(1), "{worst:?}");
}

#[test]
fn chunk_by_chunk_equals_the_whole_file() {
    let (_, noisy) = noisy_tone(2.0, 10.0, 3);
    let whole = enhance(&noisy, &DenoiseParams::default());
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(9);
    for _ in 0..5 {
        let mut e = Enhancer::new(DenoiseParams::default());
        let mut out = Vec::new();
        let mut at = 0;
        while at < noisy.len() {
            let n = rng.random_range(0..=1500).min(noisy.len() - at);
            e.push(&noisy[at..at + n], &mut out);
            assert!(out.len() <= at + n, "never ahead of the input");
            at += n;
        }
        e.finish(&mut out);
        assert_eq!(out, whole);
    }
    // Short and empty inputs keep their length too.
    for n in [0, 1, HOP - 1, HOP, FRAME + 3] {
        assert_eq!(enhance(&noisy[..n], &DenoiseParams::default()).len(), n);
    }
}

#[test]
fn settings_parse_over_the_defaults_and_bad_ones_are_named() {
    assert!(!DenoiseParams::parse("off").unwrap().enabled);
    let p = DenoiseParams::parse("rule=wiener, floor=-12").unwrap();
    assert_eq!(p.rule, GainRule::Wiener);
    assert_eq!(p.gain_floor_db, -12.0);
    assert_eq!(p.dd_alpha, DenoiseParams::default().dd_alpha);
    for (text, says) in [
        ("loud", "not off, on"),
        ("rule=magic", "unknown gain rule"),
        ("floor=x", "floor=x: not a number"),
        ("dd=1.5", "must be in [0, 1)"),
        ("init=0", "1 to 1000"),
        ("trim=1", "unknown setting"),
        ("colour=blue", "unknown setting"),
    ] {
        let e = DenoiseParams::parse(text).unwrap_err();
        assert!(e.contains(says), "{text}: {e}");
    }
}
