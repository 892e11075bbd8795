//! `--asr whisper` starting its own server: the supervision (a free port, waiting until the
//! server answers, stopping it and what it started at the end, a crash said clearly) tested
//! for real with a stand-in server (tests/data/whisper-standin: Python's http.server speaking
//! the documented JSON, no model), so it runs in `cargo test` without the Whisper environment.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};

use apprentice::speech::whisper::{decoder_threads, Whisper};
use apprentice::speech::{Audio, BackendConfig, Lexicon, Recognizer};

fn standin() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/whisper-standin")
}

/// A server command in `dir` that runs the stand-in in `mode` (and `delay` seconds late),
/// writing its process ids to `dir/pids`.
fn server(dir: &Path, mode: &str, delay: f64) -> PathBuf {
    let body = format!(
        "STANDIN_MODE={mode} STANDIN_DELAY={delay} STANDIN_PIDS={} exec python3 {} \"$@\"",
        dir.join("pids").display(),
        standin().display()
    );
    script(&dir.join("server"), &body)
}

/// An executable shell script at `path`.
fn script(path: &Path, body: &str) -> PathBuf {
    std::fs::write(path, format!("#!/bin/sh\n{body}\n")).unwrap();
    use std::os::unix::fs::PermissionsExt;
    std::fs::set_permissions(path, std::fs::Permissions::from_mode(0o755)).unwrap();
    path.to_path_buf()
}

fn config(server: PathBuf, start_timeout: f64) -> BackendConfig {
    BackendConfig {
        whisper_server: Some(server),
        whisper_start_timeout: Some(Duration::from_secs_f64(start_timeout)),
        timeout: Some(Duration::from_secs(10)),
        ..BackendConfig::default()
    }
}

/// The stand-in's process id and its child's, once it has written them.
fn pids(dir: &Path) -> Vec<u32> {
    let deadline = Instant::now() + Duration::from_secs(20);
    loop {
        if let Ok(text) = std::fs::read_to_string(dir.join("pids")) {
            let p: Vec<u32> = text.lines().filter_map(|l| l.parse().ok()).collect();
            if p.len() == 2 {
                return p;
            }
        }
        assert!(
            Instant::now() < deadline,
            "the stand-in wrote no process ids"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// Whether a process runs (a zombie, waiting for its parent, does not).
fn alive(pid: u32) -> bool {
    std::fs::read_to_string(format!("/proc/{pid}/stat"))
        .ok()
        .and_then(|s| Some(s.rsplit_once(") ")?.1.chars().next()? != 'Z'))
        .unwrap_or(false)
}

fn all_gone(pids: &[u32]) -> bool {
    let deadline = Instant::now() + Duration::from_secs(5);
    while pids.iter().any(|p| alive(*p)) {
        if Instant::now() > deadline {
            return false;
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    true
}

fn audio() -> Audio {
    Audio {
        samples: vec![0; 1600],
    }
}

#[test]
fn the_server_is_started_on_a_free_port_waited_for_and_stopped_with_what_it_started() {
    let dir = tempfile::tempdir().unwrap();
    let started = Instant::now();
    let mut w = Whisper::new(
        &config(server(dir.path(), "ok", 1.0), 30.0),
        Lexicon::bundled(),
    )
    .unwrap();
    assert!(
        started.elapsed() >= Duration::from_secs(1),
        "it waited for the server"
    );
    let url = w.server().expect("a server was started").url().to_string();
    assert!(url.starts_with("http://127.0.0.1:"), "{url}");
    assert_eq!(w.recognize(&audio()).unwrap()[0].text, "go left");
    let pids = pids(dir.path());
    assert!(pids.iter().all(|p| alive(*p)));
    // The decoder gets the machine's cores (the latency a trainer waits for).
    let cmdline = std::fs::read_to_string(format!("/proc/{}/cmdline", pids[0])).unwrap();
    let args: Vec<&str> = cmdline.split('\0').collect();
    let threads = args
        .iter()
        .position(|a| *a == "--threads")
        .expect("--threads given");
    assert_eq!(args[threads + 1], decoder_threads().to_string());
    drop(w);
    assert!(all_gone(&pids), "the server and its child are stopped");
    let port = url.rsplit(':').next().unwrap();
    assert!(std::net::TcpStream::connect(format!("127.0.0.1:{port}")).is_err());
}

#[test]
fn a_configured_server_url_is_used_and_nothing_is_started() {
    let w = Whisper::new(
        &BackendConfig {
            openai_base_url: Some("http://127.0.0.1:9".into()),
            ..config(PathBuf::from("/nonexistent/server"), 1.0)
        },
        Lexicon::bundled(),
    )
    .unwrap();
    assert!(w.server().is_none());
}

#[test]
fn a_crash_of_the_server_is_said_with_its_exit_status_and_last_words() {
    let dir = tempfile::tempdir().unwrap();
    let mut w = Whisper::new(
        &config(server(dir.path(), "crash", 0.0), 30.0),
        Lexicon::bundled(),
    )
    .unwrap();
    let pids = pids(dir.path());
    assert_eq!(w.recognize(&audio()).unwrap()[0].text, "go left");
    let e = w.recognize(&audio()).unwrap_err().to_string();
    assert!(
        e.contains("whisper: the server stopped (exit status 7): standin: out of memory"),
        "{e}"
    );
    assert!(w.health().is_err());
    drop(w);
    assert!(
        all_gone(&pids),
        "what the crashed server started is stopped too"
    );
}

#[test]
fn a_missing_environment_is_a_clear_error_naming_the_install_command() {
    let dir = tempfile::tempdir().unwrap();
    let e = Whisper::new(
        &config(server(dir.path(), "fail", 0.0), 30.0),
        Lexicon::bundled(),
    )
    .err()
    .expect("no server")
    .to_string();
    assert!(e.contains("exit status 3"), "{e}");
    assert!(e.contains("install it with: make whisper-install"), "{e}");
    let e = Whisper::new(
        &config(dir.path().join("no-such-server"), 30.0),
        Lexicon::bundled(),
    )
    .err()
    .expect("no server")
    .to_string();
    assert!(
        e.contains("cannot start the server") && e.contains("no-such-server"),
        "{e}"
    );
}

#[test]
fn a_server_that_never_answers_is_given_up_on_and_stopped() {
    // A shell server (it starts in milliseconds, even on a loaded machine) that never listens
    // and keeps a child.
    let dir = tempfile::tempdir().unwrap();
    let pids_file = dir.path().join("pids").display().to_string();
    let mute = script(
        &dir.path().join("mute"),
        &format!("echo $$ >{pids_file}.tmp\nsleep 600 &\necho $! >>{pids_file}.tmp\nmv {pids_file}.tmp {pids_file}\nwait"),
    );
    let started = Instant::now();
    let e = Whisper::new(&config(mute, 1.0), Lexicon::bundled())
        .err()
        .expect("no server")
        .to_string();
    assert!(e.contains("did not answer within 1 s"), "{e}");
    assert!(started.elapsed() < Duration::from_secs(10));
    assert!(all_gone(&pids(dir.path())));
}

fn apprentice(dir: &Path, mode: &str) -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_apprentice"));
    c.env("APPRENTICE_WHISPER_SERVER", server(dir, mode, 0.0))
        .env_remove("APPRENTICE_OPENAI_BASE_URL")
        .env("APPRENTICE_WHISPER_START_TIMEOUT", "30");
    c
}

#[test]
fn recognize_with_asr_whisper_starts_the_server_and_stops_it_at_the_end() {
    let dir = tempfile::tempdir().unwrap();
    let wav =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("recordings/speech/festival-kal/abort-1.wav");
    let out = apprentice(dir.path(), "ok")
        .args([
            "recognize",
            "--asr",
            "whisper",
            "--whisper-model",
            "tiny.en",
        ])
        .arg(&wav)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{stdout}{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(stdout.contains("1. go left"), "{stdout}");
    assert!(stdout.contains("-> go_left"), "{stdout}");
    assert!(all_gone(&pids(dir.path())));
    // A crash at start is the command's error, with the server's words.
    let out = apprentice(dir.path(), "fail")
        .args(["recognize", "--asr", "whisper"])
        .arg(&wav)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success());
    assert!(stderr.contains("make whisper-install"), "{stderr}");
}

#[test]
fn ctrl_c_stops_the_server_too() {
    let dir = tempfile::tempdir().unwrap();
    let manifest = Path::new(env!("CARGO_MANIFEST_DIR")).join("recordings/speech/manifest.tsv");
    let mut child = apprentice(dir.path(), "slow")
        .args(["speech-eval", "--asr", "whisper", "--manifest"])
        .arg(&manifest)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let pids = pids(dir.path());
    // Wait until the server answers (the first request is then under way), then interrupt.
    std::thread::sleep(Duration::from_millis(1500));
    let status = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(status.success());
    let code = child.wait().unwrap().code();
    assert_eq!(code, Some(130), "ended as an interrupted program");
    assert!(all_gone(&pids), "the server and its child are stopped");
}

#[test]
fn the_screens_speech_thread_says_starting_whisper_then_ready_then_the_crash() {
    use apprentice::speech::Backend;
    use apprentice::tui::msg::{ChannelUpdate, Update};
    use apprentice::tui::threads::ChannelThreads;
    let dir = tempfile::tempdir().unwrap();
    let (tx, rx) = crossbeam_channel::unbounded();
    let threads = ChannelThreads::start(
        Backend::Whisper,
        config(server(dir.path(), "crash", 0.5), 30.0),
        None,
        None,
        None,
        dir.path().join("session"),
        tx,
    );
    let next = || loop {
        match rx.recv_timeout(Duration::from_secs(30)).expect("an update") {
            Update::Channel(u) => return u,
            _ => continue,
        }
    };
    assert!(
        matches!(next(), ChannelUpdate::SpeechBusy(t) if t == "starting Whisper…"),
        "the panel says it is starting"
    );
    assert!(matches!(next(), ChannelUpdate::SpeechReady));
    let wav =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("recordings/speech/festival-kal/abort-1.wav");
    threads.say(wav);
    assert!(matches!(next(), ChannelUpdate::SpeechBusy(_)));
    assert!(matches!(next(), ChannelUpdate::Speech { .. }));
    // The server crashed after that answer: the panel says so without waiting for an utterance.
    match next() {
        ChannelUpdate::SpeechFailed(e) => assert!(e.contains("the server stopped"), "{e}"),
        other => panic!("{other:?}"),
    }
    let pids = pids(dir.path());
    drop(threads);
    assert!(
        all_gone(&pids),
        "what the crashed server started is stopped at the end"
    );
}

/// `--asr pocketsphinx+whisper` decodes with the real PocketSphinx and the started server
/// (the stand-in always hears "go left"), and decides from both.
#[test]
fn two_recognisers_decide_together_and_say_which_decided() {
    let dir = tempfile::tempdir().unwrap();
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let recognize = |mode: &str, wav: &str| {
        let out = apprentice(dir.path(), mode)
            .args(["recognize", "--asr", "pocketsphinx+whisper"])
            .arg(root.join(wav))
            .output()
            .unwrap();
        let stdout = String::from_utf8_lossy(&out.stdout).to_string();
        assert!(
            out.status.success(),
            "{stdout}{}",
            String::from_utf8_lossy(&out.stderr)
        );
        stdout
    };
    // Both hear "go left": they agree.
    let agreed = recognize("ok", "recordings/speech/festival-kal/go_left-1.wav");
    assert!(agreed.contains("pocketsphinx: \"go left\""), "{agreed}");
    assert!(agreed.contains("whisper: \"go left\""), "{agreed}");
    assert!(agreed.contains("-> go_left"), "{agreed}");
    assert!(all_gone(&pids(dir.path())));
    // PocketSphinx hears "abort", the server "go left" word for word: the transcript
    // decides, and the panel's lines mark it.
    let heard = recognize("ok", "recordings/speech/festival-kal/abort-1.wav");
    assert!(heard.contains("pocketsphinx: \"abort\""), "{heard}");
    assert!(heard.contains("▶ whisper: \"go left\""), "{heard}");
    assert!(
        heard.contains("second heard a command word for word"),
        "{heard}"
    );
    assert!(heard.contains("-> go_left"), "{heard}");
}
