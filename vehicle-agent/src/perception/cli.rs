//! `vehicle-agent sss ...`: sidescan perception on recorded data.

/// Sidescan subcommands.
#[derive(Debug, clap::Subcommand)]
pub enum SssCommand {
    /// Placeholder until perception lands.
    Info,
}

impl SssCommand {
    /// Run the subcommand.
    pub fn run(self) -> anyhow::Result<()> {
        anyhow::bail!("sidescan perception is not built yet")
    }
}
