//! Evaluation of the speech channel over labelled recordings: the confusion matrix with
//! average confidences (the paper's Fig. 7a), accuracy per speaker, and how often
//! out-of-domain utterances stay below a confidence of 0.5.

use std::collections::BTreeMap;
use std::fmt;
use std::path::{Path, PathBuf};

use serde::Serialize;

use crate::advice::Label;
use crate::error::InputError;
use crate::speech::lexicon::normalize;
use crate::stats::wilson;

use super::{
    Costs, Gate, Margin, Matching, NbestGate, NbestParams, OneBestParams, SpeechChannel,
    SpeechResult, SpottedCheck,
};

/// The speech recordings' manifest, relative to the working directory.
pub const DEFAULT_MANIFEST: &str = "recordings/speech/manifest.tsv";

/// Confidence below which an utterance counts as rejected.
pub const REJECT_BELOW: f64 = 0.5;

/// One recording of the manifest.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Item {
    pub file: PathBuf,
    pub speaker: String,
    /// The advice class spoken; `None` for an out-of-domain utterance.
    pub label: Option<Label>,
    pub text: String,
}

/// Reads `manifest.tsv`: a header `file speaker label text` (tab-separated), then one
/// recording a line; `label` is `ood` for out-of-domain speech; files are relative to the
/// manifest's folder.
pub fn read_manifest(path: &Path) -> Result<Vec<Item>, InputError> {
    let dir = path.parent().unwrap_or(Path::new("."));
    let mut items = Vec::new();
    for (line, f) in read_tsv(path, &["file", "speaker", "label", "text"])? {
        let label = match f[2].as_str() {
            "ood" => None,
            l => Some(
                l.parse::<Label>()
                    .map_err(|e| InputError::at_line(path, line, e.to_string()))?,
            ),
        };
        items.push(Item {
            file: dir.join(&f[0]),
            speaker: f[1].clone(),
            label,
            text: f[3].clone(),
        });
    }
    if items.is_empty() {
        return Err(InputError::new(
            path,
            "no recordings: expected a line per recording after the header",
        ));
    }
    Ok(items)
}

/// The rows of a tab-separated file whose first line is `header`, with their line numbers
/// (from 1), blank lines skipped; every row must have the header's number of fields.
pub(crate) fn read_tsv(
    path: &Path,
    header: &[&str],
) -> Result<Vec<(usize, Vec<String>)>, InputError> {
    let text = std::fs::read_to_string(path).map_err(|e| InputError::io(path, &e))?;
    let mut rows = Vec::new();
    for (n, line) in text.lines().enumerate() {
        let f: Vec<&str> = line.split('\t').collect();
        if n == 0 {
            if f != header {
                return Err(InputError::at_line(
                    path,
                    1,
                    format!("expected the header `{}`", header.join("\t")),
                ));
            }
            continue;
        }
        if line.trim().is_empty() {
            continue;
        }
        if f.len() != header.len() {
            return Err(InputError::at_line(
                path,
                n + 1,
                format!(
                    "expected {} tab-separated fields, found {}",
                    header.len(),
                    f.len()
                ),
            ));
        }
        rows.push((n + 1, f.into_iter().map(str::to_string).collect()));
    }
    Ok(rows)
}

/// The recordings of each advice class (out-of-domain ones left out), in manifest order: what
/// a simulated trainer draws a random repetition from.
pub fn by_label(items: &[Item]) -> BTreeMap<Label, Vec<&Item>> {
    let mut map: BTreeMap<Label, Vec<&Item>> = BTreeMap::new();
    for item in items {
        if let Some(l) = item.label {
            map.entry(l).or_default().push(item);
        }
    }
    map
}

/// One cell of the confusion matrix: how many, and their average confidence.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct Cell {
    pub count: usize,
    pub confidence_sum: f64,
}

impl Cell {
    pub fn average(&self) -> f64 {
        if self.count == 0 {
            0.0
        } else {
            self.confidence_sum / self.count as f64
        }
    }
}

/// Accuracy of one speaker over the in-domain recordings.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct SpeakerScore {
    pub correct: usize,
    /// Labels right, accepted or not (counted by [`Report::conditions`], where `correct` is
    /// right and accepted).
    #[serde(default)]
    pub right: usize,
    pub total: usize,
    pub ood_rejected: usize,
    pub ood_total: usize,
}

impl SpeakerScore {
    pub fn accuracy(&self) -> f64 {
        ratio(self.correct, self.total)
    }

    fn write_row(&self, f: &mut fmt::Formatter<'_>, name: &str, width: usize) -> fmt::Result {
        writeln!(
            f,
            "  {name:<width$} {:>3}/{:<3} {:>6.1}%   out-of-domain rejected: {}/{}",
            self.correct,
            self.total,
            100.0 * self.accuracy(),
            self.ood_rejected,
            self.ood_total
        )
    }
}

/// The criterion every sweep of a rule was chosen by (declared before the sweeps were run):
/// the share of commands right and accepted plus the share of unrelated sentences rejected.
fn criterion(right: usize, total: usize, rejected: usize, ood_total: usize) -> f64 {
    ratio(right, total) + ratio(rejected, ood_total)
}

/// `k/n = p% (lo-hi%)`, the share with its 95 % Wilson interval.
fn share(k: usize, n: usize) -> String {
    let (lo, hi) = wilson(k, n, 1.96);
    format!(
        "{k}/{n} = {:.1}% ({:.1}-{:.1}%)",
        100.0 * ratio(k, n),
        100.0 * lo,
        100.0 * hi
    )
}

fn ratio(a: usize, b: usize) -> f64 {
    if b == 0 {
        0.0
    } else {
        a as f64 / b as f64
    }
}

/// How well a recogniser's first hypotheses spell what was said: the word error rate of the
/// 1-best against the manifest's text (both through [`normalize`]), over the commands. What
/// no rule after the recogniser can repair: a label is only as right as the words it is read
/// from.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize)]
pub struct Transcription {
    /// Commands with a result.
    pub utterances: usize,
    /// Of those, 1-best word for word the manifest's text.
    pub exact: usize,
    /// Words of the manifest's texts.
    pub words: usize,
    /// Word substitutions, insertions and deletions from the texts to the 1-bests.
    pub errors: usize,
}

impl Transcription {
    pub fn word_error_rate(&self) -> f64 {
        ratio(self.errors, self.words)
    }

    fn add(&mut self, said: &str, heard: &str) {
        let (said, heard) = (normalize(said), normalize(heard));
        let errors = strsim::generic_levenshtein(&said, &heard);
        self.utterances += 1;
        self.exact += usize::from(errors == 0);
        self.words += said.len();
        self.errors += errors;
    }
}

impl fmt::Display for Transcription {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "word error rate {:.1}% ({}/{} words), word for word {}/{}",
            100.0 * self.word_error_rate(),
            self.errors,
            self.words,
            self.exact,
            self.utterances
        )
    }
}

/// The evaluation of one backend over a manifest.
#[derive(Clone, Debug, Serialize)]
pub struct Report {
    pub backend: String,
    /// How many sentences the templates expanded to.
    pub sentences: usize,
    /// `matrix[actual][predicted]` over the advice classes, in [`Label::ADVICE`] order.
    pub matrix: [[Cell; 7]; 7],
    pub speakers: BTreeMap<String, SpeakerScore>,
    /// Recordings the recogniser failed on (counted as wrong), with the error.
    pub failures: Vec<(PathBuf, String)>,
    /// Every result, for inspection.
    pub results: Vec<(PathBuf, Option<Label>, Option<SpeechResult>)>,
    /// The commands' 1-best transcripts against their texts, by condition (as
    /// [`Report::conditions`]).
    pub transcripts: BTreeMap<String, Transcription>,
}

impl Report {
    pub fn correct(&self) -> usize {
        self.speakers.values().map(|s| s.correct).sum()
    }

    pub fn total(&self) -> usize {
        self.speakers.values().map(|s| s.total).sum()
    }

    pub fn accuracy(&self) -> f64 {
        ratio(self.correct(), self.total())
    }

    /// Out-of-domain utterances with a confidence below [`REJECT_BELOW`], and how many there are.
    pub fn ood_rejection(&self) -> (usize, usize) {
        let r = self.speakers.values().map(|s| s.ood_rejected).sum();
        let t = self.speakers.values().map(|s| s.ood_total).sum();
        (r, t)
    }

    /// In-domain utterances that were not rejected.
    pub fn accepted_in_domain(&self) -> usize {
        self.results
            .iter()
            .filter(|(_, l, r)| l.is_some() && r.as_ref().is_some_and(|r| !rejected(r)))
            .count()
    }

    /// In-domain utterances with the right label and not rejected.
    pub fn right_and_accepted(&self) -> usize {
        self.results
            .iter()
            .filter(
                |(_, l, r)| matches!((l, r), (Some(a), Some(r)) if r.label == *a && !rejected(r)),
            )
            .count()
    }

    /// Scores by recording condition (the last part of a file name: `clean`, `white10`,
    /// `hall`, …; `original` for the first recordings).
    pub fn conditions(&self) -> BTreeMap<String, SpeakerScore> {
        let mut out: BTreeMap<String, SpeakerScore> = BTreeMap::new();
        for (file, actual, r) in &self.results {
            let s = out.entry(condition(file).to_string()).or_default();
            match actual {
                Some(a) => {
                    s.total += 1;
                    if r.as_ref().is_some_and(|r| r.label == *a) {
                        s.right += 1;
                    }
                    if r.as_ref().is_some_and(|r| r.label == *a && !rejected(r)) {
                        s.correct += 1;
                    }
                }
                None => {
                    s.ood_total += 1;
                    if r.as_ref().is_none_or(rejected) {
                        s.ood_rejected += 1;
                    }
                }
            }
        }
        out
    }

    /// The commands' 1-best transcripts over every condition.
    pub fn transcription(&self) -> Transcription {
        self.transcripts
            .values()
            .fold(Transcription::default(), |a, t| Transcription {
                utterances: a.utterances + t.utterances,
                exact: a.exact + t.exact,
                words: a.words + t.words,
                errors: a.errors + t.errors,
            })
    }

    /// Accuracy over the speakers whose name starts with `prefix` (e.g. `festival`).
    pub fn accuracy_of(&self, prefix: &str) -> f64 {
        let (c, t) = self
            .speakers
            .iter()
            .filter(|(n, _)| n.starts_with(prefix))
            .fold((0, 0), |(c, t), (_, s)| (c + s.correct, t + s.total));
        ratio(c, t)
    }
}

/// Whether an utterance gives no advice: rejected by the N-best rule, or under the paper's
/// rule a γA below [`REJECT_BELOW`].
pub fn rejected(r: &SpeechResult) -> bool {
    !r.accepted || r.confidence.value() < REJECT_BELOW
}

/// The recording condition named by the last part of a file name (`get-2-white10.wav`), or
/// `original` for the first recordings (`get-2.wav`).
pub fn condition(file: &Path) -> &str {
    const KNOWN: [&str; 10] = [
        "clean", "white20", "white10", "white5", "room", "pink20", "pink10", "pink5", "hall",
        "live",
    ];
    file.file_stem()
        .and_then(|s| s.to_str())
        .and_then(|s| s.rsplit('-').next())
        .filter(|c| KNOWN.contains(c))
        .unwrap_or("original")
}

/// Runs the channel over every item.
pub fn evaluate(channel: &mut SpeechChannel, items: &[Item]) -> Report {
    let mut report = Report {
        backend: channel.backend_name().to_string(),
        sentences: channel.sentence_count(),
        matrix: [[Cell::default(); 7]; 7],
        speakers: BTreeMap::new(),
        failures: Vec::new(),
        results: Vec::new(),
        transcripts: BTreeMap::new(),
    };
    for item in items {
        let result = channel.recognize_wav(&item.file);
        if let (Ok(r), Some(_)) = (&result, item.label) {
            let heard = r.nbest.first().map_or("", |h| h.text.as_str());
            report
                .transcripts
                .entry(condition(&item.file).to_string())
                .or_default()
                .add(&item.text, heard);
        }
        let speaker = report.speakers.entry(item.speaker.clone()).or_default();
        match (&result, item.label) {
            (Ok(r), Some(actual)) => {
                speaker.total += 1;
                if r.label == actual {
                    speaker.correct += 1;
                }
                let cell = &mut report.matrix[actual.index()][r.label.index()];
                cell.count += 1;
                cell.confidence_sum += r.confidence.value();
            }
            (Ok(r), None) => {
                speaker.ood_total += 1;
                if rejected(r) {
                    speaker.ood_rejected += 1;
                }
            }
            (Err(_), Some(_)) => speaker.total += 1,
            // No hypothesis at all for out-of-domain speech is a rejection too.
            (Err(_), None) => {
                speaker.ood_total += 1;
                speaker.ood_rejected += 1;
            }
        }
        if let Err(e) = &result {
            report.failures.push((item.file.clone(), e.to_string()));
        }
        report
            .results
            .push((item.file.clone(), item.label, result.ok()));
    }
    report
}

/// One setting of the 1-best rule and what it gives over a report's results.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct OneBestPoint {
    pub params: OneBestParams,
    /// Commands right and accepted, of `total`.
    pub right: usize,
    pub total: usize,
    /// Unrelated sentences rejected, of `ood_total`.
    pub rejected: usize,
    pub ood_total: usize,
}

impl OneBestPoint {
    /// The criterion the 1-best rule was chosen by ([`criterion`]).
    pub fn criterion(&self) -> f64 {
        criterion(self.right, self.total, self.rejected, self.ood_total)
    }
}

/// The thresholds the 1-best rule is chosen from: γ, margin, avg_logprob, no_speech_prob,
/// each from "off" (no gate) to strict; looser settings first.
pub fn one_best_grid() -> Vec<OneBestParams> {
    // Hundredths, each the same f64 as its decimal literal (γ = 0.6 is often exact).
    let step = |n: i32| f64::from(n) / 100.0;
    let gammas = (45..=95).step_by(5).map(step);
    let margins: Vec<f64> = (0..=40).step_by(5).map(step).collect();
    let logprobs: Vec<f64> = std::iter::once(f64::NEG_INFINITY)
        .chain((-150..=-30).step_by(10).map(step))
        .collect();
    let no_speech: Vec<f64> = std::iter::once(1.0)
        .chain((10..=90).rev().step_by(10).map(step))
        .collect();
    let mut grid = Vec::new();
    for g in gammas {
        for &m in &margins {
            for &l in &logprobs {
                for &n in &no_speech {
                    grid.push(OneBestParams {
                        min_gamma: g,
                        min_margin: m,
                        min_logprob: l,
                        max_no_speech: n,
                        matching: super::Matching::paper(),
                    });
                }
            }
        }
    }
    grid
}

/// What one setting of the 1-best rule gives over a report's 1-best evidence. A recording
/// the recogniser failed on is a command missed or an unrelated sentence rejected, whatever
/// the setting.
fn one_best_point(report: &Report, params: OneBestParams, accept: f64) -> OneBestPoint {
    let mut p = OneBestPoint {
        params,
        right: 0,
        total: 0,
        rejected: 0,
        ood_total: 0,
    };
    (p.right, p.total, p.rejected, p.ood_total) = count(report, |r| {
        r.one_best
            .as_deref()
            .map(|e| (e.label, e.confidence(&params) >= accept))
    });
    p
}

/// Commands right and accepted, commands, unrelated sentences rejected, unrelated sentences
/// over a report's results, by what `decide` makes of each (its label and whether it is
/// accepted; none: no advice). A recording the recogniser failed on is a command missed or
/// an unrelated sentence rejected.
fn count(
    report: &Report,
    decide: impl Fn(&SpeechResult) -> Option<(Label, bool)>,
) -> (usize, usize, usize, usize) {
    let (mut right, mut total, mut rejected, mut ood) = (0, 0, 0, 0);
    for (_, actual, r) in &report.results {
        let got = r.as_ref().and_then(&decide);
        match actual {
            Some(a) => {
                total += 1;
                right += usize::from(got == Some((*a, true)));
            }
            None => {
                ood += 1;
                rejected += usize::from(got.is_none_or(|(_, accepted)| !accepted));
            }
        }
    }
    (right, total, rejected, ood)
}

/// Best first by [`OneBestPoint::criterion`]; ties go to more unrelated sentences rejected,
/// then (a stable sort) to the grid's order.
fn rank(points: &mut [OneBestPoint]) {
    points.sort_by(|a, b| {
        b.criterion()
            .total_cmp(&a.criterion())
            .then(b.rejected.cmp(&a.rejected))
    });
}

/// Every setting of [`one_best_grid`] over the 1-best evidence of a report's results (its
/// matching as the report was made), ranked by [`rank`].
pub fn sweep_one_best(report: &Report, accept: f64) -> Vec<OneBestPoint> {
    let mut points: Vec<OneBestPoint> = one_best_grid()
        .into_iter()
        .map(|params| one_best_point(report, params, accept))
        .collect();
    rank(&mut points);
    points
}

/// The matchings the product's 1-best matching was chosen from, nearest the paper's first:
/// the γ-difference margin, then the between-class one; for each, the insertion cost from 4
/// (a substitution's) down to 1 quarter, and the outside cost from the insertion cost down to
/// 0. The first is the paper's matching.
pub fn matching_grid() -> Vec<Matching> {
    let mut grid = Vec::new();
    for margin in [Margin::Gamma, Margin::Between] {
        for insertion in (1..=4u8).rev() {
            for outside in (0..=insertion).rev() {
                grid.push(Matching::new(insertion, outside, margin));
            }
        }
    }
    grid
}

/// Every matching of [`matching_grid`] with every γ threshold 0.45…0.95 and margin threshold
/// 0…0.60 (steps of 0.05, looser first; Whisper's own scores as `params` has them), over the
/// channel's results on `items`, ranked by [`rank`]: how the product's 1-best matching was
/// chosen, on the tuning set. The channel keeps the parameters it had.
pub fn sweep_matching(
    channel: &mut SpeechChannel,
    items: &[Item],
    params: &NbestParams,
) -> Vec<OneBestPoint> {
    let step = |n: i32| f64::from(n) / 100.0;
    let mut points = Vec::new();
    for matching in matching_grid() {
        let one_best = OneBestParams {
            matching,
            ..params.one_best
        };
        channel.set_params(NbestParams {
            one_best,
            ..*params
        });
        let report = evaluate(channel, items);
        for g in (45..=95).step_by(5).map(step) {
            for m in (0..=60).step_by(5).map(step) {
                let p = OneBestParams {
                    min_gamma: g,
                    min_margin: m,
                    ..one_best
                };
                points.push(one_best_point(&report, p, params.accept));
            }
        }
    }
    channel.set_params(*params);
    rank(&mut points);
    points
}

/// One setting of the verified rule (θρ and the spotted check) and what it gives.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct VerifiedPoint {
    pub ratio_threshold: f64,
    pub check: SpottedCheck,
    /// Commands right and accepted, of `total`.
    pub right: usize,
    pub total: usize,
    /// Unrelated sentences rejected, of `ood_total`.
    pub rejected: usize,
    pub ood_total: usize,
}

impl VerifiedPoint {
    /// The criterion the verified rule was chosen by ([`criterion`]).
    pub fn criterion(&self) -> f64 {
        criterion(self.right, self.total, self.rejected, self.ood_total)
    }
}

/// The verified rule's settings the product's was chosen from: θρ × the free 1-best's veto ×
/// agreement gate × relabelling gate ([`SpottedCheck`]), each from off; θρ's alone first.
pub fn verified_grid() -> Vec<(f64, SpottedCheck)> {
    let thetas = [
        -0.45, -2.0, -1.5, -1.0, -0.75, -0.25, 0.0, 0.5, 1.0, 1.5, 2.0, 2.5, 3.0, 4.0, 5.0, 6.0,
    ];
    let vetoes = [0.0, 0.2, 0.3, 0.4, 0.5, 0.6];
    let gates = |below: &[f64], gammas: &[f64], margins: &[f64]| {
        let mut g = vec![None];
        for &ratio_below in below {
            for &min_gamma in gammas {
                for &min_margin in margins {
                    g.push(Some(Gate {
                        ratio_below,
                        min_gamma,
                        min_margin,
                    }));
                }
            }
        }
        g
    };
    let agrees = gates(
        &[f64::INFINITY, 16.0, 8.0, 4.0, 2.0],
        &[0.5, 0.6, 0.65, 0.7, 0.8, 0.9],
        &[0.0, 0.1, 0.2],
    );
    let relabels = gates(
        &[f64::INFINITY, 8.0, 4.0],
        &[0.65, 0.8, 0.9, 1.0],
        &[0.1, 0.2, 0.3],
    );
    let mut nbest_agrees = vec![None];
    for ratio_below in [f64::INFINITY, 16.0, 8.0, 4.0, 3.0, 2.0, 1.0, 0.0] {
        for min_confidence in [0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8] {
            nbest_agrees.push(Some(NbestGate {
                ratio_below,
                min_confidence,
            }));
        }
    }
    let mut grid = Vec::new();
    let mut push = |min_free_gamma, agree, relabel, min_nbest, nbest_agree| {
        for &theta in &thetas {
            let check = SpottedCheck {
                min_free_gamma,
                agree,
                relabel,
                min_nbest,
                nbest_agree,
            };
            grid.push((theta, check));
        }
    };
    // The free 1-best's pieces (the first sweep)…
    for &min_free_gamma in &vetoes {
        for &agree in &agrees {
            for &relabel in &relabels {
                push(min_free_gamma, agree, relabel, 0.0, None);
            }
        }
    }
    // …and the N-best rule's with them (the second; relabelling, which changed no count in
    // the first, off).
    for min_free_gamma in [0.0, 0.3] {
        for &agree in &agrees {
            for min_nbest in [0.0, 0.2, 0.3, 0.4, 0.5] {
                for &nbest_agree in &nbest_agrees {
                    if min_nbest > 0.0 || nbest_agree.is_some() {
                        push(min_free_gamma, agree, None, min_nbest, nbest_agree);
                    }
                }
            }
        }
    }
    grid.sort_by_key(|(_, c)| c.pieces());
    grid
}

/// What one setting of the verified rule gives over a report's verdicts (each with the free
/// 1-best's evidence). A recording without a verdict is a command missed or an unrelated
/// sentence rejected, whatever the setting.
pub fn verified_point(
    report: &Report,
    params: &NbestParams,
    theta: f64,
    check: SpottedCheck,
) -> VerifiedPoint {
    let p = NbestParams {
        ratio_threshold: theta,
        check,
        ..*params
    };
    let mut point = VerifiedPoint {
        ratio_threshold: theta,
        check,
        right: 0,
        total: 0,
        rejected: 0,
        ood_total: 0,
    };
    (point.right, point.total, point.rejected, point.ood_total) = count(report, |r| {
        r.verdict
            .as_deref()
            .and_then(|v| v.decision_under(&p).0)
            .map(|(l, c)| (l, c >= p.accept))
    });
    point
}

/// Every setting of [`verified_grid`] over a report's verdicts, best first by the criterion;
/// ties go to more rejected, then to fewer pieces of evidence, then to θρ nearest the
/// default's, then to the grid's order.
pub fn sweep_verified(report: &Report, params: &NbestParams) -> Vec<VerifiedPoint> {
    let mut points: Vec<VerifiedPoint> = verified_grid()
        .into_iter()
        .map(|(theta, check)| verified_point(report, params, theta, check))
        .collect();
    let base = NbestParams::default().ratio_threshold;
    points.sort_by(|a, b| {
        b.criterion()
            .total_cmp(&a.criterion())
            .then(b.rejected.cmp(&a.rejected))
            .then(a.check.pieces().cmp(&b.check.pieces()))
            .then(
                (a.ratio_threshold - base)
                    .abs()
                    .total_cmp(&(b.ratio_threshold - base).abs()),
            )
    });
    points
}

/// The N-best rule under every spotting cost of [`matching_grid`]'s γ-margin half (the
/// Levenshtein distance first) at the acceptance threshold: (costs, right and accepted,
/// commands, rejected, unrelated), best first by the same criterion, ties to more rejected,
/// then nearer Levenshtein. The channel keeps the parameters it had.
pub fn sweep_nbest_costs(
    channel: &mut SpeechChannel,
    items: &[Item],
    params: &NbestParams,
) -> Vec<(Costs, usize, usize, usize, usize)> {
    let mut rows = Vec::new();
    for m in matching_grid()
        .into_iter()
        .filter(|m| m.margin == Margin::Gamma)
    {
        channel.set_params(NbestParams {
            nbest_costs: m.costs,
            ..*params
        });
        let report = evaluate(channel, items);
        let (right, total, rejected, ood) = count(&report, |r| {
            Some((r.nbest_label, r.nbest_confidence.value() >= params.accept))
        });
        rows.push((m.costs, right, total, rejected, ood));
    }
    channel.set_params(*params);
    let score = |r: &(Costs, usize, usize, usize, usize)| criterion(r.1, r.2, r.3, r.4);
    rows.sort_by(|a, b| score(b).total_cmp(&score(a)).then(b.3.cmp(&a.3)));
    rows
}

impl fmt::Display for Report {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(
            f,
            "speech channel, backend {}, {} sentences",
            self.backend, self.sentences
        )?;
        writeln!(
            f,
            "confusion matrix: rows = spoken class, columns = recognised class, \
             cells = count (average confidence)"
        )?;
        write!(f, "{:>10}", "")?;
        for l in Label::ADVICE {
            write!(f, " {:>11}", l.as_str())?;
        }
        writeln!(f)?;
        for a in Label::ADVICE {
            write!(f, "{:>10}", a.as_str())?;
            for p in Label::ADVICE {
                let c = self.matrix[a.index()][p.index()];
                if c.count == 0 {
                    write!(f, " {:>11}", ".")?;
                } else {
                    write!(f, " {:>11}", format!("{} ({:.2})", c.count, c.average()))?;
                }
            }
            writeln!(f)?;
        }
        writeln!(f, "accuracy per speaker:")?;
        for (name, s) in &self.speakers {
            s.write_row(f, name, 28)?;
        }
        let (r, t) = self.ood_rejection();
        writeln!(
            f,
            "overall: {}/{} correct ({:.1}%); out-of-domain rejected: {r}/{t} ({:.1}%); \
             in-domain accepted: {}/{}",
            self.correct(),
            self.total(),
            100.0 * self.accuracy(),
            100.0 * ratio(r, t),
            self.accepted_in_domain(),
            self.total()
        )?;
        writeln!(
            f,
            "right and accepted: {}; out-of-domain rejected: {} (95% Wilson intervals)",
            share(self.right_and_accepted(), self.total()),
            share(r, t)
        )?;
        writeln!(
            f,
            "by condition (right and accepted; labels right; out-of-domain rejected):"
        )?;
        for (name, s) in self.conditions() {
            writeln!(
                f,
                "  {name:<10} {:>3}/{:<3} {:>6.1}%   right: {}/{}   out-of-domain rejected: {}/{}",
                s.correct,
                s.total,
                100.0 * s.accuracy(),
                s.right,
                s.total,
                s.ood_rejected,
                s.ood_total
            )?;
        }
        writeln!(
            f,
            "transcripts of the commands (the 1-best against the manifest's text): {}",
            self.transcription()
        )?;
        for (name, t) in &self.transcripts {
            writeln!(f, "  {name:<10} {t}")?;
        }
        for (file, e) in &self.failures {
            writeln!(f, "failed: {}: {e}", file.display())?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::speech::replay::{write_sidecar, Sidecar};
    use crate::speech::{Backend, Hypothesis, SpeechChannel};

    #[test]
    fn a_replayed_manifest_gives_matrix_speakers_and_rejections() {
        let dir = tempfile::tempdir().unwrap();
        let rows = [
            ("a/go_left-1.wav", "a", "go_left", "go left", "go left"),
            ("a/get-1.wav", "a", "get", "pick it up", "go home"),
            (
                "b/clean-1.wav",
                "b",
                "clean",
                "wipe the table",
                "Wipe the table.",
            ),
            (
                "b/ood-1.wav",
                "b",
                "ood",
                "what time is it",
                "what time is it",
            ),
        ];
        let mut manifest = String::from("file\tspeaker\tlabel\ttext\n");
        for (file, spk, label, text, heard) in rows {
            manifest.push_str(&format!("{file}\t{spk}\t{label}\t{text}\n"));
            let wav = dir.path().join(file);
            std::fs::create_dir_all(wav.parent().unwrap()).unwrap();
            let s = Sidecar {
                backend: "test".into(),
                nbest: vec![Hypothesis::new(heard, None)],
                domain: None,
            };
            write_sidecar(&wav, &s).unwrap();
        }
        let m = dir.path().join("manifest.tsv");
        std::fs::write(&m, manifest).unwrap();
        let items = read_manifest(&m).unwrap();
        assert_eq!(items[3].label, None);
        let classes = by_label(&items);
        assert_eq!(classes.len(), 3);
        assert_eq!(classes[&Label::Get][0].text, "pick it up");
        let mut ch = SpeechChannel::new(Backend::Replay).unwrap();
        let r = evaluate(&mut ch, &items);
        assert_eq!((r.correct(), r.total()), (2, 3));
        assert_eq!(r.matrix[Label::Get.index()][Label::GoHome.index()].count, 1);
        // One hypothesis each: the 1-best rule, near 1 for an exact sentence far from others.
        let exact = r.matrix[Label::GoLeft.index()][Label::GoLeft.index()].average();
        assert!(exact > 0.99 && exact < 1.0, "{exact}");
        assert_eq!(r.speakers["a"].accuracy(), 0.5);
        assert_eq!(r.ood_rejection().1, 1);
        // The commands' transcripts: case and punctuation are not errors, "pick it up" heard
        // as "go home" is three (two substitutions, a deletion); the unrelated one is not counted.
        let t = r.transcription();
        let expected = Transcription {
            utterances: 3,
            exact: 2,
            words: 8,
            errors: 3,
        };
        assert_eq!(t, expected);
        assert_eq!(r.transcripts["original"], expected);
        let text = r.to_string();
        assert!(text.contains("1 (1.00)"), "{text}");
        assert!(
            text.contains("word error rate 37.5% (3/8 words), word for word 2/3"),
            "{text}"
        );
        // Two commands right and accepted, the unrelated one rejected, with their Wilson
        // intervals (by hand: 2/3 gives 0.2076-0.9385, 1/1 gives 0.2065-1).
        assert!(
            text.contains("right and accepted: 2/3 = 66.7% (20.8-93.9%); out-of-domain rejected: 1/1 = 100.0% (20.7-100.0%)"),
            "{text}"
        );
    }

    #[test]
    fn a_bad_manifest_line_is_named() {
        let dir = tempfile::tempdir().unwrap();
        let m = dir.path().join("manifest.tsv");
        std::fs::write(&m, "file\tspeaker\tlabel\ttext\nx.wav\ta\tjump\tjump\n").unwrap();
        let e = read_manifest(&m).unwrap_err();
        assert_eq!(e.line, Some(2));
    }
}
