//! Evaluation of the gesture channel: the confusion matrix with average confidences over
//! labelled recordings (paper Fig. 7b) and the accuracy.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use serde::Serialize;

use super::import::read_skeleton;
use super::model::{label_from_file_name, GestureModel, GestureResult};
use crate::advice::Label;
use crate::error::InputError;

/// Counts and summed confidences, rows = true label, columns = predicted label.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct Confusion {
    pub counts: [[usize; 8]; 8],
    pub confidence_sums: [[f64; 8]; 8],
}

impl Confusion {
    pub fn add(&mut self, truth: Label, predicted: Label, confidence: f64) {
        self.counts[truth.index()][predicted.index()] += 1;
        self.confidence_sums[truth.index()][predicted.index()] += confidence;
    }

    pub fn total(&self) -> usize {
        self.counts.iter().flatten().sum()
    }

    pub fn correct(&self) -> usize {
        (0..8).map(|i| self.counts[i][i]).sum()
    }

    /// Share of recordings whose final label is right (0 with none).
    pub fn accuracy(&self) -> f64 {
        let n = self.total();
        if n == 0 {
            0.0
        } else {
            self.correct() as f64 / n as f64
        }
    }

    /// Average confidence of a cell, `None` when empty.
    pub fn average_confidence(&self, truth: Label, predicted: Label) -> Option<f64> {
        let n = self.counts[truth.index()][predicted.index()];
        (n > 0).then(|| self.confidence_sums[truth.index()][predicted.index()] / n as f64)
    }

    /// The matrix as text: each cell `count (average confidence)`, like Fig. 7b.
    pub fn render(&self) -> String {
        let mut s = format!("{:>9} |", "true\\pred");
        for l in Label::GESTURE {
            let _ = write!(s, " {:>10}", l.as_str());
        }
        s.push('\n');
        s.push_str(&"-".repeat(11 + 11 * 8));
        s.push('\n');
        for t in Label::GESTURE {
            let _ = write!(s, "{:>9} |", t.as_str());
            for p in Label::GESTURE {
                match self.average_confidence(t, p) {
                    Some(c) => {
                        let _ = write!(s, " {:>3} ({:.2})", self.counts[t.index()][p.index()], c);
                    }
                    None => {
                        let _ = write!(s, " {:>10}", ".");
                    }
                }
            }
            s.push('\n');
        }
        let _ = writeln!(
            s,
            "accuracy {}/{} = {:.1}%",
            self.correct(),
            self.total(),
            100.0 * self.accuracy()
        );
        s
    }
}

/// The true label of a recording: its label column's, else its file name's.
pub fn true_label(path: &Path, rec: &super::skeleton::Recording) -> Result<Label, InputError> {
    rec.majority_label()
        .or_else(|| label_from_file_name(path))
        .ok_or_else(|| {
            InputError::new(
                path,
                "no ground truth: expected a label column or a file name like go_left-5.csv",
            )
        })
}

/// Classifies every file and fills the confusion matrix.
pub fn evaluate(
    model: &GestureModel,
    files: &[PathBuf],
) -> Result<(Confusion, Vec<(Label, GestureResult)>), InputError> {
    let mut m = Confusion::default();
    let mut results = Vec::with_capacity(files.len());
    for f in files {
        let (truth, _, r) = classified(model, f)?;
        m.add(truth, r.label, r.confidence.value());
        results.push((truth, r));
    }
    Ok((m, results))
}

/// A labelled repetition read and classified: its true label, the recording and the result.
fn classified(
    model: &GestureModel,
    file: &Path,
) -> Result<(Label, super::skeleton::Recording, GestureResult), InputError> {
    let rec = read_skeleton(file)?;
    let truth = true_label(file, &rec)?;
    let r = model.classify_recording(file, &rec);
    Ok((truth, rec, r))
}

/// The ground truth of a recording as performed gestures: each run of frames labelled with
/// the same non-still label, as (label, stroke start, stroke end) in seconds.
pub fn strokes(rec: &super::skeleton::Recording) -> Vec<(Label, f64, f64)> {
    let mut out: Vec<(Label, f64, f64)> = Vec::new();
    let mut prev: Option<Label> = None;
    for f in &rec.frames {
        match f.label {
            Some(l) if l.is_advice() => match out.last_mut() {
                Some(last) if prev == Some(l) => last.2 = f.t,
                _ => out.push((l, f.t, f.t)),
            },
            _ => {}
        }
        prev = f.label;
    }
    out
}

/// A continuous session: the gestures performed and the advice given, with the latency of
/// each advice after the end of its stroke when the sequences line up.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Session {
    pub file: PathBuf,
    pub performed: Vec<Label>,
    pub advised: Vec<Label>,
    /// Advice time − stroke end, seconds, when the advice has as many items as the gestures.
    pub latencies: Vec<f64>,
}

impl Session {
    /// The advice sequence is exactly the performed one.
    pub fn exact(&self) -> bool {
        self.performed == self.advised
    }
}

/// Classifies a recording and lines its advice up with its strokes.
pub fn session(model: &GestureModel, file: &Path) -> Result<Session, InputError> {
    let rec = read_skeleton(file)?;
    let r = model.classify_recording(file, &rec);
    Ok(session_of(file, &rec, &r))
}

/// A recording's [`Session`] from its classification.
fn session_of(file: &Path, rec: &super::skeleton::Recording, r: &GestureResult) -> Session {
    let truth = strokes(rec);
    let latencies = if truth.len() == r.advice.len() {
        truth
            .iter()
            .zip(&r.advice)
            .map(|((_, _, end), (t, _))| t - end)
            .collect()
    } else {
        Vec::new()
    };
    Session {
        file: file.to_path_buf(),
        performed: truth.iter().map(|s| s.0).collect(),
        advised: r.advice.iter().map(|(_, a)| a.label).collect(),
        latencies,
    }
}

/// What `gesture-eval` measures on a folder: single repetitions (Fig. 7b), the sessions of
/// its `continuous/` subfolder, and how soon advice follows a stroke's end.
#[derive(Clone, Debug, Serialize)]
pub struct Report {
    pub dir: PathBuf,
    pub confusion: Confusion,
    pub files: Vec<(Label, GestureResult)>,
    pub sessions: Vec<Session>,
    /// Advice time − stroke end (s), over the right single repetitions and exact sessions.
    pub latencies: Vec<f64>,
}

fn mean(v: impl IntoIterator<Item = f64>) -> Option<f64> {
    let (n, sum) = v
        .into_iter()
        .fold((0usize, 0.0), |(n, s), x| (n + 1, s + x));
    (n > 0).then(|| sum / n as f64)
}

impl Report {
    /// Evaluates a folder of labelled repetitions and its `continuous/` sessions, if any; the
    /// folder's own `session-*` files (a folder of continuous recordings) are sessions too.
    pub fn of_dir(model: &GestureModel, dir: &Path) -> Result<Report, InputError> {
        let is_session = |f: &PathBuf| {
            f.file_stem()
                .and_then(|s| s.to_str())
                .is_some_and(|s| s.starts_with("session"))
        };
        let (mut session_files, files): (Vec<PathBuf>, Vec<PathBuf>) =
            skeleton_files(dir)?.into_iter().partition(is_session);
        // Each single repetition is read and classified once: for the matrix and for its
        // latency as a session of one gesture.
        let mut confusion = Confusion::default();
        let mut results = Vec::with_capacity(files.len());
        let mut singles = Vec::with_capacity(files.len());
        for f in &files {
            let (truth, rec, r) = classified(model, f)?;
            confusion.add(truth, r.label, r.confidence.value());
            singles.push(session_of(f, &rec, &r));
            results.push((truth, r));
        }
        let continuous = dir.join("continuous");
        if continuous.is_dir() {
            session_files.extend(skeleton_files(&continuous)?);
        }
        let sessions = session_files
            .iter()
            .map(|f| session(model, f))
            .collect::<Result<Vec<_>, _>>()?;
        let mut latencies: Vec<f64> = Vec::new();
        for s in &sessions {
            latencies.extend(&s.latencies);
        }
        for s in singles.into_iter().filter(Session::exact) {
            latencies.extend(s.latencies);
        }
        Ok(Report {
            dir: dir.to_path_buf(),
            confusion,
            files: results,
            sessions,
            latencies,
        })
    }

    /// Mean confidence of the gesture repetitions answered right.
    pub fn mean_confidence_right(&self) -> Option<f64> {
        mean(
            self.files
                .iter()
                .filter(|(t, r)| *t == r.label && t.is_advice())
                .map(|(_, r)| r.confidence.value()),
        )
    }

    pub fn sessions_exact(&self) -> usize {
        self.sessions.iter().filter(|s| s.exact()).count()
    }

    pub fn latency_mean(&self) -> Option<f64> {
        mean(self.latencies.iter().copied())
    }

    pub fn latency_max(&self) -> Option<f64> {
        self.latencies.iter().copied().reduce(f64::max)
    }

    /// The reports of several folders as one (the total row of a per-trainer table).
    pub fn merged<'a>(reports: impl IntoIterator<Item = &'a Report>) -> Report {
        let mut total = Report {
            dir: PathBuf::new(),
            confusion: Confusion::default(),
            files: Vec::new(),
            sessions: Vec::new(),
            latencies: Vec::new(),
        };
        for r in reports {
            for i in 0..8 {
                for j in 0..8 {
                    total.confusion.counts[i][j] += r.confusion.counts[i][j];
                    total.confusion.confidence_sums[i][j] += r.confusion.confidence_sums[i][j];
                }
            }
            total.files.extend(r.files.iter().cloned());
            total.sessions.extend(r.sessions.iter().cloned());
            total.latencies.extend(&r.latencies);
        }
        total
    }

    /// The report as one JSON object.
    pub fn to_json(&self) -> serde_json::Value {
        let files: Vec<_> = self
            .files
            .iter()
            .map(|(t, r)| serde_json::json!({"file": r.file, "truth": t, "label": r.label, "confidence": r.confidence, "advice": r.advice}))
            .collect();
        serde_json::json!({
            "dir": self.dir, "accuracy": self.confusion.accuracy(), "confusion": self.confusion,
            "files": files, "mean_confidence_right": self.mean_confidence_right(),
            "sessions": self.sessions, "sessions_exact": self.sessions_exact(),
            "latency_mean": self.latency_mean(), "latency_max": self.latency_max(),
        })
    }

    /// The report as text: the matrix, then sessions and latency.
    pub fn render(&self) -> String {
        let mut s = match self.confusion.total() {
            0 => format!(
                "no single repetitions in {}; its continuous sessions:\n",
                self.dir.display()
            ),
            n => format!(
                "gesture confusion matrix over {n} recordings in {} (count, average \
                 confidence):\n{}",
                self.dir.display(),
                self.confusion.render()
            ),
        };
        if let Some(c) = self.mean_confidence_right() {
            let _ = writeln!(s, "mean confidence of right gesture answers {c:.2}");
        }
        let names = |v: &[Label]| v.iter().map(|l| l.as_str()).collect::<Vec<_>>().join(" ");
        for x in &self.sessions {
            let _ = if x.exact() {
                writeln!(
                    s,
                    "session {}: exact ({} gestures)",
                    x.file.display(),
                    x.performed.len()
                )
            } else {
                writeln!(
                    s,
                    "session {}: WRONG: performed {} | advised {}",
                    x.file.display(),
                    names(&x.performed),
                    names(&x.advised)
                )
            };
        }
        if !self.sessions.is_empty() {
            let _ = writeln!(
                s,
                "sessions exact {}/{}",
                self.sessions_exact(),
                self.sessions.len()
            );
        }
        if let (Some(mean), Some(max)) = (self.latency_mean(), self.latency_max()) {
            let _ = writeln!(
                s,
                "stroke end → advice: mean {mean:+.2} s, max {max:+.2} s over {} gestures",
                self.latencies.len()
            );
        }
        s
    }

    /// One row of the per-trainer table.
    pub fn row(&self, name: &str, role: &str) -> String {
        let c = &self.confusion;
        format!(
            "| {name} | {role} | {}/{} = {:.1} % | {} | {}/{} | {} |",
            c.correct(),
            c.total(),
            100.0 * c.accuracy(),
            self.mean_confidence_right()
                .map_or("–".into(), |x| format!("{x:.2}")),
            self.sessions_exact(),
            self.sessions.len(),
            self.latency_max()
                .map_or("–".into(), |x| format!("{x:+.2} s")),
        )
    }
}

/// The header of the per-trainer table ([`Report::row`]).
pub const TRAINER_TABLE_HEADER: &str = "| trainer | role | single repetitions right | mean confidence (right) | sessions exact | latest advice after stroke end |\n|---|---|---|---|---|---|";

/// The skeleton files of a folder (`.csv`, `.jsonl`, `.txt`), sorted by name.
pub fn skeleton_files(dir: &Path) -> Result<Vec<PathBuf>, InputError> {
    let entries = std::fs::read_dir(dir).map_err(|e| InputError::io(dir, &e))?;
    let mut files: Vec<PathBuf> = entries
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| {
            p.is_file()
                && matches!(
                    p.extension().and_then(|e| e.to_str()),
                    Some("csv" | "jsonl" | "txt")
                )
        })
        .collect();
    files.sort();
    if files.is_empty() {
        return Err(InputError::new(
            dir,
            "no skeleton files: expected .csv, .jsonl or .txt recordings",
        ));
    }
    Ok(files)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn confusion_counts_cells_and_averages_their_confidences() {
        let mut m = Confusion::default();
        m.add(Label::GET, Label::GET, 1.0);
        m.add(Label::GET, Label::GET, 0.6);
        m.add(Label::Still, Label::DROP, 0.4);
        assert_eq!(m.total(), 3);
        assert_eq!(m.correct(), 2);
        assert!((m.accuracy() - 2.0 / 3.0).abs() < 1e-12);
        assert!((m.average_confidence(Label::GET, Label::GET).unwrap() - 0.8).abs() < 1e-12);
        assert_eq!(m.average_confidence(Label::GET, Label::DROP), None);
        let text = m.render();
        assert!(
            text.contains("2 (0.80)") && text.contains("1 (0.40)"),
            "{text}"
        );
        assert!(text.contains("accuracy 2/3 = 66.7%"));
    }
}
