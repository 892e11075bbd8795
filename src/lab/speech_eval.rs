//! Evaluation of the speech channel over labelled recordings: the confusion matrix with
//! average confidences (the paper's Fig. 7a), accuracy per speaker, and how often
//! unrelated utterances stay below a confidence of 0.5.

use std::collections::BTreeMap;
use std::fmt;
use std::path::{Path, PathBuf};

use serde::Serialize;

use crate::advice::Label;
use crate::speech::lexicon::normalize;
use crate::speech::manifest::Item;
use crate::speech::{SpeechChannel, SpeechResult};
use crate::stats::wilson;

/// Confidence below which an utterance counts as rejected.
pub const REJECT_BELOW: f64 = 0.5;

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
            "  {name:<width$} {:>3}/{:<3} {:>6.1}%   unrelated rejected: {}/{}",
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
pub(crate) fn criterion(right: usize, total: usize, rejected: usize, ood_total: usize) -> f64 {
    ratio(right, total) + ratio(rejected, ood_total)
}

/// `k/n = p% (lo-hi%)`, the share with its 95 % Wilson interval.
pub(crate) fn share(k: usize, n: usize) -> String {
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
    /// The commands whose 1-best is word for word a sentence of their own class (fillers
    /// around it aside), and how many of those were not taken (rejected, or labelled
    /// otherwise): 0 whenever the heard-word-for-word rule is on.
    pub heard: HeardCount,
}

/// Commands heard word for word, and of those the ones the channel did not take.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize)]
pub struct HeardCount {
    pub heard: usize,
    pub not_taken: usize,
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

    /// Unrelated utterances with a confidence below [`REJECT_BELOW`], and how many there are.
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
        heard: HeardCount::default(),
    };
    for item in items {
        let result = channel.recognize_wav(&item.file);
        if let (Ok(r), Some(actual)) = (&result, item.label) {
            let first = r.nbest.first().map_or("", |h| h.text.as_str());
            if channel
                .heard()
                .sentence(first)
                .is_some_and(|h| h.label == actual)
            {
                report.heard.heard += 1;
                if r.label != actual || rejected(r) {
                    report.heard.not_taken += 1;
                }
            }
        }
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
            // No hypothesis at all for unrelated speech is a rejection too.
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
            "overall: {}/{} correct ({:.1}%); unrelated rejected: {r}/{t} ({:.1}%); \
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
            "right and accepted: {}; unrelated rejected: {} (95% Wilson intervals)",
            share(self.right_and_accepted(), self.total()),
            share(r, t)
        )?;
        writeln!(
            f,
            "by condition (right and accepted; labels right; unrelated rejected):"
        )?;
        for (name, s) in self.conditions() {
            writeln!(
                f,
                "  {name:<10} {:>3}/{:<3} {:>6.1}%   right: {}/{}   unrelated rejected: {}/{}",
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
            "commands heard word for word (the 1-best a sentence of their class, fillers \
             aside): {}; heard word for word and rejected anyway: {}",
            self.heard.heard, self.heard.not_taken
        )?;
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
    use crate::speech::manifest::{by_label, read_manifest};
    use crate::speech::replay::{write_sidecar, Sidecar};
    use crate::speech::{Backend, Hypothesis, SpeechChannel};

    /// A manifest in `dir` of `(file, speaker, label, text, heard)` rows, each file a sidecar
    /// whose one hypothesis is `heard`.
    fn replayed(dir: &Path, rows: &[(&str, &str, &str, &str, &str)]) -> Vec<Item> {
        let mut manifest = String::from("file\tspeaker\tlabel\ttext\n");
        for (file, spk, label, text, heard) in rows {
            manifest.push_str(&format!("{file}\t{spk}\t{label}\t{text}\n"));
            let wav = dir.join(file);
            std::fs::create_dir_all(wav.parent().unwrap()).unwrap();
            let s = Sidecar {
                backend: "test".into(),
                nbest: vec![Hypothesis::new(*heard, None)],
                domain: None,
            };
            write_sidecar(&wav, &s).unwrap();
        }
        let m = dir.join("manifest.tsv");
        std::fs::write(&m, manifest).unwrap();
        read_manifest(&m).unwrap()
    }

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
        let items = replayed(dir.path(), &rows);
        assert_eq!(items[3].label, None);
        let classes = by_label(&items);
        assert_eq!(classes.len(), 3);
        assert_eq!(classes[&Label::GET][0].text, "pick it up");
        let mut ch = SpeechChannel::new(Backend::Replay).unwrap();
        let r = evaluate(&mut ch, &items);
        assert_eq!((r.correct(), r.total()), (2, 3));
        assert_eq!(
            r.matrix[Label::GET.index()][Label::GO_HOME.index()].count,
            1
        );
        // One hypothesis each: "go left" is a sentence heard word for word, taken at 1 (the
        // 1-best rule alone gives just under 1 for an exact sentence far from others).
        let exact = r.matrix[Label::GO_LEFT.index()][Label::GO_LEFT.index()].average();
        assert_eq!(exact, 1.0);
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
            text.contains("right and accepted: 2/3 = 66.7% (20.8-93.9%); unrelated rejected: 1/1 = 100.0% (20.7-100.0%)"),
            "{text}"
        );
    }

    #[test]
    fn commands_heard_word_for_word_are_counted_and_taken() {
        let dir = tempfile::tempdir().unwrap();
        let rows = [
            // Fillers and a phrasing DOCKS lacks: the 1-best rule alone rejects it.
            (
                "a/go_left-1.wav",
                "go_left",
                "um okay so well hey robot could you please just move over to the left now",
            ),
            ("a/drop-1.wav", "drop", "drop"),
            // A command word in an unrelated sentence is not a command heard.
            ("a/ood-1.wav", "ood", "go get the mail"),
        ];
        let rows = rows.map(|(file, label, heard)| (file, "a", label, heard, heard));
        let items = replayed(dir.path(), &rows);
        let run = |heard_word_for_word| {
            let params = crate::speech::ConfidenceParams {
                heard_word_for_word,
                ..Default::default()
            };
            let mut ch = SpeechChannel::new(Backend::Replay)
                .unwrap()
                .with_params(params);
            evaluate(&mut ch, &items)
        };
        let without = run(None);
        assert_eq!(
            without.heard,
            HeardCount {
                heard: 2,
                not_taken: 1
            }
        );
        assert_eq!(without.right_and_accepted(), 1);
        let with = run(Some(1));
        assert_eq!(
            with.heard,
            HeardCount {
                heard: 2,
                not_taken: 0
            }
        );
        assert_eq!(with.right_and_accepted(), 2);
        assert_eq!(with.ood_rejection(), (1, 1));
        assert!(with.results[2]
            .2
            .as_ref()
            .is_some_and(|r| r.heard.is_none()));
        let (_, _, r) = &with.results[0];
        assert_eq!(
            r.as_ref()
                .and_then(|r| r.heard.as_ref())
                .map(|h| h.sentence.as_str()),
            Some("move over to the left")
        );
        assert!(with
            .to_string()
            .contains("fillers aside): 2; heard word for word and rejected anyway: 0"));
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
