//! The command line, kept apart from the library (as cargo keeps `bin/cargo/commands/` apart
//! from `ops`): one file a family of subcommands, each building the library's typed options.

/// `println!` that returns an error instead of panicking when stdout is closed (`| head`):
/// `main` ends quietly on a broken pipe, as ripgrep does.
macro_rules! outln {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        writeln!(std::io::stdout(), $($arg)*)?
    }};
}

/// `print!` that returns an error, like [`outln!`].
macro_rules! out {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        write!(std::io::stdout(), $($arg)*)?
    }};
}

/// `println!` for printers that cannot return an error (the sweeps' row closures): a closed
/// stdout ends the program on the spot, quietly and with exit 0, as [`outln!`] ends it through
/// `main`; any other write error ends it with exit 1.
macro_rules! sayln {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        if let Err(e) = writeln!(std::io::stdout(), $($arg)*) {
            if e.kind() == std::io::ErrorKind::BrokenPipe {
                std::process::exit(0);
            }
            eprintln!("apprentice: cannot write to standard output: {e}");
            std::process::exit(1);
        }
    }};
}

mod engine;
mod experiment;
mod fusion;
mod gesture;
mod params;
mod speech;
mod train;

use clap::Parser;

/// Teach a learning robot to clean a table, by speech, gesture and keystroke advice.
#[derive(Debug, Parser)]
#[command(name = "apprentice", version, about, long_about = None)]
pub struct Cli {
    #[command(subcommand)]
    subcommand: Subcommand,
}

/// The subcommands, one function each.
#[derive(Debug, clap::Subcommand)]
enum Subcommand {
    /// Teach the robot interactively in the terminal (the trainer screen)
    Train(train::TrainArgs),
    /// Teach an agent with simulated advice and print its learning curve (headless demo)
    Demo(engine::DemoArgs),
    /// Run a scripted session (TOML) with expectations; writes a journal and a transcript
    Script(engine::ScriptArgs),
    /// Re-execute a session journal and check it reproduces the same steps and Q-table
    Replay(engine::ReplayArgs),
    /// Show the greedy policy of a saved Q-table
    Policy(engine::PolicyArgs),
    /// Run agents × episodes per condition in parallel: curves, summary, plots (paper §V)
    Experiment(experiment::ExperimentArgs),
    /// Recognise spoken advice in WAV files: N-best, matched sentence, label, confidence
    Recognize(speech::RecognizeArgs),
    /// Capture one utterance from the microphone and recognise it
    Listen(speech::ListenArgs),
    /// Confusion matrix of the speech channel over the recordings (paper Fig. 7a)
    SpeechEval(speech::SpeechEvalArgs),
    /// Gesture files: synthesise, train the networks, classify
    Gesture(gesture::GestureArgs),
    /// Confusion matrix of the gesture channel over the test recordings (paper Fig. 7b)
    GestureEval(gesture::GestureEvalArgs),
    /// Fuse speech and gesture advice; train and evaluate the fusion neuron
    Fuse(fusion::FuseArgs),
}

impl Cli {
    /// Runs the chosen subcommand.
    pub fn run(self) -> anyhow::Result<()> {
        match self.subcommand {
            Subcommand::Train(args) => train::train(args),
            Subcommand::Demo(args) => engine::demo(args),
            Subcommand::Script(args) => engine::script(args),
            Subcommand::Replay(args) => engine::replay(args),
            Subcommand::Policy(args) => engine::policy(args),
            Subcommand::Experiment(args) => experiment::experiment(args),
            Subcommand::Recognize(args) => speech::recognize(args),
            Subcommand::Listen(args) => speech::listen(args),
            Subcommand::SpeechEval(args) => speech::speech_eval(args),
            Subcommand::Gesture(args) => gesture::gesture(args),
            Subcommand::GestureEval(args) => gesture::gesture_eval(args),
            Subcommand::Fuse(args) => fusion::fuse(args),
        }
    }
}

#[cfg(test)]
mod tests {
    use clap::CommandFactory;

    #[test]
    fn the_command_line_is_well_formed() {
        super::Cli::command().debug_assert();
    }

    #[test]
    fn the_old_theta_spelling_is_an_alias_of_theta_min() {
        use clap::Parser;
        for flag in ["--theta-min", "--theta"] {
            let cli = super::Cli::try_parse_from(["apprentice", "demo", flag, "0.6"]).unwrap();
            let super::Subcommand::Demo(demo) = cli.subcommand else {
                panic!("parsed as demo")
            };
            assert_eq!(demo.params.params().unwrap().learn.theta_min, 0.6);
        }
    }
}
