//! An OpenAI-compatible `/v1/audio/transcriptions` endpoint (whisper.cpp server,
//! faster-whisper-server, LocalAI, `scripts/whisper-server`): a multipart upload of the WAV,
//! the 1-best text back. It asks for `verbose_json` and keeps the segments' `avg_logprob` and
//! `no_speech_prob` when the server gives them; a reply with only `{"text": …}` is as good.

use serde_json::Value;

use super::audio::Audio;
use super::hint::VocabularyHint;
use super::http;
use super::recognizer::{BackendConfig, Hypothesis, Recognizer};
use super::SpeechError;

/// Where a local whisper.cpp server listens by default.
pub const DEFAULT_BASE_URL: &str = "http://127.0.0.1:8080";

/// OpenAI's own API: the only place a generic `OPENAI_API_KEY` is sent.
pub const OFFICIAL_BASE_URL: &str = "https://api.openai.com";

pub struct OpenAi {
    agent: ureq::Agent,
    url: String,
    key: Option<String>,
    model: String,
    language: String,
    /// The `prompt` form field, when a vocabulary hint is on.
    prompt: Option<String>,
}

impl OpenAi {
    pub fn new(config: &BackendConfig) -> Result<OpenAi, SpeechError> {
        let base = config
            .openai_base_url
            .clone()
            .unwrap_or_else(|| DEFAULT_BASE_URL.to_string());
        let base = base.trim_end_matches('/');
        let base = base.strip_suffix("/v1").unwrap_or(base);
        let official = base == OFFICIAL_BASE_URL;
        Ok(OpenAi {
            agent: http::agent(config.timeout()),
            url: format!("{base}/v1/audio/transcriptions"),
            key: config
                .openai_api_key
                .clone()
                .or_else(|| config.openai_generic_key.clone().filter(|_| official)),
            model: config
                .openai_model
                .clone()
                .unwrap_or_else(|| "whisper-1".into()),
            language: config
                .language()
                .split('-')
                .next()
                .unwrap_or("en")
                .to_string(),
            prompt: None,
        })
    }

    /// Sends `hint`'s prompt with every utterance (none: no `prompt` field).
    pub fn with_hint(self, hint: Option<VocabularyHint>) -> OpenAi {
        OpenAi {
            prompt: hint.map(|h| h.prompt),
            ..self
        }
    }

    /// The multipart/form-data body and its boundary: the WAV file, model, language, format
    /// and the prompt if there is one.
    pub fn multipart(&self, audio: &Audio) -> (String, Vec<u8>) {
        let wav = audio.to_wav_bytes();
        // A fixed-form boundary; the text fields cannot contain it, and the chance of its 28
        // bytes appearing inside the WAV data is negligible.
        let boundary = format!("apprentice-{:016x}", wav.len() as u64 ^ 0x5eed_cafe_f00d);
        let mut body = Vec::with_capacity(wav.len() + 512);
        let fields = [
            ("model", Some(self.model.as_str())),
            ("language", Some(self.language.as_str())),
            ("response_format", Some("verbose_json")),
            ("prompt", self.prompt.as_deref()),
        ];
        for (name, value) in fields.iter().filter_map(|(n, v)| Some((n, (*v)?))) {
            body.extend_from_slice(
                format!(
                    "--{boundary}\r\nContent-Disposition: form-data; name=\"{name}\"\r\n\r\n{value}\r\n"
                )
                .as_bytes(),
            );
        }
        body.extend_from_slice(
            format!(
                "--{boundary}\r\nContent-Disposition: form-data; name=\"file\"; filename=\"utterance.wav\"\r\nContent-Type: audio/wav\r\n\r\n"
            )
            .as_bytes(),
        );
        body.extend_from_slice(&wav);
        body.extend_from_slice(format!("\r\n--{boundary}--\r\n").as_bytes());
        (boundary, body)
    }
}

/// The text of a transcription reply, `{"text": "…"}`, with `verbose_json`'s
/// `segments[].avg_logprob` and `no_speech_prob` when present (each the mean over the
/// segments that have it, weighed by their tokens: a whole utterance's figure).
pub fn parse_response(body: &str) -> Result<Vec<Hypothesis>, SpeechError> {
    let bad = |m: String| SpeechError::backend("openai", m);
    let v: Value =
        serde_json::from_str(body).map_err(|e| bad(format!("malformed JSON in the reply: {e}")))?;
    let text = v
        .get("text")
        .and_then(Value::as_str)
        .ok_or_else(|| bad("malformed reply: expected {\"text\": …}".into()))?;
    let text = text.trim();
    if text.is_empty() {
        return Err(bad("empty result: nothing was recognised".into()));
    }
    let segments = v.get("segments").and_then(Value::as_array);
    let mean = |key: &str| {
        let (sum, weight) = segments?
            .iter()
            .filter_map(|s| {
                let x = s.get(key)?.as_f64().filter(|x| x.is_finite())?;
                let tokens = s
                    .get("tokens")
                    .and_then(Value::as_array)
                    .map_or(0, Vec::len);
                Some((x, tokens.max(1) as f64))
            })
            .fold((0.0, 0.0), |(s, w), (x, n)| (s + x * n, w + n));
        (weight > 0.0).then(|| sum / weight)
    };
    Ok(vec![Hypothesis {
        avg_logprob: mean("avg_logprob"),
        no_speech_prob: mean("no_speech_prob"),
        ..Hypothesis::new(text, None)
    }])
}

impl Recognizer for OpenAi {
    fn name(&self) -> &'static str {
        "openai"
    }

    fn recognize(&mut self, audio: &Audio) -> Result<Vec<Hypothesis>, SpeechError> {
        let key = self.key.as_deref();
        let (boundary, body) = self.multipart(audio);
        let mut req = self.agent.post(&self.url).header(
            "Content-Type",
            format!("multipart/form-data; boundary={boundary}"),
        );
        if let Some(k) = key {
            req = req.header("Authorization", format!("Bearer {k}"));
        }
        let text = http::reply_text("openai", &self.url, req.send(&body[..]), key)?;
        parse_response(&text)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::speech::http::test_server::{dead_url, start, Reply};
    use crate::speech::{Backend, HintChoice, Lexicon, SpeechChannel};
    use std::time::Duration;

    const KEY: &str = "sk-local-test-999";

    fn client(base: &str) -> OpenAi {
        OpenAi::new(&BackendConfig {
            openai_base_url: Some(base.to_string()),
            openai_api_key: Some(KEY.into()),
            timeout: Some(Duration::from_millis(1500)),
            ..BackendConfig::default()
        })
        .unwrap()
    }

    #[test]
    fn the_wav_is_uploaded_as_multipart_and_the_text_returned() {
        let (url, rx) = start(vec![Reply::new(200, r#"{"text": " Pick it up. "}"#)]);
        let audio = Audio {
            samples: vec![5; 320],
        };
        let n = client(&format!("{url}/v1/")).recognize(&audio).unwrap();
        assert_eq!(n, vec![Hypothesis::new("Pick it up.", None)]);
        let req = rx.recv().unwrap();
        assert!(
            req.head.starts_with("POST /v1/audio/transcriptions "),
            "{}",
            req.head
        );
        let head = req.head.to_ascii_lowercase();
        assert!(head.contains("content-type: multipart/form-data; boundary="));
        assert!(head.contains(&format!("authorization: bearer {KEY}")));
        let body = String::from_utf8_lossy(&req.body);
        assert!(body.contains("name=\"model\"\r\n\r\nwhisper-1\r\n"));
        assert!(body.contains("name=\"response_format\"\r\n\r\nverbose_json\r\n"));
        assert!(body.contains("filename=\"utterance.wav\""));
        let wav = audio.to_wav_bytes();
        assert!(
            req.body.windows(wav.len()).any(|w| w == wav),
            "the WAV is in the body"
        );
    }

    /// The `prompt` field a server receives through the product's path (`speech::build`)
    /// with the given hint, `None` when the request has none.
    fn prompt_sent(hint: HintChoice) -> Option<String> {
        let (url, rx) = start(vec![Reply::new(200, r#"{"text": "go left"}"#)]);
        let config = BackendConfig {
            openai_base_url: Some(url),
            timeout: Some(Duration::from_millis(1500)),
            hint,
            ..BackendConfig::default()
        };
        let mut ch =
            SpeechChannel::with_config(Backend::Openai, &config, Lexicon::bundled().clone())
                .unwrap();
        ch.recognize_audio(&Audio {
            samples: vec![0; 160],
        })
        .unwrap();
        let body = String::from_utf8_lossy(&rx.recv().unwrap().body).into_owned();
        let (_, rest) = body.split_once("name=\"prompt\"\r\n\r\n")?;
        Some(
            rest.split_once("\r\n")
                .expect("the field ends")
                .0
                .to_string(),
        )
    }

    #[test]
    fn the_prompt_is_the_lexicons_short_commands_or_the_users_text_or_none() {
        assert_eq!(
            prompt_sent(HintChoice::default()).as_deref(),
            Some("go left, go right, go home, get, drop, clean, abort.")
        );
        assert_eq!(
            prompt_sent(HintChoice::Text("wipe, halt, fetch the mug".into())).as_deref(),
            Some("wipe, halt, fetch the mug")
        );
        assert_eq!(prompt_sent(HintChoice::Off), None);
    }

    #[test]
    fn verbose_json_scores_are_kept_and_a_text_only_reply_still_works() {
        // What scripts/whisper-server (and OpenAI's API) answer to `verbose_json`: two
        // segments, of 4 and 2 tokens, give the token-weighed means.
        let verbose = r#"{"task": "transcribe", "language": "en", "duration": 2.1,
            "text": " Go left, please.",
            "segments": [
                {"id": 0, "text": " Go left,", "tokens": [1, 2, 3, 4],
                 "avg_logprob": -0.3, "no_speech_prob": 0.02, "temperature": 0.0},
                {"id": 1, "text": " please.", "tokens": [5, 6],
                 "avg_logprob": -0.9, "no_speech_prob": 0.08, "temperature": 0.0}]}"#;
        let (url, _rx) = start(vec![
            Reply::new(200, verbose),
            Reply::new(200, r#"{"text": "go left"}"#),
            Reply::new(200, r#"{"text": "go", "segments": [{"text": "go"}]}"#),
        ]);
        let audio = Audio {
            samples: vec![0; 160],
        };
        let mut c = client(&url);
        let h = &c.recognize(&audio).unwrap()[0];
        assert_eq!(h.text, "Go left, please.");
        let lp = h.avg_logprob.unwrap();
        assert!((lp - (4.0 * -0.3 + 2.0 * -0.9) / 6.0).abs() < 1e-12, "{lp}");
        let ns = h.no_speech_prob.unwrap();
        assert!((ns - (4.0 * 0.02 + 2.0 * 0.08) / 6.0).abs() < 1e-12, "{ns}");
        // A server that ignores `verbose_json` and answers with the text alone…
        let h = &c.recognize(&audio).unwrap()[0];
        assert_eq!(
            (h.text.as_str(), h.avg_logprob, h.no_speech_prob),
            ("go left", None, None)
        );
        // …or segments without the scores: the text, no scores made up.
        let h = &c.recognize(&audio).unwrap()[0];
        assert_eq!((h.avg_logprob, h.no_speech_prob), (None, None));
    }

    #[test]
    fn errors_are_clear_and_never_show_the_key() {
        for (status, body, expected) in [
            (
                401,
                r#"{"error": {"message": "Incorrect API key sk-local-test-999"}}"#,
                "HTTP 401, the API key was rejected",
            ),
            (429, r#"{"error": {"message": "slow down"}}"#, "HTTP 429"),
            (500, "", "HTTP 500, server error"),
            (
                400,
                r#"{"error": {"message": "could not read the audio file", "type": "invalid_request_error", "param": "file", "code": null}}"#,
                "HTTP 400, bad request: could not read the audio file",
            ),
            (
                404,
                r#"{"error": {"message": "no such endpoint: /v1/x", "type": "not_found_error"}}"#,
                "HTTP 404, no such endpoint: no such endpoint: /v1/x",
            ),
            (200, "<html>", "malformed JSON"),
            (200, r#"{"text": "  "}"#, "empty result"),
            (200, r#"{"words": []}"#, "malformed reply"),
        ] {
            let (url, _rx) = start(vec![Reply::new(status, body)]);
            let e = client(&url)
                .recognize(&Audio {
                    samples: vec![0; 16],
                })
                .unwrap_err()
                .to_string();
            assert!(
                e.starts_with("openai: ") && e.contains(expected),
                "{status} {body}: {e}"
            );
            assert!(!e.contains(KEY), "{e}");
        }
        let e = client(&dead_url())
            .recognize(&Audio {
                samples: vec![0; 16],
            })
            .unwrap_err();
        assert!(e.to_string().contains("/v1/audio/transcriptions"), "{e}");
    }

    fn key_sent(config: BackendConfig) -> Option<String> {
        let (url, rx) = start(vec![Reply::new(200, r#"{"text": "go left"}"#)]);
        let config = BackendConfig {
            openai_base_url: config.openai_base_url.or(Some(url)),
            timeout: Some(Duration::from_millis(1500)),
            ..config
        };
        OpenAi::new(&config)
            .unwrap()
            .recognize(&Audio {
                samples: vec![0; 16],
            })
            .unwrap();
        let head = rx.recv().unwrap().head.to_ascii_lowercase();
        head.lines()
            .find_map(|l| l.strip_prefix("authorization: bearer "))
            .map(|k| k.trim().to_string())
    }

    #[test]
    fn a_generic_openai_key_goes_to_openai_only() {
        // OPENAI_API_KEY is not sent to a local (or any other) server…
        let generic = BackendConfig {
            openai_generic_key: Some(KEY.into()),
            ..BackendConfig::default()
        };
        assert_eq!(key_sent(generic.clone()), None);
        // …but the project's own variable is, wherever it is configured.
        let own = BackendConfig {
            openai_api_key: Some("sk-own".into()),
            ..generic.clone()
        };
        assert_eq!(key_sent(own).as_deref(), Some("sk-own"));
        // Only OpenAI's own endpoint gets the generic key.
        let official = OpenAi::new(&BackendConfig {
            openai_base_url: Some(format!("{OFFICIAL_BASE_URL}/v1")),
            ..generic.clone()
        })
        .unwrap();
        assert_eq!(official.key.as_deref(), Some(KEY));
        assert_eq!(
            OpenAi::new(&generic).unwrap().key,
            None,
            "the default local URL"
        );
    }

    #[test]
    fn redirects_are_not_followed_and_server_text_is_one_clean_line() {
        let (elsewhere, seen) = start(vec![Reply::new(200, r#"{"text": "go left"}"#)]);
        let (url, _rx) = start(vec![Reply {
            headers: format!("Location: {elsewhere}/v1/audio/transcriptions\r\n"),
            ..Reply::new(307, "")
        }]);
        let e = client(&url)
            .recognize(&Audio {
                samples: vec![0; 16],
            })
            .unwrap_err()
            .to_string();
        assert!(e.contains("HTTP 307, a redirect, not followed"), "{e}");
        assert!(
            seen.recv_timeout(Duration::from_millis(300)).is_err(),
            "the other server got nothing"
        );
        let nasty = format!(
            r#"{{"error": {{"message": "line one\nline two\u001b[2J\u0007 {}"}}}}"#,
            "x".repeat(5000)
        );
        let (url, _rx) = start(vec![Reply::new(500, &nasty)]);
        let e = client(&url)
            .recognize(&Audio {
                samples: vec![0; 16],
            })
            .unwrap_err()
            .to_string();
        assert!(e.contains("line one line two [2J x"), "{e}");
        assert!(!e.chars().any(char::is_control), "{e:?}");
        assert!(e.chars().count() < 400, "{}", e.len());
    }
}
