//! The trainer's terminal screen (SPEC §7): the table, the robot's next action, each channel's
//! live label and confidence, the advice and whether it passed θmin, and the learning curve.
//!
//! The learner runs on its own thread and reports through a channel; the input reader is
//! another thread; this loop only drains both, updates [`App`] and draws.

pub mod app;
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

use crate::engine::cli::ParamArgs;

/// Teach the robot interactively in the terminal.
#[derive(Debug, clap::Args)]
pub struct TrainArgs {
    /// Seed of the session
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Advice is followed when its confidence exceeds θmin
    #[arg(long, default_value_t = 0.25)]
    pub theta: f64,
    /// Session journal (default: sessions/session-<seed>-<n>.jsonl, a new file)
    #[arg(long)]
    pub journal: Option<PathBuf>,
    #[command(flatten)]
    pub params: ParamArgs,
}

fn new_journal(seed: u64) -> PathBuf {
    (1..)
        .map(|n| PathBuf::from(format!("sessions/session-{seed}-{n}.jsonl")))
        .find(|p| !p.exists())
        .expect("some file name is free")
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

pub fn train(args: TrainArgs) -> anyhow::Result<()> {
    if !std::io::stdout().is_terminal() {
        anyhow::bail!("the trainer screen needs a terminal; for headless runs use `apprentice script` or `apprentice demo`");
    }
    let params = args.params.params(args.theta)?;
    let journal = args
        .journal
        .clone()
        .unwrap_or_else(|| new_journal(args.seed));
    let save_path = journal.with_extension("qtable.json");
    let (updates_tx, updates) = crossbeam_channel::unbounded();
    let (learner, handle) = worker::spawn(args.seed, params, Some(journal.clone()), updates_tx)
        .with_context(|| format!("starting the session {}", journal.display()))?;
    let mut app = App::new(Some(journal.display().to_string()));
    app.speech = ChannelStatus::Idle("no recogniser in this build".into());
    app.gesture = ChannelStatus::Idle("no gesture model in this build".into());

    let mut terminal = ratatui::init();
    let result = event_loop(&mut terminal, &mut app, &learner, &updates, &save_path);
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

fn event_loop(
    terminal: &mut ratatui::DefaultTerminal,
    app: &mut App,
    learner: &Sender<Command>,
    updates: &Receiver<Update>,
    save_path: &std::path::Path,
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
                        Some(Request::Talk) => app.log("speech: no recogniser in this build".into()),
                        Some(Request::PlayGesture) => app.log("gesture: no gesture model in this build".into()),
                        None => {}
                    }
                }
            }
            recv(updates) -> u => {
                let Ok(u) = u else { return Ok(()) };
                app.update(u);
                // Take in everything already waiting before drawing again.
                for u in updates.try_iter().take(10_000) {
                    app.update(u);
                }
            }
            default(Duration::from_millis(500)) => {}
        }
    }
}
