//! The `sead-planner` binary: parses the command line, sets up logging and runs the
//! chosen subcommand. Everything else lives in the library.

use clap::Parser;

fn main() -> std::process::ExitCode {
    // Rust ignores SIGPIPE, so printing into a closed pipe (`simulate | head`) would
    // panic; a command-line tool should end quietly instead, as other Unix tools do.
    #[cfg(unix)]
    // SAFETY: called first thing in main, before any thread exists; SIG_DFL is valid.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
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
