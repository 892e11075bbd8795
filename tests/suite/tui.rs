//! The trainer screen driven as a person would: in a real terminal (tmux), by keys.

use std::path::Path;
use std::process::Command;
use std::time::{Duration, Instant};

struct Tmux {
    name: String,
}

impl Tmux {
    fn start(name: &str, command: &str) -> Tmux {
        // A tmux server whose last session just ended may still be exiting: try a few times.
        let started = (0..5).any(|attempt| {
            if attempt > 0 {
                std::thread::sleep(Duration::from_millis(200));
            }
            Command::new("tmux")
                .args([
                    "new-session",
                    "-d",
                    "-s",
                    name,
                    "-x",
                    "110",
                    "-y",
                    "36",
                    command,
                ])
                .status()
                .expect("tmux is installed (scripts/setup installs it)")
                .success()
        });
        assert!(started, "tmux new-session {name} failed");
        Tmux {
            name: name.to_string(),
        }
    }

    fn screen(&self) -> String {
        let out = Command::new("tmux")
            .args(["capture-pane", "-p", "-t", &self.name])
            .output()
            .expect("tmux runs");
        String::from_utf8_lossy(&out.stdout).into_owned()
    }

    fn keys(&self, keys: &[&str]) {
        for k in keys {
            let ok = Command::new("tmux")
                .args(["send-keys", "-t", &self.name, k])
                .status()
                .expect("tmux runs")
                .success();
            assert!(ok, "send-keys {k}");
        }
    }

    /// Polls the screen until `pred` holds; fails with the last screen after 30 s.
    fn wait_for(&self, what: &str, pred: impl Fn(&str) -> bool) -> String {
        let start = Instant::now();
        loop {
            let s = self.screen();
            if pred(&s) {
                return s;
            }
            assert!(
                start.elapsed() < Duration::from_secs(30),
                "waiting for {what}; screen:\n{s}"
            );
            std::thread::sleep(Duration::from_millis(50));
        }
    }

    /// Waits for the program to quit (its tmux session ends with it); fails after 20 s.
    fn wait_until_gone(&self) {
        let start = Instant::now();
        while self.alive() {
            assert!(
                start.elapsed() < Duration::from_secs(20),
                "the screen did not quit"
            );
            std::thread::sleep(Duration::from_millis(50));
        }
    }

    fn alive(&self) -> bool {
        Command::new("tmux")
            .args(["has-session", "-t", &self.name])
            .output()
            .map(|o| o.status.success())
            .unwrap_or(false)
    }
}

impl Drop for Tmux {
    fn drop(&mut self) {
        let _ = Command::new("tmux")
            .args(["kill-session", "-t", &self.name])
            .output();
    }
}

#[test]
fn a_trainer_advises_steps_runs_and_quits_and_the_journal_replays() {
    let dir = tempfile::tempdir().unwrap();
    let journal = dir.path().join("s.jsonl");
    let bin = env!("CARGO_BIN_EXE_apprentice");
    let name = format!("apprentice-test-{}", std::process::id());
    let t = Tmux::start(
        &name,
        &format!("{bin} train --seed 3 --journal {}", journal.display()),
    );

    t.wait_for("the table and the next action", |s| {
        s.contains("next action:") && s.contains("[paused]")
    });
    t.keys(&["g"]);
    t.wait_for("the advice pending", |s| {
        s.contains("pending  get for the next step")
    });
    t.keys(&["Space"]);
    t.wait_for("the advised step", |s| {
        s.contains("ep 1 step 1: get (advised)") && s.contains("advice   get 1.00 followed (key)")
    });

    // Run at the fastest speed until an episode has ended, then pause.
    t.keys(&["+", "+", "+", "+", "+", "+", "Enter"]);
    t.wait_for("running", |s| s.contains("[running]"));
    t.wait_for("a finished episode", |s| s.contains("ended:"));
    t.keys(&["Enter"]);
    t.wait_for("paused again", |s| s.contains("[paused]"));
    t.keys(&["s"]);
    t.wait_for("the Q-table saved", |s| s.contains("saved Q-table"));

    t.keys(&["Escape"]);
    t.wait_until_gone();
    assert!(Path::new(&journal.with_extension("qtable.json")).exists());
    let out = Command::new(bin)
        .arg("replay")
        .arg(&journal)
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success() && text.contains("reproduced"),
        "{text}"
    );
}

#[test]
fn the_screen_with_asr_whisper_starts_its_server_says_so_and_stops_it_at_quit() {
    // The stand-in server of tests/suite/whisper_local.rs (no model), a second late to answer.
    let dir = tempfile::tempdir().unwrap();
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let pids = dir.path().join("pids");
    let server = dir.path().join("server");
    std::fs::write(
        &server,
        format!(
            "#!/bin/sh\nSTANDIN_DELAY=1.5 STANDIN_PIDS={} exec python3 {} \"$@\"\n",
            pids.display(),
            root.join("tests/data/whisper-standin").display()
        ),
    )
    .unwrap();
    use std::os::unix::fs::PermissionsExt;
    std::fs::set_permissions(&server, std::fs::Permissions::from_mode(0o755)).unwrap();
    let name = format!("apprentice-test-whisper-{}", std::process::id());
    let t = Tmux::start(
        &name,
        &format!(
            "env -u APPRENTICE_OPENAI_BASE_URL APPRENTICE_WHISPER_SERVER={} {} train --asr whisper --wavs {} --journal {}",
            server.display(),
            env!("CARGO_BIN_EXE_apprentice"),
            root.join("recordings/speech/festival-kal/get-2.wav").display(),
            dir.path().join("s.jsonl").display()
        ),
    );
    t.wait_for("the panel saying it starts", |s| {
        s.contains("starting Whisper…")
    });
    t.wait_for("the server ready", |s| s.contains("whisper: t talk"));
    t.keys(&["w"]);
    t.wait_for("the stand-in's text as advice", |s| {
        s.contains("speech   go_left ")
    });
    let text = std::fs::read_to_string(&pids).unwrap();
    let pids: Vec<&str> = text.lines().collect();
    assert_eq!(pids.len(), 2);
    t.keys(&["q"]);
    t.wait_until_gone();
    // The server and its child are gone once the screen has quit.
    let start = Instant::now();
    let running = |p: &str| {
        std::fs::read_to_string(format!("/proc/{p}/stat")).is_ok_and(|s| {
            s.rsplit_once(") ")
                .is_some_and(|(_, r)| !r.starts_with('Z'))
        })
    };
    while pids.iter().any(|p| running(p)) {
        assert!(
            start.elapsed() < Duration::from_secs(5),
            "the server still runs"
        );
        std::thread::sleep(Duration::from_millis(50));
    }
}

#[test]
fn recorded_speech_and_a_replayed_gesture_reach_the_screen_and_the_journal() {
    let dir = tempfile::tempdir().unwrap();
    let journal = dir.path().join("s.jsonl");
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let wav = root.join("recordings/speech/festival-kal/get-2.wav");
    let gesture = root.join("recordings/gestures/test/go_right-5.csv");
    let bin = env!("CARGO_BIN_EXE_apprentice");
    let name = format!("apprentice-test-channels-{}", std::process::id());
    let t = Tmux::start(
        &name,
        &format!(
            "{bin} train --asr replay --wavs {} --gestures {} --journal {}",
            wav.display(),
            gesture.display(),
            journal.display()
        ),
    );
    t.wait_for("the screen", |s| s.contains("next action:"));
    t.keys(&["w"]);
    t.wait_for("the utterance, fused, and its N-best", |s| {
        s.contains("speech   get ")
            && s.contains("fused    get ")
            && s.contains("← speech")
            && s.contains("\"pick it up\" ≈ \"pick it up\" d 0")
    });
    t.keys(&["f"]);
    t.wait_for("live gesture labels", |s| s.contains("live, t ="));
    t.wait_for("the gesture's advice, fused", |s| {
        s.contains("gesture: go_right")
            && (s.contains("← gesture") || s.contains("← speech + gesture"))
    });
    t.keys(&["q"]);
    t.wait_until_gone();
    let text = std::fs::read_to_string(&journal).unwrap();
    assert!(
        text.contains("get-2.wav") && text.contains("go_right-5.csv"),
        "the journal keeps the inputs"
    );
    replays(&journal);
}

/// `apprentice replay JOURNAL` reproduces it; what it said.
fn replays(journal: &Path) -> String {
    let out = Command::new(env!("CARGO_BIN_EXE_apprentice"))
        .arg("replay")
        .arg(journal)
        .output()
        .unwrap();
    let said = String::from_utf8_lossy(&out.stdout).into_owned();
    assert!(out.status.success(), "{said}");
    said
}

/// Whether the screen shows a drawing in braille (the stick figure, the curve).
fn braille(s: &str) -> usize {
    s.chars()
        .filter(|c| ('\u{2801}'..='\u{28ff}').contains(c))
        .count()
}

#[test]
fn help_theta_method_fast_forward_a_stick_figure_and_the_journal_replayed_in_the_screen() {
    let dir = tempfile::tempdir().unwrap();
    let journal = dir.path().join("s.jsonl");
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let gesture = root.join("recordings/gestures/continuous/session-1.csv");
    let bin = env!("CARGO_BIN_EXE_apprentice");
    let name = format!("apprentice-test-steer-{}", std::process::id());
    let t = Tmux::start(
        &name,
        &format!(
            "{bin} train --seed 5 --asr replay --gestures {} --journal {}",
            gesture.display(),
            journal.display()
        ),
    );
    t.wait_for("the screen", |s| s.contains("[paused]"));

    // The help overlay lists the keys of the table, and closes on Escape without quitting.
    t.keys(&["?"]);
    // Every check in the predicate: a capture may catch the screen halfway through a frame.
    t.wait_for("the help", |s| {
        s.contains("Help: ? or Esc closes")
            && s.contains("θmin − 0.05")
            && s.contains("run 50 episodes, drawn once")
    });
    t.keys(&["Escape"]);
    t.wait_for("the help closed", |s| {
        !s.contains("Help: ?") && s.contains("[paused]")
    });

    // θmin down, the next fusion method, 50 episodes at once.
    t.keys(&["["]);
    t.wait_for("θmin 0.20", |s| {
        s.contains("θmin 0.20") && s.contains("set θmin = 0.20")
    });
    t.keys(&["m"]);
    t.wait_for("the neuron", |s| s.contains("fusion neuron"));
    t.keys(&["F"]);
    t.wait_for("50 episodes, paused again", |s| {
        s.contains("successes") && s.contains("episode 51 ") && s.contains("[paused]")
    });

    // A gesture file plays as a stick figure with its live label; f again stops it.
    t.keys(&["f"]);
    t.wait_for("the stick figure", |s| {
        s.contains("Gesture session-1.csv")
            && s.contains("window")
            && s.contains("playing")
            && braille(s) > 20
    });
    t.keys(&["f"]);
    t.wait_for("the gesture stopped", |s| {
        s.contains("session-1.csv stopped")
    });
    t.keys(&["q"]);
    t.wait_until_gone();

    // The journal in the screen: step, seek to the end, the verdict.
    let name = format!("apprentice-test-replay-{}", std::process::id());
    let t = Tmux::start(&name, &format!("{bin} replay --tui {}", journal.display()));
    t.wait_for("the replay", |s| s.contains("[replay 0/"));
    t.keys(&["Space"]);
    t.wait_for("one event", |s| s.contains("[replay 1/"));
    t.keys(&["Space", "Space", "Space"]);
    t.wait_for("θmin replayed", |s| {
        s.contains("set θmin = 0.20") && s.contains("θmin 0.20  ε")
    });
    t.keys(&[">"]);
    t.wait_for("the next episode", |s| s.contains("episode 51 "));
    t.keys(&["End"]);
    t.wait_for("the verdict", |s| {
        s.contains("[replay: reproduced]")
            && s.contains("episode digests match, and the final Q-table")
            && s.contains("episode 51 ")
    });
    t.keys(&["q"]);
    t.wait_until_gone();
}

/// The level the speech view shows while recording, if it shows one.
fn level_dbfs(s: &str) -> Option<f64> {
    let at = s.find(" dBFS")?;
    let word = s[..at].split_whitespace().last()?;
    word.trim_start_matches(|c: char| c != '-' && !c.is_ascii_digit())
        .parse()
        .ok()
}

#[test]
fn push_to_talk_shows_the_level_then_the_n_best_of_the_utterance() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let status = Command::new(root.join("scripts/virtual-mic"))
        .arg("start")
        .status()
        .expect("run scripts/virtual-mic");
    assert!(status.success(), "scripts/virtual-mic start failed");
    let dir = tempfile::tempdir().unwrap();
    let journal = dir.path().join("s.jsonl");
    let bin = env!("CARGO_BIN_EXE_apprentice");
    let name = format!("apprentice-test-talk-{}", std::process::id());
    let t = Tmux::start(
        &name,
        &format!("{bin} train --journal {}", journal.display()),
    );
    t.wait_for("the screen", |s| s.contains("[paused]"));
    t.keys(&["t"]);
    t.wait_for("the level meter", |s| level_dbfs(s).is_some());
    let played = Command::new("paplay")
        .args(["-d", "apprentice_mic"])
        .arg(root.join("recordings/speech/festival-kal/go_right-1.wav"))
        .spawn()
        .expect("run paplay");
    // While the command plays, the meter reads well above the silent monitor's −120 dBFS.
    t.wait_for("speech on the meter", |s| {
        level_dbfs(s).is_some_and(|db| db > -60.0) && s.contains("recording")
    });
    assert!(played.wait_with_output().unwrap().status.success());
    // The live decoder's partial hypothesis shows before the trainer stops.
    t.wait_for("the partial hypothesis", |s| s.contains("hearing \""));
    t.keys(&["t"]);
    // The N-best list, the command recognised, and the meter gone.
    t.wait_for("the N-best list", |s| {
        s.contains("▶")
            && s.contains("≈ \"")
            && s.contains("speech   go_right")
            && level_dbfs(s).is_none()
    });
    t.keys(&["q"]);
    t.wait_until_gone();
}

#[test]
fn a_missing_or_malformed_start_q_table_is_bad_input_named_before_the_screen_opens() {
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("q.json");
    std::fs::write(&bad, "{\"format\": \"apprentice-qtable\"").unwrap();
    for q in [dir.path().join("none.json"), bad] {
        let out = Command::new(env!("CARGO_BIN_EXE_apprentice"))
            .args(["train", "--qtable"])
            .arg(&q)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{err}");
        assert!(err.contains(&q.display().to_string()), "{err}");
    }
}

/// Sends `q` and returns how long the program took to end.
fn quit_time(t: &Tmux) -> Duration {
    let asked = Instant::now();
    t.keys(&["q"]);
    t.wait_until_gone();
    asked.elapsed()
}

#[test]
fn quitting_while_a_gesture_file_plays_returns_within_2_s_live_and_in_replay() {
    use apprentice::advice::{Advice, Confidence, Label, Modality};
    use apprentice::engine::{Event, Params, Session};
    use apprentice::evidence::{Evidence, FusedEvidence, GestureEvidence};

    let dir = tempfile::tempdir().unwrap();
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    // 28.8 s of skeleton: far longer than the wait allowed.
    let gesture = root.join("recordings/gestures/continuous/session-1.csv");
    let bin = env!("CARGO_BIN_EXE_apprentice");
    let name = format!("apprentice-test-quit-live-{}", std::process::id());
    let t = Tmux::start(
        &name,
        &format!(
            "{bin} train --asr replay --gestures {} --journal {}",
            gesture.display(),
            dir.path().join("live.jsonl").display()
        ),
    );
    t.wait_for("the screen", |s| s.contains("[paused]"));
    t.keys(&["f"]);
    t.wait_for("the file playing", |s| {
        s.contains("Gesture session-1.csv") && s.contains("playing") && braille(s) > 20
    });
    let took = quit_time(&t);
    assert!(took < Duration::from_secs(2), "live: quit took {took:?}");

    // The same file as the evidence of a journalled advice, played by `replay --tui`.
    let journal = dir.path().join("replay.jsonl");
    let mut s = Session::new(1, Params::default(), Some(&journal)).unwrap();
    s.handle(Event::Advise {
        advice: Advice::new(Label::GET, Confidence::new(0.5).unwrap(), Modality::Gesture),
        evidence: Some(Evidence::Fused(Box::new(FusedEvidence {
            method: apprentice::fusion::Method::Model,
            speech: None,
            gesture: Some(GestureEvidence {
                file: gesture.clone(),
                time: Some(20.0),
                label: Label::GET,
                confidence: Confidence::new(0.5).unwrap(),
                counts: [5, 0, 0, 0, 0, 0, 0, 0],
                windows: None,
                stream: None,
            }),
        }))),
    })
    .unwrap();
    s.handle(Event::Step).unwrap();
    s.finish().unwrap();
    let name = format!("apprentice-test-quit-replay-{}", std::process::id());
    let t = Tmux::start(&name, &format!("{bin} replay --tui {}", journal.display()));
    t.wait_for("the replay", |s| s.contains("[replay 0/"));
    t.keys(&["Space"]);
    t.wait_for("the file replaying", |s| {
        s.contains("gesture  replaying") && s.contains("playing") && braille(s) > 20
    });
    let took = quit_time(&t);
    assert!(took < Duration::from_secs(2), "replay: quit took {took:?}");
}

/// A gesture file that ends while a gesture is still under way: the screen's replay asks the
/// emission rule for that gesture's advice at the end of the file, as `classify` does.
#[test]
fn a_gesture_file_ending_mid_gesture_still_gives_its_advice_on_screen() {
    use apprentice::gesture::{import::read_skeleton, GestureModel};
    let dir = tempfile::tempdir().unwrap();
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let model = std::sync::Arc::new(GestureModel::load_default().unwrap());
    let text =
        std::fs::read_to_string(root.join("recordings/gestures/test/go_home-5.csv")).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    let cut = dir.path().join("go_home-cut.csv");
    // The first cut whose advice comes only from the end-of-stream flush.
    let label = (10..lines.len())
        .find_map(|n| {
            std::fs::write(&cut, lines[..n].join("\n") + "\n").unwrap();
            let frames = read_skeleton(&cut).ok()?.frames;
            let mut stream = model.stream();
            if frames
                .iter()
                .any(|f| stream.push(f).is_some_and(|o| o.advice.is_some()))
            {
                return None;
            }
            stream.finish().map(|(_, advice)| advice.label)
        })
        .expect("a cut of the file ends mid-gesture");
    let bin = env!("CARGO_BIN_EXE_apprentice");
    let name = format!("apprentice-test-flush-{}", std::process::id());
    let t = Tmux::start(&name, &format!("{bin} train --gestures {}", cut.display()));
    t.wait_for("the screen", |s| s.contains("next action:"));
    t.keys(&["f"]);
    t.wait_for("the gesture's advice at the end of the file", |s| {
        s.contains(&format!("gesture: {label} "))
    });
    t.keys(&["q"]);
    t.wait_until_gone();
}

#[test]
fn a_live_skeleton_stream_shows_its_figure_and_its_advice_replays_from_the_capture() {
    let dir = tempfile::tempdir().unwrap();
    let journal = dir.path().join("s.jsonl");
    let fifo = dir.path().join("pose");
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let recording =
        std::fs::read_to_string(root.join("recordings/gestures/stream/session-1-60fps.jsonl"))
            .unwrap();
    let bin = env!("CARGO_BIN_EXE_apprentice");
    let name = format!("apprentice-test-stream-{}", std::process::id());
    let t = Tmux::start(
        &name,
        &format!(
            "{bin} train --asr replay --gesture-stream {} --journal {}",
            fifo.display(),
            journal.display()
        ),
    );
    t.wait_for("the stream waiting", |s| {
        s.contains("waiting for a tracker")
    });
    // A tracker: a malformed line, then the recording's first 3 s (its get) in real time.
    let tracker = std::thread::spawn(move || {
        use std::io::Write;
        let mut w = std::fs::OpenOptions::new().write(true).open(&fifo).unwrap();
        writeln!(w, "hello").unwrap();
        let start = Instant::now();
        for line in recording.lines() {
            let v: serde_json::Value = serde_json::from_str(line).unwrap();
            let due = Duration::from_secs_f64(v["t"].as_f64().unwrap());
            if due.as_secs_f64() > 3.0 {
                break;
            }
            if let Some(wait) = due.checked_sub(start.elapsed()) {
                std::thread::sleep(wait);
            }
            writeln!(w, "{line}").unwrap();
        }
    });
    t.wait_for("the live figure, its rate and the skipped line", |s| {
        braille(s) > 20 && s.contains(" fps, last frame") && s.contains("skipped line 1")
    });
    t.wait_for("the stream's advice", |s| s.contains("gesture: get"));
    tracker.join().unwrap();
    t.wait_for("the tracker gone", |s| s.contains("tracker left"));
    t.keys(&["q"]);
    t.wait_until_gone();
    let capture = dir.path().join("s-stream-1.csv");
    assert!(capture.exists(), "the frames are kept next to the journal");
    let text = std::fs::read_to_string(&journal).unwrap();
    assert!(
        text.contains("s-stream-1.csv") && text.contains("\"digest\""),
        "{text}"
    );
    let said = replays(&journal);
    assert!(said.contains("live gesture advice: 1 of 1 found"), "{said}");
}
