//! `gateway`: Kelpie's shore station. A Zenoh router that vehicles connect to, a fleet registry
//! that discovers them by liveliness, and the HTTP/WebSocket API and browser map for operators.

use clap::Parser;

fn main() -> anyhow::Result<()> {
    let args = gateway::Args::parse();
    if let Some(gateway::Subcommand::Credentials(command)) = &args.command {
        return gateway::credentials(command);
    }
    tracing_subscriber::fmt()
        .with_env_filter(
            tracing_subscriber::EnvFilter::try_from_default_env()
                .unwrap_or_else(|_| "info,zenoh=warn".into()),
        )
        .init();
    let runtime = tokio::runtime::Builder::new_multi_thread()
        .enable_all()
        .build()?;
    runtime.block_on(gateway::run(args))
}
