//! Trainer profiles (the paper's future work: "trainers with different teaching
//! characteristics"): a TOML file describes who advises and how, and runs as a condition.
//!
//! ```toml
//! name = "parent"            # default: the file's stem
//! theta_min = 0.25           # θmin of the agents taught by this trainer
//! method = "neuron"          # fusion of advice given both ways: neuron, model, iop or reliability
//!
//! [advice]
//! rate = 0.5                 # probability of advice at a step
//! half_life = 100            # episodes after which the rate has halved (omit: constant)
//! floor = 0.05               # the rate never decays below this
//! wrong = 0.05               # share of advice that means another action than the best one
//! latency = 1                # steps between the state advised on and the advice's arrival
//!
//! [ways]                     # how advice is given, weighted (need not sum to 1)
//! speech = 0.2
//! gesture = 0.2
//! both = 0.6
//!
//! [recordings]               # relative to this file (default: the experiment's own pools)
//! speech_manifest = "../../recordings/speech/manifest.tsv"
//! gesture_dir = "../../recordings/gestures/test"
//! ```

use std::path::{Path, PathBuf};
use std::sync::Arc;

use serde::Deserialize;

use super::condition::Condition;
use super::pool::{Channel, Pools};
use super::trainer::{AdviceRate, RecordedTrainer, Way, DEFAULT_ADVICE_RATE};
use crate::error::InputError;
use crate::fusion::{Fuser, Method};

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct File {
    name: Option<String>,
    theta_min: Option<f64>,
    #[serde(default = "neuron")]
    method: Method,
    #[serde(default)]
    advice: AdviceSection,
    ways: Option<WaysSection>,
    #[serde(default)]
    recordings: RecordingsSection,
}

fn neuron() -> Method {
    Method::Neuron
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields, default)]
struct AdviceSection {
    rate: f64,
    half_life: Option<f64>,
    floor: f64,
    wrong: f64,
    latency: u32,
}

impl Default for AdviceSection {
    /// The paper's trainer: advice at 0.3 of the steps (§V), always right, on time.
    fn default() -> Self {
        AdviceSection {
            rate: DEFAULT_ADVICE_RATE,
            half_life: None,
            floor: 0.0,
            wrong: 0.0,
            latency: 0,
        }
    }
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields, default)]
struct WaysSection {
    speech: f64,
    gesture: f64,
    both: f64,
}

impl Default for WaysSection {
    fn default() -> Self {
        WaysSection {
            speech: 0.0,
            gesture: 0.0,
            both: 0.0,
        }
    }
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct RecordingsSection {
    speech_manifest: Option<PathBuf>,
    gesture_dir: Option<PathBuf>,
}

/// The profile files named: files as given, folders' `*.toml` in name order.
pub fn files(paths: &[PathBuf]) -> Result<Vec<PathBuf>, InputError> {
    super::expand_folders(
        paths,
        |name| name.ends_with(".toml"),
        "no trainer profile (*.toml) in this folder",
    )
}

/// The line (1-based) of a byte offset.
fn line_of(text: &str, offset: usize) -> usize {
    text[..offset.min(text.len())].matches('\n').count() + 1
}

/// Reads a trainer profile into a condition named `profile:NAME`, its pools from `pools`.
pub fn load(path: &Path, pools: &Pools) -> Result<Condition, InputError> {
    let text = crate::io::read_text(path).map_err(|e| InputError::io(path, &e))?;
    let f: File = toml::from_str(&text).map_err(|e| {
        let msg = e.message().to_string();
        match e.span() {
            Some(s) => InputError::at_line(path, line_of(&text, s.start), msg),
            None => InputError::new(path, msg),
        }
    })?;
    let bad = |m: String| InputError::new(path, m);
    let unit = |key: &str, v: f64| {
        if (0.0..=1.0).contains(&v) {
            Ok(v)
        } else {
            Err(bad(format!("{key} = {v}: expected a number in [0, 1]")))
        }
    };
    let a = &f.advice;
    let rate = AdviceRate {
        rate: unit("advice.rate", a.rate)?,
        half_life: match a.half_life {
            Some(h) if h.is_finite() && h > 0.0 => Some(h),
            Some(h) => {
                return Err(bad(format!(
                    "advice.half_life = {h}: expected episodes > 0"
                )))
            }
            None => None,
        },
        floor: unit("advice.floor", a.floor)?,
    };
    let wrong = unit("advice.wrong", a.wrong)?;
    let theta_min = f.theta_min.map(|t| unit("theta_min", t)).transpose()?;
    let w = f.ways.unwrap_or(WaysSection {
        both: 1.0,
        ..WaysSection::default()
    });
    let ways: Vec<(Way, f64)> = [
        (Way::Speech, w.speech),
        (Way::Gesture, w.gesture),
        (Way::Both, w.both),
    ]
    .into_iter()
    .filter(|(_, x)| *x != 0.0)
    .collect();
    if ways.is_empty() || ways.iter().any(|(_, x)| !(x.is_finite() && *x > 0.0)) {
        return Err(bad(
            "[ways]: expected speech, gesture and both weights ≥ 0, at least one > 0".into(),
        ));
    }
    let dir = path.parent().unwrap_or(Path::new("."));
    let uses = |way: Way| ways.iter().any(|(w, _)| *w == way || *w == Way::Both);
    let load = |way: Way, channel: Channel, rel: &Option<PathBuf>| {
        if !uses(way) {
            return Ok(None);
        }
        let source = rel.as_ref().map(|r| dir.join(r));
        let pool = pools.pool(channel, source.as_deref());
        Ok(Some(pool.map_err(|e| bad(e.to_string()))?.recognitions()))
    };
    let speech = load(Way::Speech, Channel::Speech, &f.recordings.speech_manifest)?;
    let gesture = load(Way::Gesture, Channel::Gesture, &f.recordings.gesture_dir)?;
    let name = f.name.unwrap_or_else(|| {
        path.file_stem()
            .map_or("trainer".into(), |s| s.to_string_lossy().into_owned())
    });
    Ok(Condition {
        name: format!("profile:{name}"),
        theta_min,
        trainer: Arc::new(RecordedTrainer::new(
            rate,
            wrong,
            ways,
            speech,
            gesture,
            Fuser::new(f.method),
            a.latency,
        )),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_shipped_profiles_load() {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/trainers");
        let files = files(&[dir]).unwrap();
        assert_eq!(files.len(), 5);
        let pools = Pools::bundled();
        let names: Vec<String> = files
            .iter()
            .map(|f| load(f, &pools).unwrap().name)
            .collect();
        assert!(names.iter().all(|n| n.starts_with("profile:")), "{names:?}");
    }

    #[test]
    fn bad_profiles_name_the_file_and_line() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("t.toml");
        let pools = Pools::bundled();
        for (text, expect) in [
            ("name = \"x\"\n[advice]\nrate = 2.0\n", "advice.rate = 2"),
            ("[advice]\nrat = 0.3\n", ":2:"),
            ("method = \"vote\"\n", ":1:"),
            ("[ways]\nspeech = 0\n", "[ways]"),
            ("[advice]\nhalf_life = -3\n", "half_life"),
        ] {
            std::fs::write(&p, text).unwrap();
            let e = load(&p, &pools).unwrap_err().to_string();
            assert!(e.contains("t.toml") && e.contains(expect), "{text:?}: {e}");
        }
    }
}
