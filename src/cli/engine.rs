//! `apprentice demo`, `script`, `replay` and `policy`: the session engine from the command line.

use std::io::IsTerminal;
use std::path::PathBuf;

use anyhow::Context;
use rand::SeedableRng;

use super::params::{ChannelArgs, ParamArgs};
use apprentice::advisor::FileAdvisor;
use apprentice::engine::journal::Existing;
use apprentice::engine::journal::{replay_showing, ReplayOptions};
use apprentice::engine::script::{Advisor, Script};
use apprentice::engine::{Event, JournalOptions, Record, Session};
use apprentice::error::InputError;
use apprentice::experiment::{OracleTrainer, Trainer};
use apprentice::learn::{greedy_rollout, QTable};
use apprentice::world::{Oracle, Outcome, Side, State, WorldParams};

/// Teach one agent with simulated advice and print its learning curve.
#[derive(Debug, clap::Args)]
pub struct DemoArgs {
    /// Episodes to teach
    #[arg(long, default_value_t = 300)]
    pub episodes: u32,
    /// Seed of the session
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Probability that the simulated trainer advises a step
    #[arg(long, default_value_t = OracleTrainer::default().p)]
    pub advice: f64,
    /// Where the session journal goes (default: sessions/demo-<seed>.journal.jsonl, or
    /// demo-<seed>-2.journal.jsonl, … if taken)
    #[arg(long)]
    pub journal: Option<PathBuf>,
    #[command(flatten)]
    pub journal_options: JournalArgs,
    /// Save the learned Q-table here at the end
    #[arg(long)]
    pub save_q: Option<PathBuf>,
    #[command(flatten)]
    pub params: ParamArgs,
}

pub fn demo(args: DemoArgs) -> anyhow::Result<()> {
    if !(0.0..=1.0).contains(&args.advice) {
        return Err(InputError::new("command line", "--advice must be in [0, 1]").into());
    }
    let params = args.params.params()?;
    if let Some(q) = &args.save_q {
        // Checked before the session, so that nothing is taught for a table that cannot be kept.
        if q.is_dir() {
            return Err(InputError::new(q, "--save-q names a folder: expected a file").into());
        }
        if q.exists() && !args.journal_options.force {
            return Err(InputError::new(
                q,
                "--save-q: the file exists already; pass --force to replace it",
            )
            .into());
        }
    }
    let (journal, options) = match &args.journal {
        Some(j) => (j.clone(), args.journal_options.options(Existing::Refuse)),
        None => (
            PathBuf::from(format!("sessions/demo-{}.journal.jsonl", args.seed)),
            args.journal_options.options(Existing::NextFree),
        ),
    };
    let mut session = Session::with_options(args.seed, params, Some(&journal), options)?;
    let journal = session.journal_path().unwrap_or(&journal).to_path_buf();
    let trainer = OracleTrainer { p: args.advice };
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(args.seed ^ 0x7EAC_4E55);
    outln!(
        "Teaching the robot to clean the table: {} episodes, a simulated trainer advising {:.0}% of the steps.",
        args.episodes,
        100.0 * args.advice
    );
    outln!("{}\n", session.engine().state().render());
    let block = 25.max(args.episodes / 12);
    let (mut sum, mut n, mut successes) = (0.0, 0, 0);
    while session.engine().episodes() < args.episodes {
        let state = session.engine().state();
        if let Some(advice) = trainer.advise(state, session.engine().episodes(), &mut rng) {
            session.handle(Event::Advise {
                advice,
                evidence: Some(apprentice::evidence::Evidence::Simulated {
                    trainer: "oracle".into(),
                }),
            })?;
        }
        for r in session.handle(Event::Step)? {
            if let Record::EpisodeEnd {
                episode,
                reward,
                outcome,
                ..
            } = r
            {
                sum += reward;
                n += 1;
                successes += (outcome == Outcome::Success) as u32;
                if n == block || episode + 1 == args.episodes {
                    let mean = sum / n as f64;
                    let bar = "█".repeat(((mean + 1.0) * 20.0).round().max(0.0) as usize);
                    outln!(
                        "episodes {:>4}-{:<4} mean reward {:>6.3} success {:>3.0}%  {bar}",
                        episode + 2 - n,
                        episode + 1,
                        mean,
                        100.0 * successes as f64 / n as f64
                    );
                    (sum, n, successes) = (0.0, 0, 0);
                }
            }
        }
    }
    let mut unsaved = None;
    if let Some(path) = &args.save_q {
        for r in session.handle(Event::Save { path: path.clone() })? {
            if let Record::Rejected { reason } = r {
                unsaved = Some(format!(
                    "{}: the Q-table was not saved: {reason}",
                    path.display()
                ));
            }
        }
    }
    let engine = session.finish()?;
    outln!("\nWhat the robot does now, greedily, from the cup on the left:");
    outln!(
        "{}",
        describe_rollout(&engine.learner().q, params.world, Side::Left)
    );
    outln!("journal: {}", journal.display());
    match unsaved {
        Some(e) => Err(anyhow::anyhow!(e)),
        None => Ok(()),
    }
}

/// How a session journals, for the subcommands that write one.
#[derive(Debug, Clone, clap::Args)]
pub struct JournalArgs {
    /// Replace an existing journal (without it, an existing file is refused)
    #[arg(long)]
    pub force: bool,
    /// Journal every step and episode record too, not only the events and a digest per episode
    #[arg(long)]
    pub journal_steps: bool,
}

impl JournalArgs {
    /// The options, with `existing` unless `--force`.
    pub fn options(&self, existing: Existing) -> JournalOptions {
        JournalOptions {
            existing: match self.force {
                true => Existing::Overwrite,
                false => existing,
            },
            step_records: self.journal_steps,
        }
    }
}

/// The greedy policy of a Q-table from a start, as one line.
fn describe_rollout(q: &QTable, world: WorldParams, cup: Side) -> String {
    let start = State::start(cup);
    let (actions, outcome) = greedy_rollout(q, world, start);
    let names: Vec<&str> = actions.iter().map(|a| a.name()).collect();
    let outcome = outcome.map_or("unfinished".to_string(), |o| {
        format!("{o:?}").to_lowercase()
    });
    format!(
        "{} ({} actions, {outcome}; the shortest success takes {})",
        names.join(", "),
        names.len(),
        Oracle::get().distance(start).unwrap_or(0)
    )
}

/// Show the greedy policy of a saved Q-table.
#[derive(Debug, clap::Args)]
pub struct PolicyArgs {
    /// A Q-table saved by a session (JSON)
    pub q_table: PathBuf,
}

pub fn policy(args: PolicyArgs) -> anyhow::Result<()> {
    let q = QTable::load(&args.q_table)?;
    outln!("{}: Q-table {}", args.q_table.display(), q.hash());
    for cup in [Side::Left, Side::Right] {
        let side = format!("{cup:?}").to_lowercase();
        outln!(
            "cup {side}: {}",
            describe_rollout(&q, WorldParams::default(), cup)
        );
    }
    Ok(())
}

/// Run a scripted session (TOML) with expectations.
#[derive(Debug, clap::Args)]
pub struct ScriptArgs {
    /// The script
    pub file: PathBuf,
    /// Folder for the journal and the JSON transcript
    #[arg(long, default_value = "sessions")]
    pub out: PathBuf,
    #[command(flatten)]
    pub journal_options: JournalArgs,
    #[command(flatten)]
    pub channels: ChannelArgs,
}

pub fn script(args: ScriptArgs) -> anyhow::Result<()> {
    let mut channels = FileAdvisor::new(&args.channels.options()?);
    run_script(args, &mut channels)
}

/// Runs a script with the given channels, writes its transcript and reports.
pub fn run_script(args: ScriptArgs, channels: &mut dyn Advisor) -> anyhow::Result<()> {
    let script = Script::load(&args.file)?;
    let stem = args
        .file
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "script".into());
    // Fresh names: NAME.journal.jsonl, else NAME-2.journal.jsonl, …; the transcript takes the
    // journal's name. With --force both are replaced.
    let journal = args.out.join(format!("{stem}.journal.jsonl"));
    let options = args.journal_options.options(Existing::NextFree);
    let transcript = script.run_with(&journal, options, channels)?;
    let journal = transcript.journal.clone();
    let name = journal
        .file_name()
        .map(|n| n.to_string_lossy().into_owned());
    let transcript_path = journal.with_file_name(
        name.as_deref()
            .and_then(|n| n.strip_suffix(".journal.jsonl"))
            .map_or(format!("{stem}.transcript.json"), |s| {
                format!("{s}.transcript.json")
            }),
    );
    let json = serde_json::to_string_pretty(&transcript).context("serialising the transcript")?;
    match args.journal_options.force {
        true => apprentice::io::write_atomic(&transcript_path, json.as_bytes()),
        false => apprentice::io::write_new(&transcript_path, json.as_bytes()),
    }
    .with_context(|| format!("{}: cannot write", transcript_path.display()))?;
    let checks: usize = transcript.entries.iter().map(|e| e.checks.len()).sum();
    outln!(
        "{}: {} commands, {} expectations, {} failed; {} episodes; Q-table {}",
        args.file.display(),
        transcript.entries.len(),
        checks,
        transcript.failures.len(),
        transcript.episodes,
        transcript.q_hash
    );
    outln!(
        "journal: {}\ntranscript: {}",
        journal.display(),
        transcript_path.display()
    );
    for f in &transcript.failures {
        eprintln!("{f}");
    }
    if transcript.passed() {
        Ok(())
    } else {
        anyhow::bail!("{} failure(s), listed above", transcript.failures.len())
    }
}

/// Re-execute a session journal and check it reproduces the same steps and Q-table.
#[derive(Debug, clap::Args)]
pub struct ReplayArgs {
    /// The journal (JSONL)
    pub journal: PathBuf,
    /// Print the report as JSON
    #[arg(long)]
    pub json: bool,
    /// Play the journal in the trainer screen first (pause, step, speed, seek by episode)
    #[arg(long)]
    pub tui: bool,
    /// Folder the Q-tables of the journal's `load` events are read from (default: the
    /// journal's folder; nothing outside it is read)
    #[arg(long)]
    pub q_dir: Option<PathBuf>,
}

pub fn replay(args: ReplayArgs) -> anyhow::Result<()> {
    if args.tui {
        apprentice::tui::replay_in_screen(&args.journal)?;
    }
    let options = ReplayOptions {
        q_dir: args.q_dir.clone(),
    };
    // Progress on the terminal only; Ctrl-C ends a replay as any other command (replay writes
    // nothing, so nothing is left half-done).
    let bar = match std::io::stderr().is_terminal() {
        true => indicatif::ProgressBar::new(0).with_style(
            indicatif::ProgressStyle::with_template(
                "{elapsed_precise} [{bar:40}] episode {pos}/{len} {eta}",
            )
            .expect("valid template")
            .progress_chars("=> "),
        ),
        false => indicatif::ProgressBar::hidden(),
    };
    let report = replay_showing(&args.journal, &options, &mut |done, total| {
        bar.set_length(u64::from(total));
        bar.set_position(u64::from(done));
    });
    bar.finish_and_clear();
    let report = report?;
    for s in report.skipped.iter().chain(&report.captures_differ) {
        eprintln!("warning: {}: {s}", args.journal.display());
    }
    if let Some(line) = report.truncated_at {
        eprintln!(
            "warning: {}:{}: last line cut off (the session ended abruptly); replayed up to line {}",
            args.journal.display(),
            line,
            line - 1
        );
    }
    if args.json {
        outln!("{}", serde_json::to_string(&report)?);
    } else {
        outln!(
            "{}: {} events, {} records, {} steps, {} episodes",
            args.journal.display(),
            report.events,
            report.records,
            report.steps,
            report.episodes
        );
        match &report.journal_q_hash {
            Some(h) => outln!("Q-table {} (journal: {h})", report.q_hash),
            None => outln!("Q-table {} (the journal has no final hash)", report.q_hash),
        }
        let live = report.captures_verified + report.captures_differ.len();
        if live > 0 {
            outln!(
                "live gesture advice: {} of {live} found in their captured frames as journalled",
                report.captures_verified
            );
        }
    }
    match (&report.mismatch, report.reproduced()) {
        (_, true) => {
            if !args.json {
                match report.records + report.digests {
                    0 if report.journal_q_hash.is_none() => outln!(
                        "replayed {} events; nothing to compare: the journal holds no records, \
                         episode digests or final Q-table",
                        report.events
                    ),
                    _ => outln!("reproduced: {}", report.compared()),
                }
            }
            Ok(())
        }
        (Some(m), false) => anyhow::bail!(
            "{}:{}: replay differs first in {}: journal has {}, replay gives {}",
            args.journal.display(),
            m.line,
            match m.episode == m.last_episode {
                true => format!("episode {}", m.episode),
                false => format!("episodes {} to {}", m.episode, m.last_episode),
            },
            m.expected,
            m.replayed
        ),
        (None, false) => anyhow::bail!(
            "{}: replay ends with Q-table {}, the journal with {}",
            args.journal.display(),
            report.q_hash,
            report.journal_q_hash.unwrap_or_default()
        ),
    }
}
