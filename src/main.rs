//! The `sead-planner` binary: parses the command line, sets up logging and runs the
//! chosen subcommand. Everything else lives in the library.

use clap::Parser;

fn main() -> std::process::ExitCode {
    let cli = sead_planner::cli::Cli::parse();
    sead_planner::cli::init_tracing(cli.log_format);
    match sead_planner::cli::run(cli) {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            std::process::ExitCode::FAILURE
        }
    }
}
