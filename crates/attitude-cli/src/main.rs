//! The `attitude` command-line tool.
use clap::FromArgMatches;

fn main() -> std::process::ExitCode {
    // `Cli::parse` with the defaults of the tuning options shown from the Rust defaults.
    let matches = attitude_cli::cli::command().get_matches();
    let cli = attitude_cli::cli::Cli::from_arg_matches(&matches).unwrap_or_else(|e| e.exit());
    match attitude_cli::run(cli) {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            std::process::ExitCode::FAILURE
        }
    }
}
