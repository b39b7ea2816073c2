//! `vehicle-agent sim ...`: simulator tools for people (sidescan waterfall pictures).

/// Simulator subcommands.
#[derive(Debug, clap::Subcommand)]
pub enum SimCommand {
    /// Placeholder until the simulator lands.
    Info,
}

impl SimCommand {
    /// Run the subcommand.
    pub fn run(self) -> anyhow::Result<()> {
        anyhow::bail!("the simulator tools are not built yet")
    }
}
