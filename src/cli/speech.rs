//! `apprentice recognize`, `listen` and `speech-eval`: the speech channel from the command line.

use std::path::{Path, PathBuf};

use anyhow::Context;

use super::params::RecogniserArgs;
use apprentice::lab;
use apprentice::lab::pair::{params_text as pair_params_text, parse_params as parse_pair_params};
use apprentice::lab::roc::{self, Which};
use apprentice::lab::speech_eval::{evaluate, Report, REJECT_BELOW};
use apprentice::lab::sweeps::{
    sweep_matching, sweep_nbest_costs, sweep_one_best, sweep_verified, OneBestPoint, VerifiedPoint,
};
use apprentice::lab::transcripts::Transcripts;
use apprentice::speech::lexicon::Lexicon;
use apprentice::speech::manifest::{read_manifest, DEFAULT_MANIFEST};
use apprentice::speech::recognizer::timeout_from;
use apprentice::speech::replay::{sidecar_path, write_sidecar, Sidecar};
use apprentice::speech::{
    mic, Backend, BackendConfig, ConfidenceParams, ConfidenceRule, Costs, Matching, NbestAgreement,
    OneBestAgreement, OneBestParams, PairParams, SpeechChannel, SpeechResult, VerifiedAgreement,
};

fn lexicon(sentences: Option<&Path>) -> anyhow::Result<Lexicon> {
    Ok(match sentences {
        Some(p) => Lexicon::from_commands_file(p)?,
        None => Lexicon::bundled().clone(),
    })
}

/// The recognisers' configuration from the environment: `APPRENTICE_GOOGLE_ENDPOINT`,
/// `APPRENTICE_GOOGLE_API_KEY` (or `GOOGLE_API_KEY`), `APPRENTICE_OPENAI_BASE_URL`,
/// `APPRENTICE_OPENAI_API_KEY` (or `OPENAI_API_KEY`), `APPRENTICE_OPENAI_MODEL`,
/// `APPRENTICE_SPEECH_LANGUAGE`, `APPRENTICE_SPEECH_TIMEOUT` (seconds),
/// `APPRENTICE_POCKETSPHINX_MODEL`, `APPRENTICE_POCKETSPHINX_LOG`,
/// `APPRENTICE_POCKETSPHINX_ARGS` (space-separated decoder options), `APPRENTICE_DENOISE`,
/// `APPRENTICE_WHISPER_SERVER` (the command `--asr whisper` starts instead of
/// scripts/whisper-server), `APPRENTICE_WHISPER_START_TIMEOUT` (seconds).
/// A timeout that is not usable as given is said on stderr.
pub fn backend_config() -> BackendConfig {
    let var = |names: &[&str]| {
        names
            .iter()
            .find_map(|n| std::env::var(n).ok().filter(|v| !v.trim().is_empty()))
    };
    BackendConfig {
        google_endpoint: var(&["APPRENTICE_GOOGLE_ENDPOINT"]),
        google_api_key: var(&["APPRENTICE_GOOGLE_API_KEY"]),
        google_generic_key: var(&["GOOGLE_API_KEY"]),
        openai_base_url: var(&["APPRENTICE_OPENAI_BASE_URL"]),
        openai_api_key: var(&["APPRENTICE_OPENAI_API_KEY"]),
        openai_generic_key: var(&["OPENAI_API_KEY"]),
        openai_model: var(&["APPRENTICE_OPENAI_MODEL"]),
        language: var(&["APPRENTICE_SPEECH_LANGUAGE"]),
        timeout: seconds("APPRENTICE_SPEECH_TIMEOUT"),
        pocketsphinx_model: var(&["APPRENTICE_POCKETSPHINX_MODEL"]).map(Into::into),
        pocketsphinx_log: var(&["APPRENTICE_POCKETSPHINX_LOG"]).map(Into::into),
        pocketsphinx_args: var(&["APPRENTICE_POCKETSPHINX_ARGS"])
            .map(|a| a.split_whitespace().map(str::to_string).collect())
            .unwrap_or_default(),
        denoise: var(&["APPRENTICE_DENOISE"]),
        hint: Default::default(),
        whisper_model: Default::default(),
        whisper_server: var(&["APPRENTICE_WHISPER_SERVER"]).map(Into::into),
        whisper_start_timeout: seconds("APPRENTICE_WHISPER_START_TIMEOUT"),
    }
}

/// A duration in seconds from the environment variable `name`, if set; a value not usable as
/// given is said on stderr.
fn seconds(name: &str) -> Option<std::time::Duration> {
    let v = std::env::var(name).ok().filter(|v| !v.trim().is_empty())?;
    let (timeout, note) = timeout_from(&v);
    if let Some(note) = note {
        eprintln!("apprentice: {name}={v}: {note}");
    }
    Some(timeout)
}

fn channel(
    asr: Backend,
    recogniser: &RecogniserArgs,
    sentences: Option<&Path>,
    rule: ConfidenceRule,
) -> anyhow::Result<SpeechChannel> {
    let ch = SpeechChannel::with_config(asr, &recogniser.config()?, lexicon(sentences)?)
        .with_context(|| format!("cannot start the {asr} recogniser"))?;
    Ok(ch.with_rule(rule))
}

/// Recognise WAV files: N-best, matched sentence, label and confidence.
#[derive(Debug, clap::Args)]
pub struct RecognizeArgs {
    /// WAV files (any format hound reads).
    #[arg(required = true)]
    pub files: Vec<PathBuf>,
    /// Recogniser.
    #[arg(long, value_enum, default_value_t = Backend::Pocketsphinx)]
    pub asr: Backend,
    #[command(flatten)]
    pub recogniser: RecogniserArgs,
    /// One JSON object per file per line.
    #[arg(long)]
    pub json: bool,
    /// Also write each file's N-best list next to it as NAME.nbest.json (for `--asr replay`).
    #[arg(long)]
    pub save_nbest: bool,
    /// Sentence templates (`label: template` a line, lexicon/README.md) instead of the bundled
    /// lexicon/sentences.txt.
    #[arg(long, visible_alias = "commands")]
    pub sentences: Option<PathBuf>,
    /// Confidence: the verified one (rejects unrelated speech; the product's), the N-best one, or
    /// the paper's γA.
    #[arg(long, value_enum, default_value_t = ConfidenceRule::default())]
    pub confidence: ConfidenceRule,
}

fn print_result(r: &SpeechResult, json: bool) -> anyhow::Result<()> {
    if json {
        outln!("{}", serde_json::to_string(r)?);
        return Ok(());
    }
    if let Some(f) = &r.file {
        outln!("{}", f.display());
    }
    for (i, h) in r.nbest.iter().enumerate() {
        let score = h.score.map(|s| format!(" ({s})")).unwrap_or_default();
        let mark = if h.text == r.hypothesis { "*" } else { " " };
        outln!("  {mark}{:>2}. {}{score}", i + 1, h.text);
    }
    outln!(
        "  matched {:?} (distance {}): paper {} γA {}",
        r.sentence,
        r.distance,
        r.paper_label,
        r.paper_confidence
    );
    // What decided the label, in the screen's words: the rule and its evidence (the grammar
    // sentence and ρ, the 1-best γ and margin, a sentence heard word for word, two
    // recognisers' decisions).
    let evidence = apprentice::evidence::SpeechEvidence::from(r);
    match &r.heard {
        Some(h) => outln!(
            "  decided by the sentence heard word for word, {:?} (the rule's evidence: {})",
            h.sentence,
            evidence.decision()
        ),
        None => outln!("  decided by {}", evidence.decision()),
    }
    for line in evidence.pair_lines() {
        outln!("  {line}");
    }
    let verdict = if r.accepted {
        "accepted"
    } else {
        "rejected: no advice"
    };
    outln!("  -> {} confidence {}: {verdict}", r.label, r.confidence);
    Ok(())
}

pub fn recognize(args: RecognizeArgs) -> anyhow::Result<()> {
    if args.save_nbest && args.asr == Backend::Replay {
        anyhow::bail!("--save-nbest with --asr replay would only copy each sidecar onto itself");
    }
    let mut ch = channel(
        args.asr,
        &args.recogniser,
        args.sentences.as_deref(),
        args.confidence,
    )?;
    let mut failed = Vec::new();
    for file in &args.files {
        let outcome = (|| -> anyhow::Result<()> {
            if args.save_nbest {
                let decoded = ch.decode_wav(file)?;
                let sidecar = Sidecar::new(ch.backend_name(), decoded.clone());
                write_sidecar(file, &sidecar)
                    .with_context(|| format!("cannot write {}", sidecar_path(file).display()))?;
                let mut r = ch.match_decoded(decoded)?;
                r.file = Some(file.clone());
                print_result(&r, args.json)
            } else {
                let r = ch.recognize_wav(file)?;
                print_result(&r, args.json)
            }
        })();
        if let Err(e) = outcome {
            // One bad utterance does not stop the others; the exit status tells. Bad input
            // already names the file.
            let e = if apprentice::error::is_input_error(&e) {
                e
            } else {
                e.context(format!("{}", file.display()))
            };
            if args.files.len() > 1 {
                eprintln!("apprentice: {}", apprentice::error::report(&e));
            }
            failed.push(e);
        }
    }
    let n = failed.len();
    match failed.into_iter().next() {
        Some(e) if args.files.len() == 1 => Err(e),
        Some(e) => Err(e.context(format!(
            "{n} of {} files could not be recognised; the first",
            args.files.len()
        ))),
        None => Ok(()),
    }
}

/// Capture one utterance from the default input device.
#[derive(Debug, clap::Args)]
pub struct ListenArgs {
    /// Recogniser.
    #[arg(long, value_enum, default_value_t = Backend::Pocketsphinx)]
    pub asr: Backend,
    #[command(flatten)]
    pub recogniser: RecogniserArgs,
    /// Push-to-talk: press Enter to start and Enter again to stop (else energy end-pointing).
    #[arg(long)]
    pub push_to_talk: bool,
    /// Longest utterance, in seconds.
    #[arg(long, default_value_t = mic::CaptureOptions::default().max_seconds)]
    pub max_seconds: f64,
    /// Silence that ends the utterance once speech began, in seconds.
    #[arg(long, default_value_t = mic::CaptureOptions::default().silence_seconds)]
    pub silence_seconds: f64,
    /// Where to save the captured utterance (16 kHz mono WAV).
    #[arg(long, default_value = "utterance.wav")]
    pub save: PathBuf,
    /// Print the result as one JSON object.
    #[arg(long)]
    pub json: bool,
    /// Confidence: the verified one (rejects unrelated speech; the product's), the N-best one, or
    /// the paper's γA.
    #[arg(long, value_enum, default_value_t = ConfidenceRule::default())]
    pub confidence: ConfidenceRule,
}

pub fn listen(args: ListenArgs) -> anyhow::Result<()> {
    if args.asr == Backend::Replay {
        anyhow::bail!("--asr replay works on recordings with sidecars; use `apprentice recognize`");
    }
    let mut ch = channel(args.asr, &args.recogniser, None, args.confidence)?;
    let options = mic::CaptureOptions {
        max_seconds: args.max_seconds,
        silence_seconds: args.silence_seconds,
        ..mic::CaptureOptions::default()
    };
    let partial = |p: &str| eprintln!("  … {p}");
    let outcome = if args.push_to_talk {
        eprintln!("press Enter to start speaking, Enter again to stop");
        let mut line = String::new();
        std::io::stdin().read_line(&mut line)?;
        eprintln!("recording… press Enter to stop");
        mic::listen_live(&options, &mut ch, Some(&mic::enter_pressed()), partial)
    } else {
        eprintln!("listening… speak now; silence ends the utterance");
        mic::listen_live(&options, &mut ch, None, partial)
    }?;
    let audio = &outcome.audio;
    audio
        .save_wav(&args.save)
        .with_context(|| format!("cannot save {}", args.save.display()))?;
    eprintln!(
        "saved {:.1} s to {}; result {:.0} ms after the end of speech",
        audio.seconds(),
        args.save.display(),
        outcome.latency.as_secs_f64() * 1000.0
    );
    let mut r = outcome.result;
    r.file = Some(args.save.clone());
    print_result(&r, args.json)
}

/// Evaluate the speech channel over the recordings.
#[derive(Debug, clap::Args)]
pub struct SpeechEvalArgs {
    /// Recogniser; `replay` uses the committed N-best sidecars (made by pocketsphinx).
    #[arg(long, value_enum, default_value_t = Backend::Replay)]
    pub asr: Backend,
    #[command(flatten)]
    pub recogniser: RecogniserArgs,
    /// The recordings' manifest (`file speaker label text`, tab-separated).
    #[arg(long, default_value = DEFAULT_MANIFEST)]
    pub manifest: PathBuf,
    /// Only speakers whose name contains this.
    #[arg(long)]
    pub speaker: Option<String>,
    /// Print the report as JSON.
    #[arg(long)]
    pub json: bool,
    /// Sentence templates instead of the bundled lexicon/sentences.txt.
    #[arg(long, visible_alias = "commands")]
    pub sentences: Option<PathBuf>,
    /// The confidence of the confusion matrix and the counts (both are on the curve).
    #[arg(long, value_enum, default_value_t = ConfidenceRule::default())]
    pub confidence: ConfidenceRule,
    /// Look only at the first hypothesis of every N-best list and not at the domain search
    /// (a 1-best recogniser's view).
    #[arg(long)]
    pub one_best: bool,
    /// The N-best confidence's acceptance threshold.
    #[arg(long, default_value_t = ConfidenceParams::default().min_confidence)]
    pub accept: f64,
    /// The N-best confidence's temperature T (recogniser score units).
    #[arg(long, default_value_t = ConfidenceParams::default().temperature)]
    pub temperature: f64,
    /// The verified confidence's θρ: the per-frame log-likelihood ratio where it is ½.
    #[arg(long, default_value_t = ConfidenceParams::default().ratio_threshold, allow_negative_numbers = true)]
    pub ratio_threshold: f64,
    /// Also draw accuracy against rejection over the threshold, both confidences, as a PNG.
    #[arg(long)]
    pub roc: Option<PathBuf>,
    /// Replay a 1-best recogniser's stored transcripts (`recordings/speech/whisper/MODEL.tsv`)
    /// instead of running `--asr`: the same figures without the server.
    #[arg(long, conflicts_with = "save_transcripts")]
    pub transcripts: Option<PathBuf>,
    /// Decide with two recognisers, as `--asr pocketsphinx+whisper` does: `--asr` the first
    /// (`replay`: the PocketSphinx sidecars) and these stored Whisper transcripts the second;
    /// prints each alone, the pair and the oracle bound.
    #[arg(long, conflicts_with_all = ["transcripts", "save_transcripts"])]
    pub with_transcripts: Option<PathBuf>,
    /// The two-recogniser decision's thresholds, FIRST_ALONE:SECOND_ALONE:CONFLICT:AGREE_FLOOR
    /// (each a number in [0, 1] or `off`; see docs/speech.md).
    #[arg(long, default_value_t = pair_params_text(&PairParams::default()), value_parser = parse_pair)]
    pub pair: String,
    /// Also sweep the two-recogniser decision's thresholds over these results and print the
    /// best (how its defaults were chosen, on the tuning sets).
    #[arg(long)]
    pub sweep_pair: bool,
    /// The 1-best rule's thresholds (used for a single hypothesis, e.g. a Whisper server's):
    /// γ of the best class at least…
    #[arg(long, default_value_t = OneBestParams::default().min_gamma)]
    pub min_gamma: f64,
    /// …its margin over the second-best class's γ at least…
    #[arg(long, default_value_t = OneBestParams::default().min_margin)]
    pub min_margin: f64,
    /// …the recogniser's avg_logprob at least (no gate unless given)…
    #[arg(long, allow_negative_numbers = true)]
    pub min_logprob: Option<f64>,
    /// …and its no_speech_prob at most (no gate unless given).
    #[arg(long)]
    pub max_no_speech: Option<f64>,
    /// The 1-best rule's matching: a phoneme of the text that the sentence lacks costs this
    /// many quarters of a substitution inside the sentence's span (4 with `--outside-cost 4`:
    /// the paper's Levenshtein matching)…
    #[arg(long, default_value_t = OneBestParams::default().matching.quarters().0,
          value_parser = clap::value_parser!(u8).range(1..=4))]
    pub insertion_cost: u8,
    /// …and before or after the span (at most the insertion cost).
    #[arg(long, default_value_t = OneBestParams::default().matching.quarters().1,
          value_parser = clap::value_parser!(u8).range(0..=4))]
    pub outside_cost: u8,
    /// Also sweep the 1-best rule's thresholds over these results and print the best settings
    /// (how its defaults were chosen, on the tuning set).
    #[arg(long)]
    pub sweep_one_best: bool,
    /// Also sweep the 1-best rule's matchings (costs) with its γ and margin
    /// thresholds and print the best (how the product's matching was chosen, on the tuning
    /// set).
    #[arg(long)]
    pub sweep_matching: bool,
    /// The verified rule's agreement gate, `D:G:M` (the free 1-best of the grammar's class
    /// accepted by the 1-best rule at γ ≥ G and margin ≥ M, with ρ ≥ θρ − D; D may be `inf`),
    /// or `off`.
    #[arg(long, default_value_t = gate_text(ConfidenceParams::default().agreement.agree))]
    pub agree: String,
    /// The verified rule's N-best agreement gate, `D:C` (the N-best rule's label the
    /// grammar's with c(λ) ≥ C, ρ ≥ θρ − D; D may be `inf`), or `off`.
    #[arg(long, default_value_t = nbest_gate_text(ConfidenceParams::default().agreement.nbest_agree))]
    pub nbest_agree: String,
    /// The N-best rule's costs, in quarters of a substitution: an extra phoneme of a
    /// hypothesis inside the sentence's span (4 and `--nbest-outside-cost 4`: Levenshtein)…
    #[arg(long, default_value_t = Matching { costs: ConfidenceParams::default().nbest_costs }.quarters().0,
          value_parser = clap::value_parser!(u8).range(1..=4))]
    pub nbest_insertion_cost: u8,
    /// …and outside it.
    #[arg(long, default_value_t = Matching { costs: ConfidenceParams::default().nbest_costs }.quarters().1,
          value_parser = clap::value_parser!(u8).range(0..=4))]
    pub nbest_outside_cost: u8,
    /// Also sweep the verified rule's θρ and spotted check over these results and print the
    /// best (how the product's were chosen, on the whole tuning set).
    #[arg(long)]
    pub sweep_verified: bool,
    /// Also sweep the N-best rule's costs and print them best first.
    #[arg(long)]
    pub sweep_nbest_costs: bool,
    /// How many of a list's first hypotheses the heard-word-for-word rule reads (a command
    /// sentence heard word for word, fillers around it aside, is taken), or `off`.
    #[arg(long, default_value_t = heard_text(ConfidenceParams::default().heard_word_for_word),
          value_parser = parse_heard)]
    pub heard: String,
    /// Also store every recording's 1-best (text, avg_logprob, no_speech_prob) in this file,
    /// added to the recordings it already holds, for `--transcripts`.
    #[arg(long)]
    pub save_transcripts: Option<PathBuf>,
}

/// The best settings of the two-recogniser sweep, and where the defaults stand.
fn print_pair_sweep(report: &Report) {
    let points = lab::pair::sweep(report);
    sayln!(
        "two-recogniser thresholds FIRST_ALONE:SECOND_ALONE:CONFLICT:AGREE_FLOOR, best first \
         ({} settings; criterion: right and accepted + unrelated rejected):",
        points.len()
    );
    for (p, t) in points.iter().take(12) {
        sayln!("  {:<20} {:.4}  {t}", pair_params_text(p), t.criterion());
    }
    let default = PairParams::default();
    if let Some((rank, (_, t))) = points.iter().enumerate().find(|(_, (p, _))| *p == default) {
        sayln!(
            "  the defaults {} rank {}: {:.4}  {t}",
            pair_params_text(&default),
            rank + 1,
            t.criterion()
        );
    }
}

/// The two-recogniser thresholds as `--pair` takes them.
fn parse_pair(text: &str) -> Result<String, String> {
    parse_pair_params(text).map(|_| text.to_string())
}

/// `off`, or how many hypotheses (1 to 10) the heard-word-for-word rule reads.
fn parse_heard(text: &str) -> Result<String, String> {
    heard_depth(text).map(|_| text.to_string())
}

fn heard_depth(text: &str) -> Result<Option<usize>, String> {
    match text {
        "off" => Ok(None),
        _ => match text.parse::<usize>() {
            Ok(k) if (1..=apprentice::speech::NBEST).contains(&k) => Ok(Some(k)),
            _ => Err("expected `off` or a number of hypotheses from 1 to 10".into()),
        },
    }
}

fn heard_text(depth: Option<usize>) -> String {
    depth.map_or("off".into(), |k| k.to_string())
}

/// `D:G:M` (ρ below θρ, γ, margin) or `off`.
fn parse_gate(text: &str) -> Result<Option<OneBestAgreement>, String> {
    if text == "off" {
        return Ok(None);
    }
    let f: Vec<f64> = text
        .split(':')
        .map(|x| x.parse::<f64>().map_err(|e| format!("`{x}`: {e}")))
        .collect::<Result<_, _>>()?;
    match f[..] {
        [ratio_below, min_gamma, min_margin] if ratio_below >= 0.0 => Ok(Some(OneBestAgreement {
            ratio_below: Some(ratio_below).filter(|d| d.is_finite()),
            min_gamma,
            min_margin,
        })),
        _ => Err("expected `off` or D:G:M with D ≥ 0 (e.g. 4:0.7:0.1, inf:0.8:0.2)".into()),
    }
}

/// A gate's bound below θρ as `D:…` says it: `inf` for none.
fn bound_text(below: Option<f64>) -> String {
    below.map_or("inf".into(), |d| d.to_string())
}

fn gate_text(gate: Option<OneBestAgreement>) -> String {
    gate.map_or("off".into(), |g| {
        format!(
            "{}:{}:{}",
            bound_text(g.ratio_below),
            g.min_gamma,
            g.min_margin
        )
    })
}

fn check_text(theta: f64, c: &VerifiedAgreement) -> String {
    format!(
        "θρ {theta:>5.2}  agree {:<14}  N-best agree {:<9}",
        gate_text(c.agree),
        nbest_gate_text(c.nbest_agree)
    )
}

/// `D:C` (ρ below θρ, the N-best rule's c(λ)) or `off`.
fn parse_nbest_gate(text: &str) -> Result<Option<NbestAgreement>, String> {
    if text == "off" {
        return Ok(None);
    }
    let gate = parse_gate(&format!("{text}:0"))
        .map_err(|_| "expected `off` or D:C with D ≥ 0 (e.g. 8:0.6, inf:0.7)".to_string())?;
    Ok(gate.map(|g| NbestAgreement {
        ratio_below: g.ratio_below,
        min_confidence: g.min_gamma,
    }))
}

fn nbest_gate_text(gate: Option<NbestAgreement>) -> String {
    gate.map_or("off".into(), |g| {
        format!("{}:{}", bound_text(g.ratio_below), g.min_confidence)
    })
}

/// A sweep's `top` best points (`row` prints one, after its rank), then where each point
/// `wanted` picks out stands.
fn print_ranked<P>(
    title: &str,
    points: &[P],
    top: usize,
    row: impl Fn(String, &P),
    wanted: &[&dyn Fn(&P) -> bool],
) {
    sayln!(
        "{title}, {} settings, best first (right and accepted + rejected shares):",
        points.len()
    );
    for (i, p) in points.iter().take(top).enumerate() {
        row(format!("{}", i + 1), p);
    }
    for w in wanted {
        if let Some((i, p)) = points.iter().enumerate().find(|(_, p)| w(p)) {
            row(format!("#{}", i + 1), p);
        }
    }
}

/// The best settings of the verified rule, and where the given one and θρ alone stand.
fn print_verified_sweep(points: &[VerifiedPoint], params: &ConfidenceParams) {
    let row = |rank: String, p: &VerifiedPoint| {
        sayln!(
            "  {rank:>6}  {}  right and accepted {}/{}, rejected {}/{}, criterion {:.3}",
            check_text(p.ratio_threshold, &p.agreement),
            p.right,
            p.total,
            p.rejected,
            p.ood_total,
            p.criterion()
        );
    };
    let given = |p: &VerifiedPoint| {
        p.ratio_threshold == params.ratio_threshold && p.agreement == params.agreement
    };
    let plain = |p: &VerifiedPoint| p.agreement == VerifiedAgreement::OFF;
    print_ranked("verified rule", points, 20, row, &[&given, &plain]);
}

/// The best settings of the 1-best rule over `report`, and where the given one stands.
fn print_sweep(report: &Report, params: &ConfidenceParams) {
    let points = sweep_one_best(report, params.min_confidence);
    let row = |rank: String, p: &OneBestPoint| {
        let o = &p.params;
        sayln!(
            "  {rank:>6}  γ ≥ {:.2}  margin ≥ {:.2}  avg_logprob ≥ {:>5}  no_speech ≤ {:>3}  \
             right and accepted {}/{}, rejected {}/{}, criterion {:.3}",
            o.min_gamma,
            o.min_margin,
            o.min_logprob.map_or("off".into(), |x| format!("{x:.2}")),
            o.max_no_speech.map_or("off".into(), |x| format!("{x:.1}")),
            p.right,
            p.total,
            p.rejected,
            p.ood_total,
            p.criterion()
        );
    };
    let given = |p: &OneBestPoint| p.params == params.one_best;
    print_ranked("1-best rule", &points, 15, row, &[&given]);
}

/// The best matchings and thresholds of the 1-best rule, and where the given one and the
/// paper's matching (at the given thresholds) stand.
fn print_matching_sweep(points: &[OneBestPoint], params: &ConfidenceParams) {
    let row = |rank: String, p: &OneBestPoint| {
        let o = &p.params;
        let (i, out) = o.matching.quarters();
        sayln!(
            "  {rank:>6}  insertion {i}/4  outside {out}/4  γ ≥ {:.2}  margin ≥ {:.2}  \
             right and accepted {}/{}, rejected {}/{}, criterion {:.3}",
            o.min_gamma,
            o.min_margin,
            p.right,
            p.total,
            p.rejected,
            p.ood_total,
            p.criterion()
        );
    };
    let paper = OneBestParams {
        matching: Matching::paper(),
        ..params.one_best
    };
    let given = |p: &OneBestPoint| p.params == params.one_best;
    let papers = |p: &OneBestPoint| p.params == paper;
    print_ranked("1-best matching", points, 20, row, &[&given, &papers]);
}

/// Stores the 1-best of every result of `report` in `path`; a recording the recogniser
/// failed on for another reason than an empty result stops it (nothing is written).
fn save_transcripts(report: &Report, path: &Path) -> anyhow::Result<()> {
    let mut t = Transcripts::read_or_empty(path)?;
    for (file, _, result) in &report.results {
        let entry = match result {
            Some(r) => r.nbest.first().cloned(),
            None => {
                let why = report
                    .failures
                    .iter()
                    .find(|(f, _)| f == file)
                    .map_or("no result", |(_, e)| e.as_str());
                anyhow::ensure!(
                    why.contains("empty result"),
                    "{}: {why}; no transcripts written",
                    file.display()
                );
                None
            }
        };
        t.insert(file, entry);
    }
    t.write(path)
        .with_context(|| format!("cannot write {}", path.display()))?;
    eprintln!("wrote {} ({} recordings)", path.display(), t.len());
    Ok(())
}

pub fn speech_eval(args: SpeechEvalArgs) -> anyhow::Result<()> {
    let mut items = read_manifest(&apprentice::bundled::resolve(&args.manifest))?;
    if let Some(s) = &args.speaker {
        items.retain(|i| i.speaker.contains(s.as_str()));
    }
    let params = ConfidenceParams {
        min_confidence: args.accept,
        temperature: args.temperature,
        ratio_threshold: args.ratio_threshold,
        one_best: OneBestParams {
            min_gamma: args.min_gamma,
            min_margin: args.min_margin,
            min_logprob: args.min_logprob,
            max_no_speech: args.max_no_speech,
            matching: Matching::new(args.insertion_cost, args.outside_cost),
        },
        agreement: VerifiedAgreement {
            agree: parse_gate(&args.agree).map_err(|e| anyhow::anyhow!("--agree: {e}"))?,
            nbest_agree: parse_nbest_gate(&args.nbest_agree)
                .map_err(|e| anyhow::anyhow!("--nbest-agree: {e}"))?,
        },
        nbest_costs: Matching::new(args.nbest_insertion_cost, args.nbest_outside_cost).costs,
        heard_word_for_word: heard_depth(&args.heard)
            .map_err(|e| anyhow::anyhow!("--heard: {e}"))?,
        ..ConfidenceParams::default()
    };
    let mut ch = match &args.transcripts {
        Some(t) => SpeechChannel::with_recognizer(
            Box::new(Transcripts::read(t)?),
            lexicon(args.sentences.as_deref())?,
        )
        .with_rule(args.confidence),
        None => channel(
            args.asr,
            &args.recogniser,
            args.sentences.as_deref(),
            args.confidence,
        )?,
    }
    .with_params(params);
    let pair = parse_pair_params(&args.pair).map_err(|e| anyhow::anyhow!("--pair: {e}"))?;
    if let Some(t) = &args.with_transcripts {
        ch = ch.with_second(Box::new(Transcripts::read(t)?), pair);
    }
    ch.set_pair_params(pair);
    if args.one_best {
        // What a 1-best server returns: one text, no domain search to verify it with.
        ch = ch.with_nbest_limit(1).without_domain();
    }
    if args.sweep_matching {
        print_matching_sweep(&sweep_matching(&mut ch, &items, &params), &params);
    }
    if args.sweep_nbest_costs {
        sayln!("N-best rule's costs, best first (right and accepted + rejected shares):");
        for (costs, right, total, rejected, ood) in sweep_nbest_costs(&mut ch, &items, &params) {
            let (i, o) = Matching { costs }.quarters();
            let lev = if costs == Costs::LEVENSHTEIN {
                " (Levenshtein)"
            } else {
                ""
            };
            sayln!(
                "  insertion {i}/4  outside {o}/4{lev}  right and accepted {right}/{total}, \
                 rejected {rejected}/{ood}"
            );
        }
    }
    let report = evaluate(&mut ch, &items);
    if args.sweep_pair {
        print_pair_sweep(&report);
    }
    if args.sweep_verified {
        print_verified_sweep(&sweep_verified(&report, &params), &params);
    }
    if let Some(path) = &args.save_transcripts {
        save_transcripts(&report, path)?;
    }
    if args.sweep_one_best {
        print_sweep(&report, &params);
    }
    let curves = [Which::Paper, Which::Nbest, Which::Product].map(|w| (w, roc::curve(&report, w)));
    if args.json {
        outln!("{}", serde_json::to_string_pretty(&report)?);
    } else {
        out!("{report}");
        if let Some(s) = lab::pair::summary(&report, &pair) {
            outln!(
                "two recognisers, thresholds {} (95% Wilson intervals):",
                args.pair
            );
            outln!("  {:<16} {}", "first alone", s.first);
            outln!("  {:<16} {}", "second alone", s.second);
            outln!("  {:<16} {}", "the pair", s.pair);
            outln!("  {:<16} {}", "oracle bound", s.oracle);
            if s.second_failed > 0 {
                outln!(
                    "  the second recogniser failed on {} recordings (the first decided alone)",
                    s.second_failed
                );
            }
        }
        for (w, c) in &curves {
            let operating = if *w == Which::Paper {
                REJECT_BELOW
            } else {
                params.min_confidence
            };
            let p = roc::at(c, operating);
            let best = c
                .iter()
                .max_by(|a, b| (a.right + a.rejected).total_cmp(&(b.right + b.rejected)))
                .copied()
                .unwrap_or(p);
            outln!(
                "{:<18} at θ = {:.2}: right and accepted {:.1}%, unrelated rejected {:.1}% \
                 (best sum at θ = {:.2}: {:.1}%, {:.1}%)",
                w.name(),
                operating,
                100.0 * p.right,
                100.0 * p.rejected,
                best.threshold,
                100.0 * best.right,
                100.0 * best.rejected
            );
        }
    }
    if let Some(png) = &args.roc {
        let heard = match &args.transcripts {
            Some(t) => format!(", {}", t.display()),
            None => String::new(),
        };
        let title = format!(
            "{}{}{heard}",
            args.manifest.display(),
            if args.one_best { " (1-best)" } else { "" }
        );
        let lines: Vec<_> = curves
            .iter()
            .map(|(w, c)| {
                let op = if *w == Which::Paper {
                    REJECT_BELOW
                } else {
                    params.min_confidence
                };
                (w.name().to_string(), c.clone(), op)
            })
            .collect();
        roc::plot(png, &title, &lines).map_err(anyhow::Error::msg)?;
        eprintln!("wrote {}", png.display());
    }
    Ok(())
}
