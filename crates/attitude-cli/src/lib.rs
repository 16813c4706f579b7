//! The library behind the `attitude` command-line tool (so tests can call the subcommands).
//!
//! - [`io`]: the log readers and writers (the `attitude-io` crate, re-exported).
//! - [`cmd`]: the subcommands.
//! - [`plot`]: attitude plots (PNG / SVG, bundled font); [`plot_allan`]: the Allan-deviation plot.

pub mod cli;
pub mod cmd;
pub mod plot;
pub mod plot_allan;
pub mod registry;

pub use attitude_io as io;

/// Runs a parsed command line.
pub fn run(cli: cli::Cli) -> anyhow::Result<()> {
    match cli.command {
        cli::Command::Simulate(a) => cmd::simulate::run(&a),
        cli::Command::Integrate(a) => cmd::integrate::run(&a),
        cli::Command::Eval(a) => cmd::eval::run(&a),
        cli::Command::Run(a) => cmd::run::run(&a),
        cli::Command::Plot(a) => cmd::plot::run(&a),
        cli::Command::Demo(a) => cmd::demo::run(&a),
        cli::Command::Bench(a) => cmd::bench::run(&a),
        cli::Command::Info(a) => cmd::info::run(&a),
        cli::Command::Calibrate(a) => cmd::calibrate::run(&a),
        cli::Command::Export(a) => cmd::export::run(&a),
        cli::Command::Noise(a) => cmd::noise::run(&a),
    }
}
