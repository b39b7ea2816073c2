//! `vehicle-agent`: Kelpie's on-board stack as a command-line program.

use clap::{Parser, Subcommand};
use vehicle_agent::cli;

#[derive(Debug, Parser)]
#[command(
    name = "vehicle-agent",
    version,
    about = "Kelpie's on-board autonomy stack"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Run one vehicle live (the full stack on the simulated world; real time or --time-scale X),
    /// talking Zenoh to the shore.
    Run(vehicle_agent::link::RunArgs),
    /// Simulator tools.
    #[command(subcommand)]
    Sim(cli::sim::SimCommand),
    /// Sidescan perception on recorded data.
    #[command(subcommand)]
    Sss(cli::sss::SssCommand),
    /// Guidance and control tools.
    #[command(subcommand)]
    Control(cli::control::ControlCommand),
    /// Run one whole mission of the full stack against the simulator, as fast as possible.
    Simulate(cli::simulate::SimulateArgs),
    /// The fault matrix: every fault case over several seeds, with its expected behaviour and
    /// figure, as a table.
    Faults(cli::faults::FaultsArgs),
}

fn main() -> anyhow::Result<()> {
    let cli = Cli::parse();
    match cli.command {
        Command::Run(args) => vehicle_agent::link::run(args),
        Command::Sim(cmd) => cmd.run(),
        Command::Sss(cmd) => cmd.run(),
        Command::Control(cmd) => cmd.run(),
        Command::Simulate(args) => cli::simulate::simulate(args),
        Command::Faults(args) => cli::faults::faults(args),
    }
}
