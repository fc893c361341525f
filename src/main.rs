//! The `fpz` command line: parse, call the library, print, exit (0 ok, 1 failed run, 2 bad input).

mod cli;

use clap::Parser;
use std::process::ExitCode;

fn main() -> ExitCode {
    let cli = cli::Cli::parse();
    match cli::execute(cli) {
        Ok(code) => code,
        Err(e) => {
            eprintln!("fpz: error: {e}");
            ExitCode::from(e.exit_code() as u8)
        }
    }
}
