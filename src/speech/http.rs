//! What the HTTP backends share: an agent with a timeout, and errors that say what went
//! wrong (unreachable, timeout, 401, 429, 5xx, malformed JSON) without ever showing the key.

use std::sync::Arc;
use std::time::Duration;

use super::SpeechError;

/// A blocking HTTP client whose every request gives up after `timeout`; HTTP error statuses
/// are returned as responses, so their bodies can be read. Redirects are never followed: the
/// requests carry a key, which must not travel to another server.
pub fn agent(timeout: Duration) -> ureq::Agent {
    // ring, not ureq's default aws-lc (which takes most of a minute to build): rustls marks
    // ring's provider deprecated only for its lack of post-quantum key exchange, which a
    // recogniser's request does not need.
    #[allow(deprecated)]
    let ring = rustls::crypto::ring::default_provider();
    ureq::Agent::config_builder()
        .timeout_global(Some(timeout))
        .http_status_as_error(false)
        .max_redirects(0)
        .tls_config(
            ureq::tls::TlsConfig::builder()
                .unversioned_rustls_crypto_provider(Arc::new(ring))
                .build(),
        )
        .build()
        .into()
}

/// A server's text made fit for one line of the screen or of stderr: control characters
/// (newlines, escapes) become spaces, runs of spaces one, and it is cut at `max` characters.
pub fn one_line(text: &str, max: usize) -> String {
    let clean: String = text
        .chars()
        .map(|c| if c.is_control() { ' ' } else { c })
        .collect();
    let mut out = clean.split_whitespace().collect::<Vec<_>>().join(" ");
    if let Some((i, _)) = out.char_indices().nth(max) {
        out.truncate(i);
        out.push('…');
    }
    out
}

/// Replaces every occurrence of a secret in a message.
pub fn scrub(message: &str, secret: Option<&str>) -> String {
    match secret {
        Some(s) if !s.is_empty() => message.replace(s, "<hidden>"),
        _ => message.to_string(),
    }
}

/// A transport failure (no reply at all) as a clear error.
pub fn transport_error(
    backend: &'static str,
    url: &str,
    err: &ureq::Error,
    secret: Option<&str>,
) -> SpeechError {
    let what = match err {
        ureq::Error::Timeout(_) => "timed out".to_string(),
        ureq::Error::HostNotFound => "host not found".to_string(),
        ureq::Error::ConnectionFailed => "connection failed".to_string(),
        ureq::Error::Io(e) if e.kind() == std::io::ErrorKind::ConnectionRefused => {
            "connection refused (is the server running?)".to_string()
        }
        ureq::Error::Io(e) if e.kind() == std::io::ErrorKind::TimedOut => "timed out".to_string(),
        other => other.to_string(),
    };
    SpeechError::backend(
        backend,
        one_line(&scrub(&format!("{url}: {what}"), secret), 300),
    )
}

/// The body of a cloud recogniser's reply: no reply at all, a body that cannot be read, or a
/// status other than 200 is a clear error for the utterance.
pub fn reply_text(
    backend: &'static str,
    url: &str,
    sent: Result<ureq::http::Response<ureq::Body>, ureq::Error>,
    secret: Option<&str>,
) -> Result<String, SpeechError> {
    let mut resp = sent.map_err(|e| transport_error(backend, url, &e, secret))?;
    let status = resp.status().as_u16();
    let text = resp
        .body_mut()
        .read_to_string()
        .map_err(|e| transport_error(backend, url, &e, secret))?;
    if status != 200 {
        return Err(status_error(backend, status, &text, secret));
    }
    Ok(text)
}

/// An HTTP error status as a clear error, with the server's own message when it gave one.
pub fn status_error(
    backend: &'static str,
    status: u16,
    body: &str,
    secret: Option<&str>,
) -> SpeechError {
    let meaning = match status {
        400 => "bad request",
        401 | 403 => "the API key was rejected",
        404 => "no such endpoint",
        429 => "rate limited or out of quota; try again later",
        300..=399 => "a redirect, not followed (the request carries the API key)",
        500..=599 => "server error",
        _ => "unexpected status",
    };
    // Both Google and OpenAI-style servers answer {"error": {"message": "..."}}.
    let detail = serde_json::from_str::<serde_json::Value>(body)
        .ok()
        .and_then(|v| v.pointer("/error/message")?.as_str().map(str::to_string))
        .map(|m| format!(": {m}"))
        .unwrap_or_default();
    SpeechError::backend(
        backend,
        one_line(
            &scrub(&format!("HTTP {status}, {meaning}{detail}"), secret),
            300,
        ),
    )
}

/// Standard base64 (RFC 4648, with padding), for Google's `audio.content`.
pub fn base64(bytes: &[u8]) -> String {
    const T: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut out = String::with_capacity(bytes.len().div_ceil(3) * 4);
    for chunk in bytes.chunks(3) {
        let b = [
            chunk[0],
            *chunk.get(1).unwrap_or(&0),
            *chunk.get(2).unwrap_or(&0),
        ];
        let n = (b[0] as u32) << 16 | (b[1] as u32) << 8 | b[2] as u32;
        for i in 0..4 {
            if i <= chunk.len() {
                out.push(T[(n >> (18 - 6 * i) & 63) as usize] as char);
            } else {
                out.push('=');
            }
        }
    }
    out
}

/// A one-connection-at-a-time HTTP server on 127.0.0.1 for the backend tests: it records each
/// request and answers with the next canned response.
#[cfg(test)]
pub mod test_server {
    use std::io::{BufRead, BufReader, Read, Write};
    use std::net::TcpListener;
    use std::sync::mpsc;

    /// A request as the server saw it.
    #[derive(Debug)]
    pub struct Request {
        pub head: String,
        pub body: Vec<u8>,
    }

    /// A canned reply: status, body, and how long to wait before answering.
    pub struct Reply {
        pub status: u16,
        pub body: String,
        pub delay_ms: u64,
        /// Extra header lines, each ending in CRLF.
        pub headers: String,
    }

    impl Reply {
        pub fn new(status: u16, body: &str) -> Reply {
            Reply {
                status,
                body: body.to_string(),
                delay_ms: 0,
                headers: String::new(),
            }
        }
    }

    /// Starts the server; returns its base URL and the channel of received requests.
    pub fn start(replies: Vec<Reply>) -> (String, mpsc::Receiver<Request>) {
        let listener = TcpListener::bind("127.0.0.1:0").expect("bind a local port");
        let url = format!("http://{}", listener.local_addr().expect("local address"));
        let (tx, rx) = mpsc::channel();
        std::thread::spawn(move || {
            for reply in replies {
                let Ok((stream, _)) = listener.accept() else {
                    return;
                };
                let mut reader = BufReader::new(stream);
                let mut head = String::new();
                let mut length = 0usize;
                loop {
                    let mut line = String::new();
                    if reader.read_line(&mut line).unwrap_or(0) == 0 || line == "\r\n" {
                        break;
                    }
                    if let Some(v) = line.to_ascii_lowercase().strip_prefix("content-length:") {
                        length = v.trim().parse().unwrap_or(0);
                    }
                    head.push_str(&line);
                }
                let mut body = vec![0; length];
                let _ = reader.read_exact(&mut body);
                let _ = tx.send(Request { head, body });
                std::thread::sleep(std::time::Duration::from_millis(reply.delay_ms));
                let mut stream = reader.into_inner();
                let _ = write!(
                    stream,
                    "HTTP/1.1 {} X\r\nContent-Type: application/json\r\n{}Content-Length: {}\r\nConnection: close\r\n\r\n{}",
                    reply.status,
                    reply.headers,
                    reply.body.len(),
                    reply.body
                );
            }
        });
        (url, rx)
    }

    /// A URL on 127.0.0.1 where nothing listens.
    pub fn dead_url() -> String {
        let l = TcpListener::bind("127.0.0.1:0").expect("bind a local port");
        let url = format!("http://{}", l.local_addr().expect("local address"));
        drop(l);
        url
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn base64_matches_the_rfc_examples() {
        for (i, o) in [
            ("", ""),
            ("f", "Zg=="),
            ("fo", "Zm8="),
            ("foo", "Zm9v"),
            ("foobar", "Zm9vYmFy"),
        ] {
            assert_eq!(super::base64(i.as_bytes()), o);
        }
    }
}
