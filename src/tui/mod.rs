//! The trainer's terminal screen (SPEC §7): the table, the robot's next action, each channel's
//! live label and confidence, the advice and whether it passed θmin, and the learning curve.
//!
//! The learner runs on its own thread and reports through a channel; the input reader is
//! another thread; this loop only drains both, updates [`App`] and draws.

pub mod app;
pub mod channels;
pub mod draw;
pub mod worker;

use std::io::IsTerminal;
use std::path::PathBuf;
use std::time::Duration;

use anyhow::Context;
use crossbeam_channel::{select, Receiver, Sender};
use crossterm::event::{self, Event as TermEvent, KeyEventKind};

use app::{App, ChannelStatus, Request};
use worker::{Command, Update};

use crate::channels::ChannelOptions;
use crate::engine::{JournalOptions, Params};
use crate::fusion::Fuser;
use crate::speech::Backend;

/// The bundled recordings a trainer without a microphone or camera can replay.
fn bundled_inputs() -> (Vec<PathBuf>, Vec<PathBuf>) {
    let wavs = crate::speech::eval::read_manifest(&crate::bundled::speech_manifest())
        .map(|items| items.into_iter().map(|i| i.file).collect())
        .unwrap_or_default();
    let mut gestures: Vec<PathBuf> = std::fs::read_dir(crate::bundled::gesture_continuous_dir())
        .into_iter()
        .flatten()
        .flatten()
        .map(|e| e.path())
        .collect();
    gestures.sort();
    gestures.extend(
        crate::gesture::eval::skeleton_files(&crate::bundled::gesture_test_dir())
            .unwrap_or_default(),
    );
    (wavs, gestures)
}

/// What the trainer screen runs: the session, its channels and the recordings it replays.
#[derive(Debug, Clone, Default)]
pub struct ScreenOptions {
    /// Seed of the session.
    pub seed: u64,
    /// Learning and world parameters (validated by the caller).
    pub params: Params,
    /// Session journal (default: sessions/session-<seed>-<n>.jsonl, a new file).
    pub journal: Option<PathBuf>,
    /// Replace an existing `journal` (else it is refused), and journal every step.
    pub journal_options: JournalOptions,
    pub channels: ChannelOptions,
    /// Gesture files replayed with f, in turn (empty: the bundled ones).
    pub gestures: Vec<PathBuf>,
    /// Recordings said with w, in turn (empty: those of the bundled manifest).
    pub wavs: Vec<PathBuf>,
}

fn input_thread() -> Receiver<TermEvent> {
    let (tx, rx) = crossbeam_channel::unbounded();
    std::thread::Builder::new()
        .name("input".into())
        .spawn(move || {
            while let Ok(ev) = event::read() {
                if tx.send(ev).is_err() {
                    break;
                }
            }
        })
        .expect("the input thread starts");
    rx
}

pub fn train(args: ScreenOptions) -> anyhow::Result<()> {
    if !std::io::stdout().is_terminal() {
        anyhow::bail!("the trainer screen needs a terminal; for headless runs use `apprentice script` or `apprentice demo`");
    }
    let params = args.params;
    let journal = args.journal.clone().unwrap_or_else(|| {
        crate::io::first_free(|n| format!("sessions/session-{}-{n}.jsonl", args.seed))
    });
    let save_path = journal.with_extension("qtable.json");
    let (updates_tx, updates) = crossbeam_channel::unbounded();
    let updates_tx_for_channels = updates_tx.clone();
    let (learner, handle) = worker::spawn(
        args.seed,
        params,
        Some(journal.clone()),
        args.journal_options,
        updates_tx,
    )
    .with_context(|| format!("starting the session {}", journal.display()))?;
    let mut app = App::new(Some(journal.display().to_string()));
    app.fuser = Fuser::new(args.channels.fusion);
    let (mut wavs, mut gestures) = (args.wavs.clone(), args.gestures.clone());
    if wavs.is_empty() || gestures.is_empty() {
        let (w, g) = bundled_inputs();
        if wavs.is_empty() {
            wavs = w;
        }
        if gestures.is_empty() {
            gestures = g;
        }
    }
    app.speech = ChannelStatus::Idle(format!(
        "{}; t talk, w recording ({})",
        args.channels.asr,
        wavs.len()
    ));
    app.gesture = ChannelStatus::Idle(format!("f play a file ({})", gestures.len()));
    let stem = journal.with_extension("");
    let mut inputs = Inputs {
        channels: channels::Channels::start(
            args.channels.asr,
            args.channels.gesture_model.clone(),
            stem,
            updates_tx_for_channels,
        ),
        wavs,
        gestures,
        next_wav: 0,
        next_gesture: 0,
    };

    // PocketSphinx loads its model now, before the screen takes the terminal: the library
    // writes to the terminal or exits on a bad model. A failure shows in the speech panel.
    if matches!(args.channels.asr, Backend::Pocketsphinx | Backend::Grammar) {
        let _ = crate::speech::SpeechChannel::new(args.channels.asr);
    }
    let mut terminal = ratatui::init();
    let result = event_loop(
        &mut terminal,
        &mut app,
        &learner,
        &updates,
        &save_path,
        &mut inputs,
    );
    let _ = learner.send(Command::Quit);
    // Drain until the learner has closed the journal.
    while let Ok(u) = updates.recv_timeout(Duration::from_secs(5)) {
        let closed = matches!(u, Update::Closed { .. } | Update::Failed(_));
        app.update(u);
        if closed {
            break;
        }
    }
    ratatui::restore();
    let _ = handle.join();
    result?;
    println!("journal: {}", journal.display());
    if let Some(e) = app.error {
        anyhow::bail!("the session stopped early: {e}");
    }
    Ok(())
}

/// The channels and the recordings they replay in turn.
struct Inputs {
    channels: channels::Channels,
    wavs: Vec<PathBuf>,
    gestures: Vec<PathBuf>,
    next_wav: usize,
    next_gesture: usize,
}

fn next(list: &[PathBuf], i: &mut usize) -> Option<PathBuf> {
    let p = list.get(*i % list.len().max(1))?.clone();
    *i += 1;
    Some(p)
}

fn event_loop(
    terminal: &mut ratatui::DefaultTerminal,
    app: &mut App,
    learner: &Sender<Command>,
    updates: &Receiver<Update>,
    save_path: &std::path::Path,
    inputs: &mut Inputs,
) -> anyhow::Result<()> {
    let input = input_thread();
    learner.send(Command::Delay(app.delay())).ok();
    loop {
        terminal
            .draw(|f| draw::draw(f, app))
            .context("drawing the screen")?;
        select! {
            recv(input) -> ev => {
                let Ok(ev) = ev else { return Ok(()) };
                if let TermEvent::Key(key) = ev {
                    if key.kind != KeyEventKind::Press {
                        continue;
                    }
                    match app.key(key, save_path) {
                        Some(Request::Quit) => return Ok(()),
                        Some(Request::Engine(e)) => { learner.send(Command::Engine(e)).ok(); }
                        Some(Request::Delay(d)) => { learner.send(Command::Delay(d)).ok(); }
                        Some(Request::Talk) => inputs.channels.talk(),
                        Some(Request::SayRecording) => match next(&inputs.wavs, &mut inputs.next_wav) {
                            Some(w) => inputs.channels.say(w),
                            None => app.log("speech: no recordings to say (--wavs)".into()),
                        },
                        Some(Request::PlayGesture) => match next(&inputs.gestures, &mut inputs.next_gesture) {
                            Some(g) => inputs.channels.play(g),
                            None => app.log("gesture: no files to play (--gestures)".into()),
                        },
                        None => {}
                    }
                }
            }
            recv(updates) -> u => {
                let Ok(u) = u else { return Ok(()) };
                // Take in everything already waiting before drawing again.
                for u in std::iter::once(u).chain(updates.try_iter().take(10_000)) {
                    if let Some(advice) = app.update(u) {
                        learner.send(Command::Engine(advice)).ok();
                    }
                }
            }
            default(Duration::from_millis(500)) => {}
        }
    }
}
