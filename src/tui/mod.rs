//! The trainer's terminal screen (SPEC §7): the table, the robot's next action, each channel's
//! live label and confidence, the advice and whether it passed θmin, and the learning curve.
//!
//! The learner runs on its own thread and reports through a channel; the input reader is
//! another thread; this loop only drains both, updates [`App`] and draws. Every message type
//! that crosses a thread boundary is in [`msg`]. The loop is generic over the terminal's
//! backend and the channels the keys steer, so a test runs it in process, without a terminal.

pub mod app;
pub mod curve;
pub mod draw;
pub mod keys;
pub mod msg;
mod picture;
pub mod replay;
pub mod stream;
pub mod threads;
pub mod worker;

use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use anyhow::Context;
use crossbeam_channel::{select, Receiver, Sender};
use crossterm::event::{self, Event as TermEvent, KeyEventKind};
use ratatui::backend::Backend as TermBackend;
use ratatui::Terminal;

use app::{App, ChannelHints, Request};
use msg::{ToLearner, Update};

use crate::advisor::ChannelOptions;
use crate::engine::{Event, JournalOptions, Params};
use crate::fusion::Fuser;
use crate::speech::Backend;

/// Quitting waits at most this long for the learner to close the journal.
const QUIT_WAIT: Duration = Duration::from_secs(2);

/// The bundled recordings a trainer without a microphone or camera can replay.
fn bundled_inputs() -> (Vec<PathBuf>, Vec<PathBuf>) {
    let wavs = crate::speech::manifest::read_manifest(&crate::bundled::speech_manifest())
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
    /// Session journal (default: sessions/train-<seed>.journal.jsonl, numbered when taken).
    pub journal: Option<PathBuf>,
    /// Replace an existing `journal` (else it is refused), and journal every step.
    pub journal_options: JournalOptions,
    /// A Q-table to start from (loaded as the session's first event), and where `s` saves and
    /// `o` loads (default: next to the journal).
    pub qtable: Option<PathBuf>,
    pub channels: ChannelOptions,
    /// Gesture files replayed with f, in turn (empty: the bundled ones).
    pub gestures: Vec<PathBuf>,
    /// A live skeleton stream to listen on (its frames are kept next to the journal).
    pub gesture_stream: Option<crate::gesture::live::StreamAddr>,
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

/// Takes the terminal for the screen. A panic on the main thread restores the terminal
/// before its message is printed; a panic on another thread is caught where it happens and
/// shown in its panel (see [`worker::catch`]), so it must neither print nor restore.
fn take_terminal() -> ratatui::DefaultTerminal {
    let terminal = ratatui::init();
    let previous = std::panic::take_hook();
    // `previous` is ratatui's hook: it restores the terminal, then prints.
    std::panic::set_hook(Box::new(move |info| {
        if std::thread::current().name() == Some("main") {
            previous(info);
        }
    }));
    terminal
}

fn needs_terminal() -> anyhow::Result<()> {
    if !std::io::stdout().is_terminal() {
        anyhow::bail!("the trainer screen needs a terminal; for headless runs use `apprentice script` or `apprentice demo`");
    }
    Ok(())
}

/// Takes the screen's default journal name, `DIR/train-<seed>.journal.jsonl`, else
/// `train-<seed>-2.journal.jsonl`, … (the one scheme of every journal: `NAME.journal.jsonl`,
/// numbered when taken), by creating it empty with `create_new`: a name taken meanwhile by another screen
/// is skipped, never overwritten. The session then writes into it ([`Existing::Reserved`]).
///
/// [`Existing::Reserved`]: crate::engine::journal::Existing::Reserved
fn default_journal(dir: &Path, seed: u64) -> anyhow::Result<PathBuf> {
    std::fs::create_dir_all(dir).with_context(|| format!("{}: cannot create", dir.display()))?;
    let base = dir.join(format!("train-{seed}.journal.jsonl"));
    let (path, _) = crate::io::create_fresh(|n| crate::io::numbered(&base, n))
        .with_context(|| format!("{}: cannot create a journal", dir.display()))?;
    Ok(path)
}

/// Where `s` saves the Q-table without `--qtable`: beside the journal, `NAME.qtable.json` for
/// `NAME.journal.jsonl` (or any other journal name with its extension replaced).
fn qtable_beside(journal: &Path) -> PathBuf {
    let name = journal
        .file_name()
        .map(|n| n.to_string_lossy().into_owned());
    match name
        .as_deref()
        .and_then(|n| n.strip_suffix(".journal.jsonl"))
    {
        Some(stem) => journal.with_file_name(format!("{stem}.qtable.json")),
        None => journal.with_extension("qtable.json"),
    }
}

/// Runs the trainer screen until the trainer quits; returns the journal's path.
pub fn train(args: ScreenOptions) -> anyhow::Result<PathBuf> {
    // A Q-table to start from is checked before anything starts (bad input: exit 2).
    if let Some(q) = &args.qtable {
        crate::learn::QTable::load(q)?;
    }
    needs_terminal()?;
    let params = args.params;
    let mut journal_options = args.journal_options;
    let journal = match args.journal.clone() {
        Some(j) => j,
        None => {
            journal_options.existing = crate::engine::journal::Existing::Reserved;
            default_journal(Path::new("sessions"), args.seed)?
        }
    };
    let save_path = args
        .qtable
        .clone()
        .unwrap_or_else(|| qtable_beside(&journal));
    let first: Vec<Event> = args
        .qtable
        .iter()
        .map(|p| Event::Load { path: p.clone() })
        .collect();
    let (updates_tx, updates) = crossbeam_channel::unbounded();
    let updates_tx_for_channels = updates_tx.clone();
    let (learner, handle) = worker::spawn(
        args.seed,
        params,
        Some(journal.clone()),
        journal_options,
        first,
        updates_tx,
    )
    .inspect_err(|_| {
        // The empty name this screen reserved is given back.
        if args.journal.is_none() {
            let _ = std::fs::remove_file(&journal);
        }
    })
    .with_context(|| format!("starting the session {}", journal.display()))?;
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
    let hints = ChannelHints {
        speech: format!("{}: t talk, w wav ({})", args.channels.asr, wavs.len()),
        gesture: match &args.gesture_stream {
            Some(a) => format!("stream {a}; f play a file ({})", gestures.len()),
            None => format!("f play a file ({})", gestures.len()),
        },
    };
    let mut app = App::new(
        Some(journal.display().to_string()),
        Fuser::new(args.channels.fusion),
        hints,
    );
    app.qtable = save_path;
    let stream = args
        .gesture_stream
        .clone()
        .map(|addr| stream::StreamOptions {
            addr,
            capture_stem: journal.with_extension(""),
            gesture_model: args.channels.gesture_model.clone(),
        });
    // PocketSphinx loads its model now, before the screen takes the terminal: the library
    // writes to the terminal or exits on a bad model. A failure shows in the speech panel.
    let preloaded =
        matches!(args.channels.asr, Backend::Pocketsphinx | Backend::Grammar).then(|| {
            crate::speech::SpeechChannel::with_config(
                args.channels.asr,
                &args.channels.speech_config,
                crate::speech::Lexicon::bundled().clone(),
            )
            .map_err(|e| e.to_string())
        });
    let mut inputs = Inputs {
        channels: threads::ChannelThreads::start(
            args.channels.asr,
            args.channels.speech_config.clone(),
            preloaded,
            args.channels.gesture_model.clone(),
            stream,
            journal.with_extension(""),
            updates_tx_for_channels,
        ),
        wavs,
        gestures,
        next_wav: 0,
        next_gesture: 0,
    };

    let mut terminal = take_terminal();
    let input = input_thread();
    let result = event_loop(
        &mut terminal,
        &mut app,
        &learner,
        &updates,
        &input,
        &mut inputs,
    );
    inputs.channels.stop_all();
    let _ = learner.send(ToLearner::Quit);
    // Wait for the learner to close the journal, but never long.
    let deadline = Instant::now() + QUIT_WAIT;
    while app.error.is_none() && !app.closed {
        let Some(left) = deadline.checked_duration_since(Instant::now()) else {
            break;
        };
        match updates.recv_timeout(left) {
            Ok(u) => {
                app.update(u);
            }
            Err(_) => break,
        }
    }
    ratatui::restore();
    if app.closed {
        let _ = handle.join();
    }
    result?;
    if let Some(e) = app.error {
        anyhow::bail!(
            "the session stopped early: {e} (the journal {} keeps everything up to then)",
            journal.display()
        );
    }
    if !app.closed {
        anyhow::bail!(
            "the learner did not close the journal within {} s",
            QUIT_WAIT.as_secs()
        );
    }
    Ok(journal)
}

/// What the screen's keys ask of the recognition channels: the live threads, or a test's.
trait Channels {
    /// Push-to-talk: starts recording, or stops it.
    fn talk(&mut self);
    fn say(&mut self, wav: PathBuf);
    fn play(&mut self, gesture: PathBuf);
    fn stop_gesture(&mut self);
}

impl Channels for threads::ChannelThreads {
    fn talk(&mut self) {
        threads::ChannelThreads::talk(self);
    }
    fn say(&mut self, wav: PathBuf) {
        threads::ChannelThreads::say(self, wav);
    }
    fn play(&mut self, gesture: PathBuf) {
        threads::ChannelThreads::play(self, gesture);
    }
    fn stop_gesture(&mut self) {
        threads::ChannelThreads::stop_gesture(self);
    }
}

/// The channels and the recordings they replay in turn.
struct Inputs<C> {
    channels: C,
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

/// Waits for a key press, a report, or half a second (for countdowns).
enum Wake {
    Key(crossterm::event::KeyEvent),
    Updates(Vec<Update>),
    Tick,
    Gone,
}

fn wait(input: &Receiver<TermEvent>, updates: &Receiver<Update>) -> Wake {
    select! {
        recv(input) -> ev => match ev {
            Ok(TermEvent::Key(key)) if key.kind == KeyEventKind::Press => Wake::Key(key),
            Ok(_) => Wake::Tick,
            Err(_) => Wake::Gone,
        },
        recv(updates) -> u => match u {
            // Take in everything already waiting before drawing again.
            Ok(u) => Wake::Updates(std::iter::once(u).chain(updates.try_iter().take(10_000)).collect()),
            Err(_) => Wake::Gone,
        },
        default(Duration::from_millis(250)) => Wake::Tick,
    }
}

fn draw<B: TermBackend>(terminal: &mut Terminal<B>, app: &mut App) -> anyhow::Result<()> {
    app.now = Instant::now();
    terminal
        .draw(|f| draw::draw(f, app))
        .context("drawing the screen")?;
    Ok(())
}

/// Draws, then waits for a key (from `input`) or reports (from `updates`) and acts on them,
/// until the trainer quits or the learner stops.
fn event_loop<B: TermBackend, C: Channels>(
    terminal: &mut Terminal<B>,
    app: &mut App,
    learner: &Sender<ToLearner>,
    updates: &Receiver<Update>,
    input: &Receiver<TermEvent>,
    inputs: &mut Inputs<C>,
) -> anyhow::Result<()> {
    learner.send(ToLearner::Delay(app.delay())).ok();
    loop {
        draw(terminal, app)?;
        match wait(input, updates) {
            Wake::Gone => return Ok(()),
            Wake::Tick => {}
            Wake::Key(key) => match app.key(key) {
                Some(Request::Quit) => return Ok(()),
                Some(Request::Engine(events)) => {
                    for e in events {
                        learner.send(ToLearner::Engine(e)).ok();
                    }
                }
                Some(Request::Delay(d)) => {
                    learner.send(ToLearner::Delay(d)).ok();
                }
                Some(Request::Talk) => inputs.channels.talk(),
                Some(Request::SayRecording) => match next(&inputs.wavs, &mut inputs.next_wav) {
                    Some(w) => inputs.channels.say(w),
                    None => app.log("speech: no recordings to say (--wavs)".into()),
                },
                Some(Request::PlayGesture) => {
                    match next(&inputs.gestures, &mut inputs.next_gesture) {
                        Some(g) => inputs.channels.play(g),
                        None => app.log("gesture: no files to play (--gestures)".into()),
                    }
                }
                Some(Request::StopGesture) => inputs.channels.stop_gesture(),
                Some(_) | None => {}
            },
            Wake::Updates(batch) => {
                for u in batch {
                    if let Some(advice) = app.update(u) {
                        learner.send(ToLearner::Engine(advice)).ok();
                    }
                }
                if app.error.is_some() {
                    return linger(terminal, app, input);
                }
            }
        }
    }
}

/// How long the screen shows why the learner stopped before it closes.
const FAILURE_SHOWN: Duration = Duration::from_secs(3);

/// The learner is gone: the screen shows why for a few seconds (a key closes it at once), then
/// the session ends.
fn linger<B: TermBackend>(
    terminal: &mut Terminal<B>,
    app: &mut App,
    input: &Receiver<TermEvent>,
) -> anyhow::Result<()> {
    let until = Instant::now() + FAILURE_SHOWN;
    app.log(format!(
        "the session ends in {} s (any key: now)",
        FAILURE_SHOWN.as_secs()
    ));
    while let Some(left) = until.checked_duration_since(Instant::now()) {
        draw(terminal, app)?;
        if let Ok(TermEvent::Key(_)) = input.recv_timeout(left.min(Duration::from_millis(250))) {
            break;
        }
    }
    Ok(())
}

/// Plays a journal in the screen (`apprentice replay --tui`) until the trainer quits.
pub fn replay_in_screen(journal: &Path) -> anyhow::Result<()> {
    needs_terminal()?;
    let (updates_tx, updates) = crossbeam_channel::unbounded();
    let replayer = replay::Replayer::start(journal, updates_tx)?;
    let mut app = App::new(
        Some(journal.display().to_string()),
        Fuser::new(crate::fusion::Method::Model),
        ChannelHints {
            speech: "from the journal".into(),
            gesture: "from the journal".into(),
        },
    );
    app.mode = app::Mode::Replay;
    let mut terminal = take_terminal();
    let result = replay_loop(&mut terminal, &mut app, &replayer, &updates);
    let _ = replayer.send(msg::ToReplayer::Quit);
    ratatui::restore();
    result
}

fn replay_loop<B: TermBackend>(
    terminal: &mut Terminal<B>,
    app: &mut App,
    replayer: &Sender<msg::ToReplayer>,
    updates: &Receiver<Update>,
) -> anyhow::Result<()> {
    use msg::ToReplayer as R;
    let input = input_thread();
    replayer.send(R::Delay(app.delay())).ok();
    loop {
        draw(terminal, app)?;
        let request = match wait(&input, updates) {
            Wake::Gone => return Ok(()),
            Wake::Tick => continue,
            Wake::Key(key) => app.key(key),
            Wake::Updates(batch) => {
                for u in batch {
                    app.update(u);
                }
                continue;
            }
        };
        let message = match request {
            Some(Request::Quit) => return Ok(()),
            Some(Request::StepReplay) => R::Step,
            Some(Request::PlayPause) => R::PlayPause,
            Some(Request::Seek(n)) => R::Seek(n),
            Some(Request::Delay(d)) => R::Delay(d),
            _ => continue,
        };
        replayer.send(message).ok();
    }
}

#[cfg(test)]
mod tests {
    use std::path::PathBuf;
    use std::time::Duration;

    use crossbeam_channel::Sender;
    use crossterm::event::{Event as TermEvent, KeyCode, KeyEvent, KeyModifiers};
    use ratatui::backend::TestBackend;
    use ratatui::Terminal;

    use super::app::{App, ChannelHints};
    use super::msg::{ToLearner, Update};
    use super::{event_loop, worker, Channels, Inputs};
    use crate::advice::{Label, Modality};
    use crate::engine::journal::{Existing, Journal};
    use crate::engine::{JournalOptions, Params, Record, Session};
    use crate::fusion::{Fuser, Method};

    /// Channels that only say what the keys asked of them.
    struct Asked(Sender<&'static str>);

    impl Channels for Asked {
        fn talk(&mut self) {
            self.0.send("talk").unwrap();
        }
        fn say(&mut self, _: PathBuf) {
            self.0.send("say").unwrap();
        }
        fn play(&mut self, _: PathBuf) {
            self.0.send("play").unwrap();
        }
        fn stop_gesture(&mut self) {
            self.0.send("stop gesture").unwrap();
        }
    }

    fn press(c: char) -> TermEvent {
        TermEvent::Key(KeyEvent::new(KeyCode::Char(c), KeyModifiers::NONE))
    }

    #[test]
    fn in_process_t_asks_the_microphone_and_the_utterance_reaches_the_learner_as_fused_advice() {
        let wait = Duration::from_secs(20);
        let (keys, input) = crossbeam_channel::unbounded();
        let (to_screen, updates) = crossbeam_channel::unbounded();
        let (reports, from_learner) = crossbeam_channel::unbounded();
        let (learner, handle) = worker::spawn(
            5,
            Params::default(),
            None,
            JournalOptions::default(),
            vec![],
            reports,
        )
        .unwrap();
        let (asked_tx, asked) = crossbeam_channel::unbounded();
        let mut inputs = Inputs {
            channels: Asked(asked_tx),
            wavs: vec![],
            gestures: vec![],
            next_wav: 0,
            next_gesture: 0,
        };
        let hints = ChannelHints {
            speech: "t talk".into(),
            gesture: String::new(),
        };
        let mut app = App::new(None, Fuser::new(Method::Model), hints);
        let mut terminal = Terminal::new(TestBackend::new(100, 32)).unwrap();
        let (advice, input_kept) = std::thread::scope(|s| {
            let screen = s.spawn(|| {
                event_loop(
                    &mut terminal,
                    &mut app,
                    &learner,
                    &updates,
                    &input,
                    &mut inputs,
                )
            });
            keys.send(press('t')).unwrap();
            assert_eq!(asked.recv_timeout(wait), Ok("talk"), "t is push-to-talk");
            // The speech thread's report of the utterance, "get" with γA = 0.9.
            let heard = super::app::tests::speech(Label::GET, 0.9);
            to_screen.send(Update::Channel(heard)).unwrap();
            // The learner's reports go on to the screen, until it has recorded the advice.
            let advice = loop {
                let u = from_learner
                    .recv_timeout(wait)
                    .expect("the learner reports");
                let advice = match &u {
                    Update::Records(records) => records.iter().find_map(|r| match r {
                        Record::Advice {
                            advice, evidence, ..
                        } => Some((*advice, evidence.is_some())),
                        _ => None,
                    }),
                    _ => None,
                };
                to_screen.send(u).unwrap();
                if let Some(a) = advice {
                    break a;
                }
            };
            keys.send(press('q')).unwrap();
            screen.join().unwrap().unwrap();
            advice
        });
        // Speech alone in the window, agreeing with itself: γI = ln(1 + γA) / ln 3 (eq. 4).
        assert_eq!(
            (advice.label, advice.modality),
            (Label::GET, Modality::Fused)
        );
        assert!((advice.confidence.value() - 1.9f64.ln() / 3f64.ln()).abs() < 1e-9);
        assert!(input_kept, "the journal keeps the utterance's evidence");
        // Quit as the screen does: the learner closes, and what the loop had not taken in yet
        // and its last reports reach the screen.
        learner.send(ToLearner::Quit).unwrap();
        handle.join().unwrap();
        for u in updates.try_iter().chain(from_learner.try_iter()) {
            app.update(u);
        }
        assert!(app.closed);
        assert_eq!(app.last_advice, Some((advice, true)));
        super::draw(&mut terminal, &mut app).unwrap();
        let buffer = terminal.backend().buffer();
        let screen: String = buffer.content().iter().map(|c| c.symbol()).collect();
        let shown = format!(
            "advice   get {:.2} followed (fused)",
            advice.confidence.value()
        );
        assert!(screen.contains(&shown), "{screen}");
    }

    #[test]
    fn the_q_table_is_saved_beside_the_journal_under_its_name() {
        assert_eq!(
            super::qtable_beside(std::path::Path::new("sessions/train-7-2.journal.jsonl")),
            std::path::Path::new("sessions/train-7-2.qtable.json")
        );
        assert_eq!(
            super::qtable_beside(std::path::Path::new("mine.jsonl")),
            std::path::Path::new("mine.qtable.json")
        );
    }

    #[test]
    fn the_default_journal_takes_a_fresh_name_and_never_overwrites() {
        let dir = tempfile::tempdir().unwrap();
        let sessions = dir.path().join("sessions");
        std::fs::create_dir(&sessions).unwrap();
        let taken = sessions.join("train-7.journal.jsonl");
        std::fs::write(&taken, b"someone's session").unwrap();
        // Eight screens start at once: each gets its own name, none fails or overwrites.
        let mut names: Vec<_> = std::thread::scope(|s| {
            let handles: Vec<_> = (0..8)
                .map(|_| s.spawn(|| super::default_journal(&sessions, 7).unwrap()))
                .collect();
            handles.into_iter().map(|h| h.join().unwrap()).collect()
        });
        names.sort();
        names.dedup();
        assert_eq!(names.len(), 8, "{names:?}");
        assert!(!names.contains(&taken));
        assert!(
            names.contains(&sessions.join("train-7-9.journal.jsonl")),
            "{names:?}"
        );
        assert_eq!(std::fs::read(&taken).unwrap(), b"someone's session");
        // The session writes into the name it reserved; a file with content is refused.
        let options = JournalOptions {
            existing: Existing::Reserved,
            ..JournalOptions::default()
        };
        Session::with_options(7, Params::default(), Some(&names[0]), options)
            .unwrap()
            .finish()
            .unwrap();
        assert_eq!(Journal::read(&names[0]).unwrap().header.seed, 7);
        assert!(Session::with_options(7, Params::default(), Some(&taken), options).is_err());
        assert_eq!(std::fs::read(&taken).unwrap(), b"someone's session");
    }
}
