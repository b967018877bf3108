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
    // The service is the exception (below): it writes to sockets whose clients may
    // hang up, and there a broken pipe must be an error on that connection, never the
    // end of the process.
    #[cfg(unix)]
    // SAFETY: called first thing in main, before any thread exists; SIG_DFL is valid.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
    let cli = sead_planner::cli::Cli::parse();
    #[cfg(unix)]
    if cli.command.writes_to_sockets() {
        // SAFETY: parsing the command line starts no thread; SIG_IGN is valid.
        unsafe {
            libc::signal(libc::SIGPIPE, libc::SIG_IGN);
        }
    }
    // ONNX Runtime's own telemetry (on by default in its Linux builds since 1.29): a
    // device id and an event queue under ~/.cache/Microsoft, uploaded when a network
    // is there. Nothing leaves this process but its answers: off before any thread.
    sead_planner::policy::runtime::disable_ort_telemetry();
    sead_planner::cli::init_tracing(cli.log_format);
    match sead_planner::cli::run(cli) {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            std::process::ExitCode::FAILURE
        }
    }
}
