//! Google Cloud Speech-to-Text v1, `speech:recognize` REST: LINEAR16 at 16 kHz, up to 10
//! alternatives — the cloud ASR the paper used (Google Voice Search) in today's form.
//!
//! The API key goes in the `X-Goog-Api-Key` header, never in the URL, and every error message
//! is scrubbed of it.

use serde_json::{json, Value};

use super::audio::{Audio, SAMPLE_RATE};
use super::hint::VocabularyHint;
use super::http;
use super::recognizer::{BackendConfig, Hypothesis, Recognizer};
use super::{SpeechError, NBEST};

/// Google's v1 endpoint.
pub const DEFAULT_ENDPOINT: &str = "https://speech.googleapis.com/v1/speech:recognize";

pub struct Google {
    agent: ureq::Agent,
    endpoint: String,
    key: String,
    language: String,
    /// `speechContexts` phrases, when a vocabulary hint is on.
    phrases: Option<Vec<String>>,
}

impl Google {
    pub fn new(config: &BackendConfig) -> Result<Google, SpeechError> {
        let endpoint = config
            .google_endpoint
            .clone()
            .unwrap_or_else(|| DEFAULT_ENDPOINT.to_string());
        // A generic GOOGLE_API_KEY may belong to anything of the user's: it goes to Google only.
        let official = endpoint.starts_with("https://speech.googleapis.com/");
        let key = config
            .google_api_key
            .clone()
            .or_else(|| config.google_generic_key.clone().filter(|_| official))
            .ok_or_else(|| {
                SpeechError::Setup(format!(
                    "google: no API key for {endpoint}; set APPRENTICE_GOOGLE_API_KEY \
                     (GOOGLE_API_KEY is sent to Google's own endpoint only)"
                ))
            })?;
        Ok(Google {
            agent: http::agent(config.timeout()),
            endpoint,
            key,
            language: config.language().to_string(),
            phrases: None,
        })
    }

    /// Sends `hint`'s phrases as the request's speech context (none: no `speechContexts`).
    pub fn with_hint(self, hint: Option<VocabularyHint>) -> Google {
        Google {
            phrases: hint.map(|h| h.phrases),
            ..self
        }
    }

    /// The request body of the REST API.
    pub fn request_body(&self, audio: &Audio) -> Value {
        let pcm: Vec<u8> = audio.samples.iter().flat_map(|s| s.to_le_bytes()).collect();
        let mut config = json!({
            "encoding": "LINEAR16",
            "sampleRateHertz": SAMPLE_RATE,
            "languageCode": self.language,
            "maxAlternatives": NBEST,
        });
        if let Some(phrases) = &self.phrases {
            config["speechContexts"] = json!([{ "phrases": phrases }]);
        }
        json!({ "config": config, "audio": { "content": http::base64(&pcm) } })
    }
}

/// The hypotheses of a `RecognizeResponse`: the alternatives of the first result, each
/// followed by the best transcript of any later results (long utterances come in pieces).
pub fn parse_response(body: &str) -> Result<Vec<Hypothesis>, SpeechError> {
    let bad = |m: &str| SpeechError::backend("google", m);
    let v: Value = serde_json::from_str(body)
        .map_err(|e| bad(&format!("malformed JSON in the reply: {e}")))?;
    if !v.is_object() {
        return Err(bad("malformed reply: expected a JSON object"));
    }
    let results = match v.get("results") {
        None => return Err(bad("empty result: nothing was recognised")),
        Some(Value::Array(r)) => r,
        Some(_) => return Err(bad("malformed reply: `results` is not a list")),
    };
    let alternatives = |r: &Value| -> Result<Vec<Hypothesis>, SpeechError> {
        let alts = r
            .get("alternatives")
            .and_then(Value::as_array)
            .ok_or_else(|| bad("malformed reply: a result without `alternatives`"))?;
        alts.iter()
            .map(|a| {
                let text = a
                    .get("transcript")
                    .and_then(Value::as_str)
                    .ok_or_else(|| bad("malformed reply: an alternative without `transcript`"))?;
                Ok(Hypothesis::new(
                    text.trim(),
                    a.get("confidence").and_then(Value::as_f64),
                ))
            })
            .collect()
    };
    let Some(first) = results.first() else {
        return Err(bad("empty result: nothing was recognised"));
    };
    let mut rest = String::new();
    for r in &results[1..] {
        if let Some(top) = alternatives(r)?.into_iter().next() {
            rest.push(' ');
            rest.push_str(&top.text);
        }
    }
    let hyps: Vec<Hypothesis> = alternatives(first)?
        .into_iter()
        .map(|h| Hypothesis::new(format!("{}{rest}", h.text), h.score))
        .filter(|h| !h.text.trim().is_empty())
        .collect();
    if hyps.is_empty() {
        return Err(bad("empty result: nothing was recognised"));
    }
    Ok(hyps)
}

impl Recognizer for Google {
    fn name(&self) -> &'static str {
        "google"
    }

    fn recognize(&mut self, audio: &Audio) -> Result<Vec<Hypothesis>, SpeechError> {
        let key = Some(self.key.as_str());
        let body = serde_json::to_vec(&self.request_body(audio)).expect("JSON always serialises");
        let sent = self
            .agent
            .post(&self.endpoint)
            .header("X-Goog-Api-Key", &self.key)
            .header("Content-Type", "application/json")
            .send(&body[..]);
        let text = http::reply_text("google", &self.endpoint, sent, key)?;
        parse_response(&text)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::speech::http::test_server::{dead_url, start, Reply};
    use crate::speech::{Backend, HintChoice, Lexicon, SpeechChannel};
    use std::time::Duration;

    const KEY: &str = "sekrit-key-123";

    fn google(endpoint: &str) -> Google {
        Google::new(&BackendConfig {
            google_endpoint: Some(endpoint.to_string()),
            google_api_key: Some(KEY.into()),
            timeout: Some(Duration::from_millis(1500)),
            ..BackendConfig::default()
        })
        .unwrap()
    }

    fn audio() -> Audio {
        Audio {
            samples: vec![1, -2, 300, 4],
        }
    }

    #[test]
    fn a_documented_reply_gives_the_alternatives_in_order() {
        let reply = r#"{"results": [{"alternatives": [
            {"transcript": "go left", "confidence": 0.92},
            {"transcript": "go lift"}, {"transcript": "goal left"}]}],
            "totalBilledTime": "1s"}"#;
        let (url, rx) = start(vec![Reply::new(200, reply)]);
        let mut g = google(&format!("{url}/v1/speech:recognize"));
        let n = g.recognize(&audio()).unwrap();
        assert_eq!(
            n.iter().map(|h| h.text.as_str()).collect::<Vec<_>>(),
            ["go left", "go lift", "goal left"]
        );
        assert_eq!(n[0].score, Some(0.92));
        let req = rx.recv().unwrap();
        assert!(
            req.head.starts_with("POST /v1/speech:recognize "),
            "{}",
            req.head
        );
        assert!(req
            .head
            .to_ascii_lowercase()
            .contains(&format!("x-goog-api-key: {KEY}")));
        assert!(
            !req.head.lines().next().unwrap().contains(KEY),
            "the key is not in the URL"
        );
        let body: Value = serde_json::from_slice(&req.body).unwrap();
        assert_eq!(body["config"]["encoding"], "LINEAR16");
        assert_eq!(body["config"]["sampleRateHertz"], 16000);
        assert_eq!(body["config"]["maxAlternatives"], 10);
        assert_eq!(
            body["audio"]["content"],
            http::base64(&[1, 0, 254, 255, 44, 1, 4, 0])
        );
    }

    /// The `speechContexts` a server receives through the product's path (`speech::build`)
    /// with the given hint (`Value::Null` when the request has none).
    fn contexts_sent(hint: HintChoice) -> Value {
        let reply = r#"{"results": [{"alternatives": [{"transcript": "go left"}]}]}"#;
        let (url, rx) = start(vec![Reply::new(200, reply)]);
        let config = BackendConfig {
            google_endpoint: Some(url),
            google_api_key: Some(KEY.into()),
            timeout: Some(Duration::from_millis(1500)),
            hint,
            ..BackendConfig::default()
        };
        let mut ch =
            SpeechChannel::with_config(Backend::Google, &config, Lexicon::bundled().clone())
                .unwrap();
        ch.recognize_audio(&audio()).unwrap();
        let body: Value = serde_json::from_slice(&rx.recv().unwrap().body).unwrap();
        body["config"]["speechContexts"].clone()
    }

    #[test]
    fn the_speech_context_is_the_lexicons_short_commands_or_the_users_or_none() {
        assert_eq!(
            contexts_sent(HintChoice::default()),
            json!([{"phrases": ["go left", "go right", "go home", "get", "drop", "clean", "abort"]}])
        );
        assert_eq!(
            contexts_sent(HintChoice::Text("wipe it, halt".into())),
            json!([{"phrases": ["wipe it", "halt"]}])
        );
        assert_eq!(contexts_sent(HintChoice::Off), Value::Null);
    }

    #[test]
    fn a_long_utterance_in_several_results_is_joined() {
        let body = r#"{"results": [
            {"alternatives": [{"transcript": "go to the", "confidence": 0.8}, {"transcript": "go to a"}]},
            {"alternatives": [{"transcript": "left side"}, {"transcript": "lift side"}]}]}"#;
        let n = parse_response(body).unwrap();
        assert_eq!(n[0], Hypothesis::new("go to the left side", Some(0.8)));
        assert_eq!(n[1].text, "go to a left side");
    }

    #[test]
    fn http_errors_are_clear_and_never_show_the_key() {
        let cases = [
            (
                401,
                r#"{"error": {"code": 401, "message": "API key not valid sekrit-key-123", "status": "UNAUTHENTICATED"}}"#,
                "HTTP 401, the API key was rejected",
            ),
            (
                429,
                r#"{"error": {"code": 429, "message": "Quota exceeded"}}"#,
                "HTTP 429, rate limited",
            ),
            (500, "oops", "HTTP 500, server error"),
        ];
        for (status, body, expected) in cases {
            let (url, _rx) = start(vec![Reply::new(status, body)]);
            let e = google(&url).recognize(&audio()).unwrap_err().to_string();
            assert!(e.starts_with(&format!("google: {expected}")), "{e}");
            assert!(!e.contains(KEY), "{e}");
        }
    }

    #[test]
    fn malformed_and_empty_replies_are_errors() {
        for (body, expected) in [
            ("{\"results\": [", "malformed JSON"),
            ("{}", "empty result"),
            (
                "{\"results\": [{\"alternatives\": [{\"transcript\": \"\"}]}]}",
                "empty result",
            ),
            ("{\"results\": 7}", "malformed reply"),
        ] {
            let (url, _rx) = start(vec![Reply::new(200, body)]);
            let e = google(&url).recognize(&audio()).unwrap_err().to_string();
            assert!(e.contains(expected), "{body}: {e}");
        }
    }

    #[test]
    fn an_unreachable_or_slow_server_is_an_error_not_a_hang() {
        let e = google(&dead_url())
            .recognize(&audio())
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("google: http://127.0.0.1:"), "{e}");
        let (url, _rx) = start(vec![Reply {
            delay_ms: 4000,
            ..Reply::new(200, "{}")
        }]);
        let e = google(&url).recognize(&audio()).unwrap_err().to_string();
        assert!(e.contains("timed out"), "{e}");
        assert!(!format!(
            "{:?}",
            BackendConfig {
                google_api_key: Some(KEY.into()),
                ..Default::default()
            }
        )
        .contains(KEY));
    }
}
