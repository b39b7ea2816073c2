//! Zenoh publishing and command handling: the only async code on the vehicle.

/// Arguments of `vehicle-agent run`.
#[derive(Debug, clap::Args)]
pub struct RunArgs {
    /// Vehicle id, used in every Zenoh key (letters, digits, '-' and '_').
    #[arg(long)]
    pub id: String,
}

/// Run one vehicle in real time.
pub fn run(_args: RunArgs) -> anyhow::Result<()> {
    anyhow::bail!("not built yet")
}
