//! Load benchmark of one gateway: N simulated vehicles publishing telemetry at 10 Hz and M
//! WebSocket clients, reporting the latency from a vehicle's publish to a browser client's
//! receipt (p50, p99, max) and the gateway's CPU and memory.
//!
//! ```sh
//! cargo build --release -p gateway --bins --examples
//! target/release/examples/fleet_load --vehicles 50 --clients 20 --seconds 30
//! ```
//! The gateway runs as its own process (found next to this example's directory) so its CPU time
//! and resident memory are read from /proc alone. Traffic stays on 127.0.0.1.

use std::net::TcpListener;
use std::path::PathBuf;
use std::process::{Command, Stdio};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

use anyhow::{anyhow, Context};
use clap::Parser;
use futures::StreamExt;
use protocol::keys::{vehicle_key, Topic};
use protocol::{encode, Telemetry, VehicleMode};
use zenoh::qos::CongestionControl;

#[derive(Debug, Parser)]
struct Args {
    #[arg(long, default_value_t = 50)]
    vehicles: usize,
    #[arg(long, default_value_t = 20)]
    clients: usize,
    /// Measured duration after a warm-up of 5 s.
    #[arg(long, default_value_t = 30)]
    seconds: u64,
    #[arg(long, default_value_t = 10.0)]
    rate_hz: f64,
}

fn free_port() -> anyhow::Result<u16> {
    Ok(TcpListener::bind("127.0.0.1:0")?.local_addr()?.port())
}

fn unix_now_s() -> f64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map(|d| d.as_secs_f64())
        .unwrap_or(0.0)
}

/// (utime + stime) in clock ticks and resident set size in KiB of `pid`.
fn proc_usage(pid: u32) -> anyhow::Result<(u64, u64)> {
    let stat = std::fs::read_to_string(format!("/proc/{pid}/stat"))?;
    let after_name = stat
        .rsplit_once(')')
        .map(|(_, rest)| rest)
        .ok_or_else(|| anyhow!("bad stat"))?;
    let fields: Vec<&str> = after_name.split_whitespace().collect();
    let ticks = fields
        .get(11)
        .and_then(|u| u.parse::<u64>().ok())
        .unwrap_or(0)
        + fields
            .get(12)
            .and_then(|s| s.parse::<u64>().ok())
            .unwrap_or(0);
    let status = std::fs::read_to_string(format!("/proc/{pid}/status"))?;
    let rss_kib = status
        .lines()
        .find(|l| l.starts_with("VmRSS:"))
        .and_then(|l| l.split_whitespace().nth(1))
        .and_then(|v| v.parse().ok())
        .unwrap_or(0);
    Ok((ticks, rss_kib))
}

fn percentile(sorted: &[f64], p: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    let rank = ((p / 100.0) * (sorted.len() - 1) as f64).round() as usize;
    sorted[rank.min(sorted.len() - 1)]
}

#[tokio::main(flavor = "multi_thread", worker_threads = 2)]
async fn main() -> anyhow::Result<()> {
    let args = Args::parse();
    let exe = std::env::current_exe()?;
    let gateway_bin: PathBuf = exe
        .parent()
        .and_then(|examples| examples.parent())
        .map(|dir| dir.join("gateway"))
        .ok_or_else(|| anyhow!("cannot locate the gateway binary"))?;
    let http_port = free_port()?;
    let zenoh = format!("tls/127.0.0.1:{}", free_port()?);
    let data = std::env::temp_dir().join(format!("kelpie-load-{}", std::process::id()));
    std::fs::create_dir_all(&data)?;
    // Every load vehicle is admitted to the fleet, with its own certificate, before the router
    // starts (it reads the fleet at start).
    gateway::pki::ensure(&data, "shore", &[])?;
    for index in 0..args.vehicles {
        gateway::pki::issue_vehicle(&data, &format!("load-{index}"), None)?;
    }
    let mut gateway = Command::new(&gateway_bin)
        .args([
            "--http",
            &format!("127.0.0.1:{http_port}"),
            "--zenoh-listen",
            &zenoh,
        ])
        .args(["--data-dir", &data.display().to_string(), "--token", "load"])
        .env("RUST_LOG", "warn")
        .stdout(Stdio::null())
        .spawn()
        .with_context(|| format!("starting {}", gateway_bin.display()))?;
    let pid = gateway.id();
    let result = run(&args, http_port, &zenoh, pid, &data).await;
    let _ = gateway.kill();
    let _ = gateway.wait();
    let _ = std::fs::remove_dir_all(&data);
    result
}

async fn run(
    args: &Args,
    http_port: u16,
    zenoh: &str,
    pid: u32,
    data: &std::path::Path,
) -> anyhow::Result<()> {
    // Wait for the HTTP server.
    let deadline = Instant::now() + Duration::from_secs(20);
    while std::net::TcpStream::connect(("127.0.0.1", http_port)).is_err() {
        if Instant::now() > deadline {
            anyhow::bail!("the gateway did not come up");
        }
        tokio::time::sleep(Duration::from_millis(100)).await;
    }
    let latencies = Arc::new(Mutex::new(Vec::<f64>::new()));
    let measuring = Arc::new(std::sync::atomic::AtomicBool::new(false));
    let mut tasks = Vec::new();
    for _ in 0..args.clients {
        let url = format!("ws://127.0.0.1:{http_port}/api/ws");
        let (mut socket, _) = tokio_tungstenite::connect_async(url)
            .await
            .context("WebSocket")?;
        let latencies = latencies.clone();
        let measuring = measuring.clone();
        tasks.push(tokio::spawn(async move {
            while let Some(Ok(message)) = socket.next().await {
                let now = unix_now_s();
                let Ok(text) = message.into_text() else {
                    continue;
                };
                if !measuring.load(std::sync::atomic::Ordering::Relaxed) {
                    continue;
                }
                let Ok(value) = serde_json::from_str::<serde_json::Value>(&text) else {
                    continue;
                };
                if let Some(sent) = value["vehicle"]["fix_time_unix_s"].as_f64() {
                    if let Ok(mut l) = latencies.lock() {
                        l.push(now - sent);
                    }
                }
            }
        }));
    }
    let period = Duration::from_secs_f64(1.0 / args.rate_hz);
    for index in 0..args.vehicles {
        let id = format!("load-{index}");
        let bundle = data.join(gateway::pki::PKI_DIR).join("issued").join(&id);
        let creds = vehicle_agent::link::Credentials::from_dir(&bundle)?;
        let session = vehicle_agent::link::open_client(zenoh, &creds).await?;
        tasks.push(tokio::spawn(async move {
            let Ok(alive) = vehicle_key(&id, Topic::Alive) else {
                return;
            };
            let Ok(key) = vehicle_key(&id, Topic::Telemetry) else {
                return;
            };
            let Ok(_token) = session.liveliness().declare_token(alive).await else {
                return;
            };
            let Ok(publisher) = session
                .declare_publisher(key)
                .congestion_control(CongestionControl::Drop)
                .await
            else {
                return;
            };
            // Stagger the vehicles over one period.
            tokio::time::sleep(period.mul_f64(index as f64 / 50.0)).await;
            let mut tick = tokio::time::interval(period);
            let mut n = 0u64;
            loop {
                tick.tick().await;
                n += 1;
                let t = Telemetry {
                    vehicle_id: id.clone(),
                    time_unix_s: unix_now_s(),
                    lat: 58.25 + index as f64 * 1e-4,
                    lon: 11.45 + n as f64 * 1e-6,
                    north_m: 0.0,
                    east_m: 0.0,
                    depth_m: 2.0,
                    altitude_m: Some(13.0),
                    heading_deg: 90.0,
                    pitch_deg: 0.0,
                    speed_mps: 1.0,
                    position_std_m: 0.5,
                    mode: VehicleMode::Executing,
                    battery_fraction: 0.9,
                    bt_tip: Some("FollowLine".into()),
                    depth_setpoint_m: Some(2.0),
                    heading_setpoint_deg: Some(90.0),
                };
                let _ = publisher.put(encode(&t)).await;
            }
        }));
    }
    println!(
        "{} vehicles at {} Hz, {} WebSocket clients; warming up 5 s",
        args.vehicles, args.rate_hz, args.clients
    );
    tokio::time::sleep(Duration::from_secs(5)).await;
    let ticks_per_s = 100.0; // Linux USER_HZ
    let (cpu0, _) = proc_usage(pid)?;
    let wall0 = Instant::now();
    measuring.store(true, std::sync::atomic::Ordering::Relaxed);
    let mut peak_rss_kib = 0;
    for _ in 0..args.seconds {
        tokio::time::sleep(Duration::from_secs(1)).await;
        peak_rss_kib = peak_rss_kib.max(proc_usage(pid)?.1);
    }
    measuring.store(false, std::sync::atomic::Ordering::Relaxed);
    let (cpu1, rss_kib) = proc_usage(pid)?;
    let wall = wall0.elapsed().as_secs_f64();
    let mut samples = latencies.lock().map(|l| l.clone()).unwrap_or_default();
    samples.sort_by(f64::total_cmp);
    let expected = args.vehicles as f64 * args.rate_hz * args.clients as f64 * wall;
    println!(
        "received {} of {:.0} expected vehicle updates ({:.1} %)",
        samples.len(),
        expected,
        100.0 * samples.len() as f64 / expected
    );
    println!(
        "latency publish -> browser client: p50 {:.2} ms, p99 {:.2} ms, max {:.2} ms",
        1e3 * percentile(&samples, 50.0),
        1e3 * percentile(&samples, 99.0),
        1e3 * samples.last().copied().unwrap_or(f64::NAN)
    );
    println!(
        "gateway: CPU {:.1} % of one core, RSS {:.1} MiB (peak {:.1} MiB)",
        100.0 * (cpu1 - cpu0) as f64 / ticks_per_s / wall,
        rss_kib as f64 / 1024.0,
        peak_rss_kib as f64 / 1024.0
    );
    for task in tasks {
        task.abort();
    }
    Ok(())
}
