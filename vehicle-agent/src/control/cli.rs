//! `vehicle-agent control ...`: guidance and control tools (set-point plots).

/// Control subcommands.
#[derive(Debug, clap::Subcommand)]
pub enum ControlCommand {
    /// Placeholder until guidance and control land.
    Info,
}

impl ControlCommand {
    /// Run the subcommand.
    pub fn run(self) -> anyhow::Result<()> {
        anyhow::bail!("guidance and control tools are not built yet")
    }
}
