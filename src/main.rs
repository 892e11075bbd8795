//! The `apprentice` command line: parse, call one function per subcommand, map errors to exit
//! codes (2 for bad input, 1 for anything else).

use std::process::ExitCode;

use clap::{Parser, Subcommand};

use apprentice::engine::cli as engine_cli;
use apprentice::experiment::cli as experiment_cli;
use apprentice::{fusion, gesture, speech};

/// Teach a learning robot to clean a table, by speech, gesture and keystroke advice.
#[derive(Debug, Parser)]
#[command(name = "apprentice", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Teach the robot interactively in the terminal (the trainer screen)
    Train(apprentice::tui::TrainArgs),
    /// Teach an agent with simulated advice and print its learning curve (headless demo)
    Demo(engine_cli::DemoArgs),
    /// Run a scripted session (TOML) with expectations; writes a journal and a transcript
    Script(engine_cli::ScriptArgs),
    /// Re-execute a session journal and check it reproduces the same steps and Q-table
    Replay(engine_cli::ReplayArgs),
    /// Show the greedy policy of a saved Q-table
    Policy(engine_cli::PolicyArgs),
    /// Run agents × episodes per condition in parallel: curves, summary, plots (paper §V)
    Experiment(experiment_cli::ExperimentArgs),
    /// Recognise spoken advice in WAV files: N-best, matched sentence, label, confidence
    Recognize(speech::cli::RecognizeArgs),
    /// Capture one utterance from the microphone and recognise it
    Listen(speech::cli::ListenArgs),
    /// Confusion matrix of the speech channel over the recordings (paper Fig. 7a)
    SpeechEval(speech::cli::SpeechEvalArgs),
    /// Gesture files: synthesise, train the networks, classify
    Gesture(gesture::cli::GestureArgs),
    /// Confusion matrix of the gesture channel over the test recordings (paper Fig. 7b)
    GestureEval(gesture::cli::GestureEvalArgs),
    /// Fuse speech and gesture advice; train and evaluate the fusion neuron
    Fuse(fusion::cli::FuseArgs),
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Train(args) => apprentice::tui::train(args),
        Command::Demo(args) => engine_cli::demo(args),
        Command::Script(args) => engine_cli::script(args),
        Command::Replay(args) => engine_cli::replay(args),
        Command::Policy(args) => engine_cli::policy(args),
        Command::Experiment(args) => experiment_cli::experiment(args),
        Command::Recognize(args) => speech::cli::recognize(args),
        Command::Listen(args) => speech::cli::listen(args),
        Command::SpeechEval(args) => speech::cli::speech_eval(args),
        Command::Gesture(args) => gesture::cli::gesture(args),
        Command::GestureEval(args) => gesture::cli::gesture_eval(args),
        Command::Fuse(args) => fusion::cli::fuse(args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(err) => {
            eprintln!("apprentice: {err:#}");
            if apprentice::error::is_input_error(&err) {
                ExitCode::from(2)
            } else {
                ExitCode::FAILURE
            }
        }
    }
}
