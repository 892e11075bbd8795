//! The `apprentice` command line: parse, call one function per subcommand, map errors to exit
//! codes (2 for bad input, 1 for anything else).

mod cli;

use std::process::ExitCode;

use clap::Parser;

fn main() -> ExitCode {
    let _servers = apprentice::speech::whisper::StopServersAtExit;
    // Where the bundled files are for a binary run away from the repository (installed, or
    // the repository moved after the build).
    if let Some(home) = std::env::var_os("APPRENTICE_HOME").filter(|h| !h.is_empty()) {
        apprentice::bundled::set_home(home.into());
    }
    match cli::Cli::parse().run() {
        Ok(()) => ExitCode::SUCCESS,
        // The reader of our output has gone (`| head`): nothing more to say, as ripgrep does.
        Err(err) if apprentice::error::is_broken_pipe(&err) => ExitCode::SUCCESS,
        Err(err) => {
            eprintln!("apprentice: {}", apprentice::error::report(&err));
            if apprentice::error::is_input_error(&err) {
                ExitCode::from(2)
            } else {
                ExitCode::FAILURE
            }
        }
    }
}
