//! Whisper one flag away: `--asr whisper` is the OpenAI-compatible backend against a server
//! this program starts itself (`scripts/whisper-server`, or `APPRENTICE_WHISPER_SERVER`), on a
//! free port of 127.0.0.1, and stops when it is done with it. When `APPRENTICE_OPENAI_BASE_URL`
//! is set, that server is used and nothing is started.
//!
//! The server runs in a process group of its own (its script's children with it), so that
//! stopping it stops all of it; Drop stops it (the end of the program, an error, a panic), and a
//! handler for SIGINT, SIGTERM and SIGHUP stops every server still running before the program
//! exits (a signal would otherwise end the program without running Drop, and the server, in
//! its own group, would not get the terminal's Ctrl-C).

use std::collections::VecDeque;
use std::io::{BufRead, BufReader};
use std::path::PathBuf;
use std::process::{Child, Command, ExitStatus, Stdio};
use std::sync::{Arc, Mutex, OnceLock};
use std::time::{Duration, Instant};

use super::audio::Audio;
use super::http;
use super::lexicon::Lexicon;
use super::openai::OpenAi;
use super::recognizer::{BackendConfig, Hypothesis, Recognizer};
use super::SpeechError;

/// The Whisper models `scripts/whisper-server` serves.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, clap::ValueEnum)]
pub enum WhisperModel {
    /// 39 M parameters, English only: the faster.
    #[value(name = "tiny.en")]
    TinyEn,
    /// 74 M parameters, multilingual: more held-out commands right and accepted than tiny.en
    /// (docs/speech.md); its latency on 2 cores is not measured yet.
    #[default]
    Base,
}

impl WhisperModel {
    pub fn as_str(self) -> &'static str {
        match self {
            WhisperModel::TinyEn => "tiny.en",
            WhisperModel::Base => "base",
        }
    }
}

impl std::fmt::Display for WhisperModel {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

/// How long a server may take to load its model before it is given up on, unless configured.
pub const DEFAULT_START_TIMEOUT: Duration = Duration::from_secs(120);

/// What to say when the server's environment is missing.
pub const INSTALL_COMMAND: &str = "make whisper-install";

/// How many of the server's last lines of standard error are kept for its error messages.
const LOG_LINES: usize = 20;

/// The process groups of the servers running now, for the signal handler.
fn running() -> &'static Mutex<Vec<i32>> {
    static RUNNING: OnceLock<Mutex<Vec<i32>>> = OnceLock::new();
    RUNNING.get_or_init(Default::default)
}

/// Stops every running server when the program is told to end, then ends it as the signal
/// would have (exit status 128 + the signal). Installed once, with the first server.
fn install_signal_handler() {
    static INSTALLED: OnceLock<()> = OnceLock::new();
    INSTALLED.get_or_init(|| {
        use signal_hook::consts::{SIGHUP, SIGINT, SIGTERM};
        let Ok(mut signals) = signal_hook::iterator::Signals::new([SIGINT, SIGTERM, SIGHUP]) else {
            return;
        };
        let _ = std::thread::Builder::new()
            .name("whisper-signals".into())
            .spawn(move || {
                if let Some(signal) = signals.forever().next() {
                    stop_all();
                    std::process::exit(128 + signal);
                }
            });
    });
}

/// Stops every server still running.
fn stop_all() {
    let groups = running().lock().map(|g| g.clone()).unwrap_or_default();
    for group in groups {
        stop_group(group, Duration::from_secs(2));
    }
}

/// Stops every server still running when dropped. `main` holds one: a server owned by a thread
/// the program does not wait for at its end (the screen's speech thread) is stopped too, also
/// when `main` unwinds from a panic.
pub struct StopServersAtExit;

impl Drop for StopServersAtExit {
    fn drop(&mut self) {
        stop_all();
    }
}

/// SIGTERM to the process group, then SIGKILL if it is still there after `grace`.
fn stop_group(group: i32, grace: Duration) {
    // SAFETY: kill(2) with a negative pid signals a process group; no memory is involved.
    let alive = || unsafe { libc::kill(-group, 0) } == 0;
    unsafe { libc::kill(-group, libc::SIGTERM) };
    let deadline = Instant::now() + grace;
    while alive() && Instant::now() < deadline {
        std::thread::sleep(Duration::from_millis(20));
    }
    if alive() {
        unsafe { libc::kill(-group, libc::SIGKILL) };
    }
}

/// The threads the server's decoder gets: every core, up to 4. An utterance is decoded when
/// it has ended, when nothing else of the program is busy, and decoding is the latency the
/// trainer waits for (base: 1.70 s on one thread of this 2-core machine, 0.90 s on two); the
/// transcripts are the same for any count.
pub fn decoder_threads() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get().min(4))
}

/// A Whisper server this program started and owns: stopped when dropped.
pub struct LocalServer {
    child: Child,
    url: String,
    program: PathBuf,
    /// The last lines the server wrote to standard error (read by a thread of its own).
    log: Arc<Mutex<VecDeque<String>>>,
}

impl LocalServer {
    /// Starts `program --no-install --model MODEL --port PORT --threads N` on a free port of
    /// 127.0.0.1, in a process group of its own; returns at once (see
    /// [`LocalServer::wait_ready`]). N is [`decoder_threads`].
    pub fn spawn(program: PathBuf, model: WhisperModel) -> Result<LocalServer, SpeechError> {
        use std::os::unix::process::CommandExt;
        let port = std::net::TcpListener::bind("127.0.0.1:0")
            .and_then(|l| l.local_addr())
            .map_err(|e| SpeechError::Setup(format!("whisper: no free port on 127.0.0.1: {e}")))?
            .port();
        install_signal_handler();
        let mut child = Command::new(&program)
            .args(["--no-install", "--model", model.as_str(), "--port"])
            .arg(port.to_string())
            .args(["--threads", &decoder_threads().to_string()])
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .process_group(0)
            .spawn()
            .map_err(|e| {
                SpeechError::Setup(format!(
                    "whisper: cannot start the server {}: {e}",
                    program.display()
                ))
            })?;
        if let Ok(mut groups) = running().lock() {
            groups.push(child.id() as i32);
        }
        let log = Arc::new(Mutex::new(VecDeque::new()));
        if let Some(stderr) = child.stderr.take() {
            let log = Arc::clone(&log);
            let _ = std::thread::Builder::new()
                .name("whisper-log".into())
                .spawn(move || {
                    for line in BufReader::new(stderr).lines().map_while(Result::ok) {
                        let Ok(mut log) = log.lock() else { return };
                        if log.len() == LOG_LINES {
                            log.pop_front();
                        }
                        log.push_back(http::one_line(&line, 300));
                    }
                });
        }
        Ok(LocalServer {
            child,
            url: format!("http://127.0.0.1:{port}"),
            program,
            log,
        })
    }

    /// The server's base URL.
    pub fn url(&self) -> &str {
        &self.url
    }

    /// The server's process id (also its process group's).
    pub fn pid(&self) -> u32 {
        self.child.id()
    }

    /// Waits until the server answers `GET /v1/models`; an error (and the server stopped) if
    /// it exits first or does not answer within `timeout`.
    pub fn wait_ready(&mut self, timeout: Duration) -> Result<(), SpeechError> {
        let agent = http::agent(Duration::from_secs(1));
        let models = format!("{}/v1/models", self.url);
        let deadline = Instant::now() + timeout;
        loop {
            self.check()?;
            if let Ok(r) = agent.get(&models).call() {
                if r.status() == 200 {
                    return Ok(());
                }
            }
            if Instant::now() >= deadline {
                self.stop();
                return Err(SpeechError::Setup(format!(
                    "whisper: the server {} did not answer within {} s{}",
                    self.program.display(),
                    timeout.as_secs_f64(),
                    self.last_words()
                )));
            }
            std::thread::sleep(Duration::from_millis(100));
        }
    }

    /// Ok while the server runs; once it has stopped, an error with its exit status and last
    /// words.
    pub fn check(&mut self) -> Result<(), SpeechError> {
        match self.child.try_wait() {
            Ok(None) => Ok(()),
            Ok(Some(status)) => {
                // The log thread may still be reading its last lines.
                std::thread::sleep(Duration::from_millis(50));
                Err(SpeechError::backend(
                    "whisper",
                    format!(
                        "the server stopped ({}){}",
                        exit_text(status),
                        self.last_words()
                    ),
                ))
            }
            Err(e) => Err(SpeechError::backend("whisper", format!("the server: {e}"))),
        }
    }

    /// ": " and the server's last line of standard error, if it wrote one.
    fn last_words(&self) -> String {
        let log = self.log.lock().map(|l| l.clone()).unwrap_or_default();
        log.back().map(|l| format!(": {l}")).unwrap_or_default()
    }

    /// Stops the server and everything it started.
    fn stop(&mut self) {
        let group = self.child.id() as i32;
        if self.child.try_wait().ok().flatten().is_none() {
            stop_group(group, Duration::from_secs(2));
        } else {
            // The server is gone; what it started may not be.
            stop_group(group, Duration::from_millis(200));
        }
        let _ = self.child.wait();
        if let Ok(mut groups) = running().lock() {
            groups.retain(|g| *g != group);
        }
    }
}

impl Drop for LocalServer {
    fn drop(&mut self) {
        self.stop();
    }
}

fn exit_text(status: ExitStatus) -> String {
    use std::os::unix::process::ExitStatusExt;
    match (status.code(), status.signal()) {
        (Some(code), _) => format!("exit status {code}"),
        (None, Some(signal)) => format!("killed by signal {signal}"),
        _ => status.to_string(),
    }
}

/// The server command: `APPRENTICE_WHISPER_SERVER` if configured, else the project's
/// `scripts/whisper-server`.
pub fn server_program(config: &BackendConfig) -> PathBuf {
    config
        .whisper_server
        .clone()
        .unwrap_or_else(|| crate::bundled::project_path("scripts/whisper-server"))
}

/// The recogniser of `--asr whisper`: the OpenAI-compatible client, and the server it
/// started when none was configured.
pub struct Whisper {
    client: OpenAi,
    server: Option<LocalServer>,
}

impl Whisper {
    /// Connects to `APPRENTICE_OPENAI_BASE_URL` when set; else starts the server and waits
    /// until it answers.
    pub fn new(config: &BackendConfig, lexicon: &Lexicon) -> Result<Whisper, SpeechError> {
        let model = config.whisper_model;
        let (server, base) = match &config.openai_base_url {
            Some(url) => (None, url.clone()),
            None => {
                let mut server = LocalServer::spawn(server_program(config), model)?;
                server.wait_ready(
                    config
                        .whisper_start_timeout
                        .unwrap_or(DEFAULT_START_TIMEOUT),
                )?;
                let url = server.url().to_string();
                (Some(server), url)
            }
        };
        let client = OpenAi::new(&BackendConfig {
            openai_base_url: Some(base),
            openai_model: config
                .openai_model
                .clone()
                .or_else(|| Some(model.as_str().into())),
            ..config.clone()
        })?
        .with_hint(config.hint.resolve(lexicon));
        Ok(Whisper { client, server })
    }

    /// The server this recogniser started, if it did.
    pub fn server(&self) -> Option<&LocalServer> {
        self.server.as_ref()
    }
}

impl Recognizer for Whisper {
    fn name(&self) -> &'static str {
        "whisper"
    }

    fn recognize(&mut self, audio: &Audio) -> Result<Vec<Hypothesis>, SpeechError> {
        let e = match self.client.recognize(audio) {
            Ok(h) => return Ok(h),
            Err(e) => e,
        };
        // A server that stopped says so, rather than "connection refused"; one that is crashing
        // may close the connection a moment before it has exited, so it is given that moment.
        let deadline = std::time::Instant::now() + Duration::from_millis(500);
        loop {
            self.health()?;
            if self.server.is_none() || std::time::Instant::now() >= deadline {
                return Err(e);
            }
            std::thread::sleep(Duration::from_millis(20));
        }
    }

    fn health(&mut self) -> Result<(), SpeechError> {
        match &mut self.server {
            Some(s) => s.check(),
            None => Ok(()),
        }
    }
}
