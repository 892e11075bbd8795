//! The microphone path's accuracy and latency on a manifest's recordings: every recording is
//! fed to the live decoder in 0.1 s chunks, followed by the end-pointer's 0.8 s of silence,
//! as `apprentice listen` would feed it, and the result is read once it has all been fed.
//! `apprentice speech-eval` measures the files' decoder; this measures the microphone's
//! (running cepstral mean, no flat-lexicon pass), in manifest order.
//!
//! ```sh
//! cargo run --release --example live_eval -- recordings/speech/tune.tsv
//! APPRENTICE_POCKETSPHINX_ARGS="-fwdflat yes" cargo run --release --example live_eval -- recordings/speech/tune.tsv
//! ```

use std::path::Path;
use std::time::Duration;

use anyhow::Context as _;
use apprentice::advice::Label;
use apprentice::speech::audio::read_wav;
use apprentice::speech::{
    manifest, Backend, BackendConfig, ConfidenceParams, Lexicon, SpeechChannel, SpeechError,
    Verdict,
};

fn main() -> anyhow::Result<()> {
    let manifest = std::env::args()
        .nth(1)
        .unwrap_or_else(|| "recordings/speech/tune.tsv".into());
    let items = manifest::read_manifest(Path::new(&manifest))?;
    // Decoder options to try, as `apprentice` takes them (the library reads no environment).
    let config = BackendConfig {
        pocketsphinx_args: std::env::var("APPRENTICE_POCKETSPHINX_ARGS")
            .map(|a| a.split_whitespace().map(str::to_string).collect())
            .unwrap_or_default(),
        ..BackendConfig::default()
    };
    let mut channel =
        SpeechChannel::with_config(Backend::Pocketsphinx, &config, Lexicon::bundled().clone())?;
    let (mut right, mut accepted, mut commands, mut rejected, mut unrelated) = (0, 0, 0, 0, 0);
    let mut finish = Vec::with_capacity(items.len());
    let mut empty = 0;
    // Per utterance: the class spoken and the domain search's verdict (with the spotted
    // check's evidence), for the sweep of θρ below.
    let mut evidence: Vec<(Option<Label>, Option<Verdict>)> = Vec::with_capacity(items.len());
    for item in &items {
        let audio = read_wav(&item.file).with_context(|| item.file.display().to_string())?;
        let mut samples: Vec<f32> = audio.samples.iter().map(|&s| s as f32 / 32768.0).collect();
        samples.extend(std::iter::repeat_n(0.0, 8_000));
        let mut live = channel.live(16_000)?;
        for chunk in samples.chunks(1_600) {
            live.push(chunk)?;
        }
        let t = std::time::Instant::now();
        // An empty result (no hypothesis) is no advice: a command missed, an unrelated
        // sentence rejected.
        let (label, advice) = match live.finish() {
            Ok((r, _)) => {
                evidence.push((item.label, r.verdict.as_deref().cloned()));
                (Some(r.label), r.accepted)
            }
            Err(SpeechError::Backend { .. }) => {
                evidence.push((item.label, None));
                empty += 1;
                (None, false)
            }
            Err(e) => return Err(e.into()),
        };
        finish.push(t.elapsed());
        match item.label {
            Some(l) => {
                commands += 1;
                right += usize::from(label == Some(l));
                accepted += usize::from(label == Some(l) && advice);
            }
            None => {
                unrelated += 1;
                rejected += usize::from(!advice);
            }
        }
    }
    finish.sort();
    let mean = finish.iter().sum::<Duration>() / finish.len().max(1) as u32;
    let max = finish.last().copied().unwrap_or_default();
    println!(
        "{manifest} (live decoder): right {right}/{commands}, right and accepted \
         {accepted}/{commands}, unrelated rejected {rejected}/{unrelated}, {empty} without \
         hypotheses; after the audio ended: mean {:.0} ms, max {:.0} ms",
        mean.as_secs_f64() * 1e3,
        max.as_secs_f64() * 1e3
    );
    // The verified confidence at other thresholds θρ (the spotted check's gates move with
    // it), from the same results, with the files' criterion: the share of commands right and
    // accepted plus the share of unrelated sentences rejected.
    println!(
        "θρ sweep (live decoders): θρ, commands right and accepted, unrelated rejected, criterion"
    );
    let defaults = ConfidenceParams::default();
    for k in -40..=40 {
        let theta = f64::from(k) * 0.25;
        let p = ConfidenceParams {
            ratio_threshold: theta,
            ..defaults
        };
        let (mut ok, mut rej) = (0, 0);
        for (label, verdict) in &evidence {
            let decided = verdict
                .as_ref()
                .and_then(|v| v.decision_under(&p))
                .filter(|(_, c)| *c >= p.min_confidence)
                .map(|(l, _)| l);
            match label {
                Some(l) => ok += usize::from(decided == Some(*l)),
                None => rej += usize::from(decided.is_none()),
            }
        }
        let criterion = ok as f64 / commands.max(1) as f64 + rej as f64 / unrelated.max(1) as f64;
        println!("{theta:6.2} {ok:4}/{commands} {rej:3}/{unrelated} {criterion:.3}");
    }
    Ok(())
}
