//! The trainer screen driven as a person would: in a real terminal (tmux), by keys.

use std::path::Path;
use std::process::Command;
use std::time::{Duration, Instant};

struct Tmux {
    name: String,
}

impl Tmux {
    fn start(name: &str, command: &str) -> Tmux {
        let status = Command::new("tmux")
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
            .expect("tmux is installed (scripts/setup installs it)");
        assert!(status.success());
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
    let s = t.wait_for("the advised step", |s| {
        s.contains("ep 1 step 1: get (advised)")
    });
    assert!(s.contains("1.00 > θmin 0.25: followed"), "{s}");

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
    let s = t.wait_for("the recognised utterance", |s| {
        s.contains("speech   get 0.79")
    });
    assert!(s.contains("fused    get 0.53 from speech"), "{s}");
    t.keys(&["f"]);
    t.wait_for("live gesture labels", |s| s.contains("live, t ="));
    let s = t.wait_for("the gesture's advice", |s| s.contains("gesture: go_right"));
    assert!(
        s.contains("from gesture") || s.contains("from speech + gesture"),
        "{s}"
    );
    t.keys(&["q"]);
    t.wait_until_gone();
    let text = std::fs::read_to_string(&journal).unwrap();
    assert!(
        text.contains("get-2.wav") && text.contains("go_right-5.csv"),
        "the journal keeps the inputs"
    );
    let out = Command::new(bin)
        .arg("replay")
        .arg(&journal)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stdout)
    );
}
