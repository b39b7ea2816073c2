//! Kelpie's shore gateway as a library, so that tests and benchmarks can start it in-process.
//!
//! The shell (`run`) owns the Zenoh router session, the HTTP server and the simulated vehicles;
//! the fleet registry (`fleet`) is plain state updated from decoded messages.
//!
//! The shore knows a vehicle only by what it says: `protocol` messages over Zenoh and IMC through
//! `imc`/`kelpie-imc`. It must not know the vehicle's insides (autonomy, simulator, hardware): the
//! one exception is `simulated`, which hosts `--sim` vehicles through the `vehicle-agent`
//! composition exactly as separate processes would run.

pub mod audit_feed;
pub mod auth;
pub mod farm;
pub mod fleet;
pub mod http;
pub mod neptus;
pub mod router;
pub mod simulated;
pub mod store;
pub mod tiles;
pub mod vehicle_query;

use std::net::SocketAddr;
use std::path::PathBuf;
use std::sync::Arc;

use anyhow::{anyhow, Context};
use tokio::sync::watch;
use vehicle_agent::link::{TimeScale, TimeScaleError};

/// clap value parser for `--sim-time-scale`.
fn parse_sim_time_scale(text: &str) -> Result<TimeScale, TimeScaleError> {
    TimeScale::parse(text, "--sim-time-scale")
}

/// Command-line arguments of `gateway`.
#[derive(Debug, Clone, clap::Parser)]
#[command(name = "gateway", version, about = "Kelpie's shore station")]
pub struct Args {
    /// Address of the HTTP server (API, WebSocket and the browser map).
    #[arg(long, default_value = "127.0.0.1:8080")]
    pub http: SocketAddr,
    /// Zenoh endpoint the router listens on; vehicles connect here.
    #[arg(long, default_value = "tcp/127.0.0.1:7447")]
    pub zenoh_listen: String,
    /// Zenoh endpoints of other routers (another gateway) to connect to.
    #[arg(long)]
    pub zenoh_connect: Vec<String>,
    /// Directory for the gateway's state (token, database).
    #[arg(long, default_value = "data")]
    pub data_dir: PathBuf,
    /// Bearer token required by every request that changes anything (else KELPIE_TOKEN, else
    /// generated once and kept in the data directory).
    #[arg(long, env = "KELPIE_TOKEN", hide_env_values = true)]
    pub token: Option<String>,
    /// Start this many simulated vehicles (`sim-1` ..., the full stack, waiting at the surface
    /// for a plan), each with its own Zenoh session to this router.
    #[arg(long, default_value_t = 0)]
    pub sim: usize,
    /// Scenario of the simulated vehicles (built-in name or scenario TOML file).
    #[arg(long, default_value = "kristineberg")]
    pub sim_scenario: String,
    /// Run the simulated vehicles' clocks this many times faster than the wall clock, 0.1-100.
    #[arg(long, default_value = "1", value_parser = parse_sim_time_scale, allow_negative_numbers = true)]
    pub sim_time_scale: TimeScale,
    /// Directory of the browser map (`web/` of the repository).
    #[arg(long, default_value = concat!(env!("CARGO_MANIFEST_DIR"), "/../web"))]
    pub web_dir: PathBuf,
    /// Name of this gateway in the audit trail.
    #[arg(long, default_value = "shore")]
    pub name: String,
    /// A web origin (`https://ops.example:8443`) whose pages may open the WebSocket, besides the
    /// gateway's own address; repeat for more.
    #[arg(long = "allow-origin", value_name = "ORIGIN")]
    pub allow_origin: Vec<String>,
    /// An MBTiles file of map tiles (PNG, JPEG or WebP) the page offers as a base layer, for
    /// operators with no internet.
    #[arg(long, value_name = "FILE")]
    pub tiles: Option<PathBuf>,
    #[command(flatten)]
    pub neptus: neptus::NeptusArgs,
}

/// Run the gateway until Ctrl-C.
pub async fn run(args: Args) -> anyhow::Result<()> {
    std::fs::create_dir_all(&args.data_dir)
        .with_context(|| format!("creating the data directory {}", args.data_dir.display()))?;
    let token = auth::load_or_create_token(args.token.clone(), &args.data_dir)?;
    let session = zenoh::open(router::router_config(
        &args.zenoh_listen,
        &args.zenoh_connect,
    )?)
    .await
    .map_err(|e| anyhow!("starting the Zenoh router on {}: {e}", args.zenoh_listen))?;
    let db_path = args.data_dir.join(store::DB_FILE);
    let store = Arc::new(
        store::Store::open(&db_path).with_context(|| format!("opening {}", db_path.display()))?,
    );
    let tiles = match &args.tiles {
        Some(path) => Some(Arc::new(
            tiles::Tiles::open(path, http::TILE_URL).context("--tiles")?,
        )),
        None => None,
    };
    let fleet = Arc::new(fleet::Fleet::new());
    fleet.remember(&store.known_vehicles()?);
    let watcher = fleet::watch(session.clone(), fleet.clone(), Some(store.clone())).await?;
    let audit_feed = audit_feed::forward(store.clone(), fleet.clone());

    let (stop_tx, stop_rx) = watch::channel(false);
    let sim_options = simulated::SimOptions {
        scenario: args.sim_scenario.clone(),
        time_scale: args.sim_time_scale,
    };
    let vehicles =
        simulated::start(args.sim, &args.zenoh_listen, &sim_options, stop_rx.clone()).await?;
    let neptus = if args.neptus.no_neptus {
        None
    } else {
        Some(
            neptus::start_with_store(
                args.neptus.clone(),
                fleet.clone(),
                session.clone(),
                args.name.clone(),
                Some(store.clone()),
                stop_rx.clone(),
            )
            .await?,
        )
    };

    let listener = tokio::net::TcpListener::bind(args.http)
        .await
        .with_context(|| format!("binding the HTTP server to {}", args.http))?;
    let local = listener.local_addr()?;
    let state = http::AppState {
        fleet: fleet.clone(),
        store: store.clone(),
        session: session.clone(),
        token: Arc::new(token.value.clone()),
        gateway_name: Arc::new(args.name.clone()),
        origins: Arc::new(http::origin::AllowedOrigins::new(local, &args.allow_origin)),
        unauthorized: Arc::new(http::UnauthorizedLog::default()),
        tiles,
    };
    let app = http::router(state, &args.web_dir);
    // The token in the fragment signs the page in; a fragment never reaches a server or a log.
    println!(
        "Kelpie shore station: open {} in a browser",
        page_address(local, &token.value)
    );
    if token.generated {
        println!("Operator token (kept in {})", token.path.display());
    }
    let mut shutdown = stop_rx.clone();
    let server = axum::serve(listener, app).with_graceful_shutdown(async move {
        let _ = shutdown.wait_for(|stop| *stop).await;
    });
    let signal = tokio::spawn(async move {
        let _ = tokio::signal::ctrl_c().await;
        let _ = stop_tx.send(true);
    });
    server.await.context("HTTP server")?;
    signal.abort();
    for vehicle in vehicles {
        let _ = vehicle.await;
    }
    if let Some(neptus) = neptus {
        let _ = neptus.await;
    }
    watcher.abort();
    audit_feed.abort();
    let _ = session.close().await;
    Ok(())
}

/// The page's address on `local` with the operator token in its fragment (`#token=`), which the
/// page takes and then removes from the address bar.
pub fn page_address(local: SocketAddr, token: &str) -> String {
    let host = if local.ip().is_unspecified() {
        // Bound to every interface: loopback reaches it from this machine.
        SocketAddr::new(std::net::Ipv4Addr::LOCALHOST.into(), local.port())
    } else {
        local
    };
    let token: String = url_fragment(token);
    format!("http://{host}/#token={token}")
}

/// `text` percent-encoded for a URL fragment value (letters, digits and `-._~` kept).
fn url_fragment(text: &str) -> String {
    text.bytes()
        .map(|b| {
            if b.is_ascii_alphanumeric() || b"-._~".contains(&b) {
                (b as char).to_string()
            } else {
                format!("%{b:02X}")
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::Parser;

    #[test]
    fn the_page_address_carries_the_token_in_its_fragment() {
        let local: SocketAddr = "127.0.0.1:8080".parse().expect("addr");
        assert_eq!(
            page_address(local, "abc123"),
            "http://127.0.0.1:8080/#token=abc123"
        );
        let any: SocketAddr = "0.0.0.0:9000".parse().expect("addr");
        assert_eq!(
            page_address(any, "a b&c"),
            "http://127.0.0.1:9000/#token=a%20b%26c"
        );
    }

    #[test]
    fn sim_flags_default_to_kristineberg_in_real_time() {
        let args = Args::try_parse_from(["gateway", "--sim", "2"]).expect("parse");
        assert_eq!(args.sim, 2);
        assert_eq!(args.sim_scenario, "kristineberg");
        assert_eq!(args.sim_time_scale, TimeScale::REAL_TIME);
        let args = Args::try_parse_from(["gateway", "--sim-time-scale", "20"]).expect("parse");
        assert_eq!(args.sim_time_scale.factor(), 20.0);
    }

    #[test]
    fn a_sim_time_scale_outside_its_range_is_refused_naming_the_flag() {
        for bad in ["0.01", "101", "NaN", "-inf", "-1", "x"] {
            let flag = format!("--sim-time-scale={bad}");
            let err = Args::try_parse_from(["gateway", flag.as_str()]).expect_err(bad);
            assert!(err.to_string().contains("--sim-time-scale"), "{bad}: {err}");
            assert_eq!(err.kind(), clap::error::ErrorKind::ValueValidation, "{bad}");
        }
    }
}
