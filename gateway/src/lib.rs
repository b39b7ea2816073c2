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
pub mod event_replay;
pub mod farm;
pub mod fleet;
pub mod fleet_inspection;
pub mod http;
pub mod neptus;
pub mod pki;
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
#[command(
    name = "gateway",
    version,
    about = "Kelpie's shore station",
    args_conflicts_with_subcommands = true
)]
pub struct Args {
    /// Manage the fleet's certificates instead of running the station.
    #[command(subcommand)]
    pub command: Option<Subcommand>,
    /// Address of the HTTP server (API, WebSocket and the browser map).
    #[arg(long, default_value = "127.0.0.1:8080")]
    pub http: SocketAddr,
    /// Zenoh endpoint the router listens on (TLS); vehicles connect here with their fleet
    /// certificates.
    #[arg(long, default_value = "tls/127.0.0.1:7447")]
    pub zenoh_listen: String,
    /// Zenoh endpoints (TLS) of other routers (another gateway) to connect to.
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
    /// An MBTiles or PMTiles file of map tiles (PNG, JPEG or WebP) the page offers as a base
    /// layer, for operators with no internet.
    #[arg(long, value_name = "FILE")]
    pub tiles: Option<PathBuf>,
    #[command(flatten)]
    pub neptus: neptus::NeptusArgs,
}

/// `gateway credentials ...`: the fleet's certificates (docs/security.md).
#[derive(Debug, Clone, clap::Subcommand)]
pub enum Subcommand {
    /// Issue, list and revoke the fleet's certificates.
    #[command(subcommand)]
    Credentials(CredentialsCommand),
}

/// What `gateway credentials` does; each works on the data directory of the gateway that holds
/// the fleet's CA, and a running gateway takes the change at its next start.
#[derive(Debug, Clone, clap::Subcommand)]
pub enum CredentialsCommand {
    /// Create the fleet's CA and this gateway's certificate, as a first start does (nothing
    /// changes when they exist).
    Init {
        /// This gateway's name (`--name` of the gateway).
        #[arg(long, default_value = "shore")]
        name: String,
        #[arg(long, default_value = "data")]
        data_dir: PathBuf,
        /// Host names or addresses vehicles reach this gateway's router at, besides
        /// localhost and 127.0.0.1.
        #[arg(long)]
        host: Vec<String>,
    },
    /// Admit vehicle ID and write its bundle (ca.pem, vehicle.pem, vehicle.key) for
    /// `vehicle-agent run --credentials DIR`.
    Vehicle {
        id: String,
        #[arg(long, default_value = "data")]
        data_dir: PathBuf,
        /// Where to write the bundle (default DATA_DIR/pki/issued/ID).
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Admit another gateway NAME and write its pki/ directory (no CA key) into OUT.
    Gateway {
        name: String,
        #[arg(long, default_value = "data")]
        data_dir: PathBuf,
        /// Host names or addresses the new gateway's router is reached at.
        #[arg(long)]
        host: Vec<String>,
        /// Its pki/ directory, e.g. OTHER_DATA_DIR/pki.
        #[arg(long)]
        out: PathBuf,
    },
    /// Print the vehicles and gateways the router admits.
    List {
        #[arg(long, default_value = "data")]
        data_dir: PathBuf,
    },
    /// Take vehicle ID out of the fleet: from the gateway's next start its certificate is
    /// still valid TLS but may do nothing.
    Revoke {
        id: String,
        #[arg(long, default_value = "data")]
        data_dir: PathBuf,
    },
}

/// Carry out `gateway credentials ...`, printing what it wrote.
pub fn credentials(command: &CredentialsCommand) -> anyhow::Result<()> {
    match command {
        CredentialsCommand::Init {
            name,
            data_dir,
            host,
        } => {
            let pki = pki::ensure(data_dir, name, host)?;
            println!(
                "gateway {name}: fleet CA {} and certificate {}",
                pki.ca_cert.display(),
                pki.cert.display()
            );
        }
        CredentialsCommand::Vehicle { id, data_dir, out } => {
            let files = pki::issue_vehicle(data_dir, id, out.as_deref())?;
            println!(
                "vehicle {id} admitted; its credentials are in {} (restart the gateway to admit it)",
                files.dir.display()
            );
        }
        CredentialsCommand::Gateway {
            name,
            data_dir,
            host,
            out,
        } => {
            pki::issue_gateway(data_dir, name, host, out)?;
            println!(
                "gateway {name} admitted; its pki directory is {}",
                out.display()
            );
        }
        CredentialsCommand::List { data_dir } => {
            let fleet = pki::FleetList::load(&data_dir.join(pki::PKI_DIR))?;
            for g in &fleet.gateways {
                println!("gateway {g}");
            }
            for v in &fleet.vehicles {
                println!("vehicle {v}");
            }
        }
        CredentialsCommand::Revoke { id, data_dir } => {
            let dir = data_dir.join(pki::PKI_DIR);
            let mut fleet = pki::FleetList::load(&dir)?;
            if !fleet.vehicles.remove(id) {
                anyhow::bail!("vehicle {id} is not in the fleet of {}", dir.display());
            }
            fleet.save(&dir)?;
            println!("vehicle {id} revoked (from the gateway's next start)");
        }
    }
    Ok(())
}

/// The host part of a `tls/HOST:PORT` endpoint, for the gateway's certificate.
fn endpoint_host(endpoint: &str) -> Option<String> {
    let address = endpoint.split_once('/')?.1;
    let (host, _port) = address.rsplit_once(':')?;
    Some(
        host.trim_start_matches('[')
            .trim_end_matches(']')
            .to_string(),
    )
}

/// Run the gateway until Ctrl-C.
pub async fn run(args: Args) -> anyhow::Result<()> {
    std::fs::create_dir_all(&args.data_dir)
        .with_context(|| format!("creating the data directory {}", args.data_dir.display()))?;
    let token = auth::load_or_create_token(args.token.clone(), &args.data_dir)?;
    router::require_tls("--zenoh-listen", &args.zenoh_listen)?;
    let hosts: Vec<String> = endpoint_host(&args.zenoh_listen).into_iter().collect();
    let gateway_pki = pki::ensure(&args.data_dir, &args.name, &hosts)
        .with_context(|| format!("the fleet's certificates in {}", args.data_dir.display()))?;
    let mut fleet_list = gateway_pki.fleet.clone();
    let sim_credentials = simulated::issue_credentials(&gateway_pki, args.sim)?;
    for index in 1..=args.sim {
        fleet_list.vehicles.insert(simulated::vehicle_id(index));
    }
    let tls = router::RouterTls {
        ca_cert: gateway_pki.ca_cert.clone(),
        cert: gateway_pki.cert.clone(),
        key: gateway_pki.key.clone(),
    };
    let session = zenoh::open(router::router_config(
        &args.zenoh_listen,
        &args.zenoh_connect,
        &tls,
        &fleet_list,
    )?)
    .await
    .map_err(|e| anyhow!("starting the Zenoh router on {}: {e}", args.zenoh_listen))?;
    let db_path = args.data_dir.join(store::DB_FILE);
    let store = Arc::new(
        store::Store::open(&db_path).with_context(|| format!("opening {}", db_path.display()))?,
    );
    let tiles = match &args.tiles {
        Some(path) => Some(Arc::new(
            tiles::Tiles::open(path, http::TILE_URL)
                .await
                .context("--tiles")?,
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
    let vehicles = simulated::start(
        &sim_credentials,
        &args.zenoh_listen,
        &sim_options,
        stop_rx.clone(),
    )
    .await?;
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
        fleet_inspections: Arc::new(fleet_inspection::FleetInspections::new()),
        sim_clock_rates: Arc::new(
            (1..=args.sim)
                .map(|k| (simulated::vehicle_id(k), args.sim_time_scale.factor()))
                .collect(),
        ),
    };
    let background = http::background(state.clone());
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
        interrupted().await;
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
    background.abort();
    let _ = session.close().await;
    Ok(())
}

/// Resolves on Ctrl-C (SIGINT), saying so in the log. If the handler cannot be installed it
/// never resolves: a station that cannot hear Ctrl-C keeps serving (stop it with SIGTERM), rather
/// than stopping at once and silently.
async fn interrupted() {
    match tokio::signal::ctrl_c().await {
        Ok(()) => tracing::warn!("interrupted (Ctrl-C): stopping the shore station"),
        Err(e) => {
            tracing::error!("cannot listen for Ctrl-C ({e}): stop the station with SIGTERM");
            std::future::pending::<()>().await;
        }
    }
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
