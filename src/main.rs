//! The `sead-planner` binary: parses the command line, sets up logging and runs the
//! chosen subcommand. Everything else lives in the library.

use clap::Parser;

/// With the service built in, mimalloc: its threads allocate and free across each other
/// (answers built on one thread, freed on another), where glibc's arenas contend.
#[cfg(feature = "serve")]
#[global_allocator]
static ALLOC: mimalloc::MiMalloc = mimalloc::MiMalloc;

fn main() -> std::process::ExitCode {
    // Rust ignores SIGPIPE, so printing into a closed pipe (`simulate | head`) would
    // panic; a command-line tool should end quietly instead, as other Unix tools do.
    #[cfg(unix)]
    // SAFETY: called first thing in main, before any thread exists; SIG_DFL is valid.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
    // ONNX Runtime's own telemetry (on by default in its Linux builds since 1.29): a
    // device id and an event queue under ~/.cache/Microsoft, uploaded when a network
    // is there. Nothing leaves this process but its answers: off before any thread.
    sead_planner::policy::runtime::disable_ort_telemetry();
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
