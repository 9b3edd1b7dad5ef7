//! The `gearopt` command line: parse flags, load and check inputs, run,
//! print. Errors are printed once with their whole chain; exit code 0 ok,
//! 1 runtime failure, 2 usage or input error; a closed standard output
//! (EPIPE) ends the program quietly with 0; SIGINT, SIGTERM and SIGHUP exit
//! 130, 143 and 129 (see `cli::signals`).

mod cli;

use std::io::Write as _;
use std::process::ExitCode;

fn main() -> ExitCode {
    match cli::run() {
        Ok(()) => ExitCode::SUCCESS,
        Err(err) if cli::is_closed_stdout(&err) => ExitCode::SUCCESS,
        Err(err) => {
            // A closed or full stderr must not turn the error into a panic.
            let _ = writeln!(std::io::stderr(), "gearopt: error: {err:#}");
            ExitCode::from(cli::exit_code(&err))
        }
    }
}
