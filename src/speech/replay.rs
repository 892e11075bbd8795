//! Replay: the N-best list stored next to a recording (`NAME.nbest.json`), so experiments
//! reuse a recogniser's output without running it (or loading its model) again.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::audio::Audio;
use super::recognizer::{Decoded, DomainDecode, Hypothesis, Recognizer};
use super::SpeechError;
use crate::error::InputError;

/// The sidecar file's content.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Sidecar {
    /// The recogniser that produced the list.
    pub backend: String,
    pub nbest: Vec<Hypothesis>,
    /// The domain search's result, when the recogniser ran one (sidecars written before it
    /// existed have none, and replay then falls back to the N-best confidence).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub domain: Option<DomainDecode>,
}

impl Sidecar {
    pub fn new(backend: impl Into<String>, decoded: Decoded) -> Sidecar {
        Sidecar {
            backend: backend.into(),
            nbest: decoded.nbest,
            domain: decoded.domain,
        }
    }
}

/// `dir/NAME.wav` → `dir/NAME.nbest.json`.
pub fn sidecar_path(wav: &Path) -> PathBuf {
    wav.with_extension("nbest.json")
}

/// Reads the sidecar of a recording; missing or malformed files are an [`InputError`].
pub fn read_sidecar(wav: &Path) -> Result<Sidecar, InputError> {
    let path = sidecar_path(wav);
    let text = crate::io::read_text(&path).map_err(|e| {
        if e.kind() == std::io::ErrorKind::NotFound {
            InputError::new(
                &path,
                "no N-best sidecar for this recording; make one with \
                 `apprentice recognize FILE --asr pocketsphinx --save-nbest`",
            )
        } else {
            InputError::io(&path, &e)
        }
    })?;
    serde_json::from_str(&text).map_err(|e| {
        InputError::at_line(
            &path,
            e.line(),
            format!("expected {{\"backend\": …, \"nbest\": [{{\"text\": …, \"score\": …}}]}}: {e}"),
        )
    })
}

/// Writes the sidecar of a recording (atomically), pretty-printed for review.
pub fn write_sidecar(wav: &Path, sidecar: &Sidecar) -> std::io::Result<()> {
    let mut json = serde_json::to_vec_pretty(sidecar).expect("a sidecar always serialises");
    json.push(b'\n');
    crate::io::write_atomic(&sidecar_path(wav), &json)
}

/// The replay recogniser.
pub struct Replay;

impl Recognizer for Replay {
    fn name(&self) -> &'static str {
        "replay"
    }

    fn recognize(&mut self, _audio: &Audio) -> Result<Vec<Hypothesis>, SpeechError> {
        Err(SpeechError::backend(
            "replay",
            "live audio has no sidecar; replay only works on recordings",
        ))
    }

    fn decode_file(&mut self, path: &Path) -> Result<Decoded, SpeechError> {
        let s = read_sidecar(path)?;
        Ok(Decoded {
            nbest: s.nbest,
            domain: s.domain,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sidecars_round_trip_and_replay() {
        let dir = tempfile::tempdir().unwrap();
        let wav = dir.path().join("get-1.wav");
        let s = Sidecar {
            backend: "pocketsphinx".into(),
            nbest: vec![
                Hypothesis::new("pick it up", Some(-1234.0)),
                Hypothesis::new("pick it", None),
            ],
            domain: None,
        };
        write_sidecar(&wav, &s).unwrap();
        assert!(dir.path().join("get-1.nbest.json").exists());
        assert_eq!(read_sidecar(&wav).unwrap(), s);
        assert_eq!(Replay.decode_file(&wav).unwrap().nbest, s.nbest);
    }

    #[test]
    fn missing_and_malformed_sidecars_name_the_file() {
        let dir = tempfile::tempdir().unwrap();
        let wav = dir.path().join("x.wav");
        let e = read_sidecar(&wav).unwrap_err();
        assert!(
            e.path.ends_with("x.nbest.json") && e.message.contains("--save-nbest"),
            "{e}"
        );
        std::fs::write(sidecar_path(&wav), "{\"backend\": \"p\",\n \"nbest\": 3}").unwrap();
        let e = read_sidecar(&wav).unwrap_err();
        assert_eq!(e.line, Some(2), "{e}");
    }

    #[test]
    fn sidecars_keep_the_domain_search_and_old_ones_still_load() {
        let dir = tempfile::tempdir().unwrap();
        let wav = dir.path().join("u.wav");
        let domain = DomainDecode {
            nbest: vec![Hypothesis::new("go left", Some(-4000.0))],
            acoustic: -3822.0,
            frames: 133,
            open_acoustic: -3668.0,
            open_frames: 131,
        };
        let s = Sidecar::new(
            "pocketsphinx",
            Decoded {
                nbest: vec![Hypothesis::new("go left", Some(-27000.0))],
                domain: Some(domain.clone()),
            },
        );
        write_sidecar(&wav, &s).unwrap();
        assert_eq!(Replay.decode_file(&wav).unwrap().domain, Some(domain));
        // A sidecar from before the domain search: no domain, the same N-best.
        std::fs::write(
            sidecar_path(&wav),
            r#"{"backend": "pocketsphinx", "nbest": [{"text": "go left", "score": -1.0}]}"#,
        )
        .unwrap();
        let d = Replay.decode_file(&wav).unwrap();
        assert_eq!((d.nbest.len(), d.domain), (1, None));
    }
}
