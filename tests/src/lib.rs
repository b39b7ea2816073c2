//! Helpers shared by Kelpie's end-to-end tests: finding the built binaries, free loopback ports,
//! child processes that are killed when a test ends, and a blocking HTTP call (ureq).

use std::net::TcpListener;
use std::path::PathBuf;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

/// The directory holding the workspace's binaries (next to this test's own executable).
pub fn bin_dir() -> PathBuf {
    let exe = std::env::current_exe().expect("test executable path");
    // target/<profile>/deps/<test>-<hash>
    exe.parent()
        .and_then(|deps| deps.parent())
        .expect("target/<profile>")
        .to_path_buf()
}

/// The Python interpreter holding the peers (imcpy for the emulated Neptus console):
/// `$KELPIE_PYTHON`, else the `.venv` the README's test command creates; fails the test, never
/// skips it, when neither exists.
pub fn python() -> PathBuf {
    if let Some(p) = std::env::var_os("KELPIE_PYTHON") {
        let p = PathBuf::from(p);
        assert!(
            p.exists(),
            "KELPIE_PYTHON={} does not exist: the Python peers are missing (run the README's test command)",
            p.display()
        );
        return p;
    }
    let venv = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../.venv/bin/python3");
    assert!(
        venv.exists(),
        "the Python peers are missing: set KELPIE_PYTHON to a Python with imcpy, or run the README's \
         test command (it creates {})",
        venv.display()
    );
    venv
}

/// Path of a workspace binary; fails with the command to build it when missing.
pub fn binary(name: &str) -> PathBuf {
    let path = bin_dir().join(name);
    assert!(
        path.exists(),
        "{} is missing: build the binaries first (cargo build --workspace --bins), as the README's test command does",
        path.display()
    );
    path
}

/// A TCP port on 127.0.0.1 that was free a moment ago.
pub fn free_port() -> u16 {
    TcpListener::bind("127.0.0.1:0")
        .and_then(|l| l.local_addr())
        .map(|a| a.port())
        .expect("a free port")
}

/// A child process killed when dropped.
pub struct ChildGuard {
    pub child: Child,
    pub name: String,
    /// Whether [`ChildGuard::kill`] ended it (then its end is no news).
    killed: bool,
    /// Where its output goes, when not to the test's: shown if it ends on its own.
    log: Option<PathBuf>,
}

impl ChildGuard {
    /// Start `program` with `args`, its output inherited so a failing test shows it.
    pub fn spawn(name: &str, program: PathBuf, args: &[String]) -> Self {
        let child = Command::new(&program)
            .args(args)
            .env("RUST_LOG", "warn")
            .stdin(Stdio::null())
            .spawn()
            .unwrap_or_else(|e| panic!("starting {}: {e}", program.display()));
        Self::new(name, child)
    }

    /// Guard `child`, started by the caller (to send its output elsewhere, say).
    pub fn new(name: &str, child: Child) -> Self {
        Self {
            child,
            name: name.to_string(),
            killed: false,
            log: None,
        }
    }

    /// Start `program` with `args`, its standard output and error written to `log`, whose last
    /// lines are shown if it ends before the test does or the test fails (a panic message or
    /// warning that the test's own failure would not show). Its log filter is `warn`, or
    /// `$KELPIE_TEST_CHILD_LOG` (say `info`) when chasing a failure.
    pub fn spawn_logged(name: &str, program: PathBuf, args: &[String], log: PathBuf) -> Self {
        let file = std::fs::File::create(&log)
            .unwrap_or_else(|e| panic!("creating {}: {e}", log.display()));
        let out = file
            .try_clone()
            .unwrap_or_else(|e| panic!("{}: {e}", log.display()));
        let filter = std::env::var("KELPIE_TEST_CHILD_LOG").unwrap_or_else(|_| "warn".into());
        let child = Command::new(&program)
            .args(args)
            .env("RUST_LOG", filter)
            .stdin(Stdio::null())
            .stdout(out)
            .stderr(file)
            .spawn()
            .unwrap_or_else(|e| panic!("starting {}: {e}", program.display()));
        let mut guard = Self::new(name, child);
        guard.log = Some(log);
        guard
    }

    /// Kill it now (SIGKILL) and reap it.
    pub fn kill(&mut self) {
        self.killed = true;
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

impl Drop for ChildGuard {
    /// Kill the process. First say so when it had already ended on its own, with how (its exit
    /// code or the signal that ended it), which a failing test's "connection refused" cannot; and
    /// when it ended so or the test is failing, show the last of its logged output.
    fn drop(&mut self) {
        let ended = if self.killed {
            None
        } else {
            self.child.try_wait().ok().flatten()
        };
        if let Some(status) = ended {
            use std::os::unix::process::ExitStatusExt;
            match status.signal() {
                Some(signal) => {
                    eprintln!("{} ended before the test did: signal {signal}", self.name)
                }
                None => eprintln!("{} ended before the test did: {status}", self.name),
            }
        }
        if ended.is_some() || std::thread::panicking() {
            if let Some(text) = self
                .log
                .as_ref()
                .and_then(|p| std::fs::read_to_string(p).ok())
            {
                let lines: Vec<&str> = text.lines().collect();
                let tail = &lines[lines.len().saturating_sub(40)..];
                eprintln!("{}'s last output:\n{}", self.name, tail.join("\n"));
            }
        }
        self.kill();
    }
}

/// A minimal HTTP/1.1 response.
#[derive(Debug)]
pub struct Response {
    pub status: u16,
    pub body: String,
}

impl Response {
    /// The body as JSON.
    pub fn json(&self) -> serde_json::Value {
        serde_json::from_str(&self.body).unwrap_or_else(|e| panic!("not JSON ({e}): {}", self.body))
    }
}

/// Send one HTTP request to 127.0.0.1:`port` and read the whole response (any status: a 4xx
/// is an answer to check, not an error).
pub fn http(
    port: u16,
    method: &str,
    path: &str,
    token: Option<&str>,
    body: Option<&str>,
) -> std::io::Result<Response> {
    let agent: ureq::Agent = ureq::Agent::config_builder()
        .http_status_as_error(false)
        .timeout_global(Some(Duration::from_secs(10)))
        .build()
        .into();
    let mut request = ureq::http::Request::builder()
        .method(method)
        .uri(format!("http://127.0.0.1:{port}{path}"))
        .header("Content-Type", "application/json");
    if let Some(t) = token {
        request = request.header("Authorization", format!("Bearer {t}"));
    }
    let request = request
        .body(body.unwrap_or("").to_string())
        .map_err(std::io::Error::other)?;
    let mut response = agent.run(request).map_err(std::io::Error::other)?;
    let status = response.status().as_u16();
    let body = response
        .body_mut()
        .read_to_string()
        .map_err(std::io::Error::other)?;
    Ok(Response { status, body })
}

/// Poll `probe` every 100 ms until it returns `Some`, or give up after `limit`.
pub fn wait_for<T>(limit: Duration, mut probe: impl FnMut() -> Option<T>) -> Option<T> {
    let start = Instant::now();
    loop {
        if let Some(value) = probe() {
            return Some(value);
        }
        if start.elapsed() > limit {
            return None;
        }
        std::thread::sleep(Duration::from_millis(100));
    }
}

/// A temporary directory removed when dropped.
pub struct TempDir(pub PathBuf);

impl TempDir {
    /// A new empty directory under the system's temp dir, named after `label`.
    pub fn new(label: &str) -> Self {
        let path = std::env::temp_dir().join(format!(
            "kelpie-{label}-{}-{}",
            std::process::id(),
            free_port()
        ));
        let _ = std::fs::remove_dir_all(&path);
        std::fs::create_dir_all(&path).expect("temp dir");
        Self(path)
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// Run `gateway credentials ARGS...` to completion; fails the test with its output otherwise.
pub fn gateway_credentials(args: &[&str]) {
    let out = Command::new(binary("gateway"))
        .arg("credentials")
        .args(args)
        .output()
        .expect("running gateway credentials");
    assert!(
        out.status.success(),
        "gateway credentials {args:?}: {}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
}

/// The credentials bundle `gateway credentials vehicle ID` writes for vehicle `id` in `data_dir`.
pub fn vehicle_credentials(data_dir: &std::path::Path, id: &str) -> PathBuf {
    data_dir.join("pki").join("issued").join(id)
}

/// Admit vehicle `id` to the fleet of the gateway whose data directory is `data_dir` (which
/// holds the fleet's CA: `gateway credentials init` or a first start made it) and return its
/// credentials bundle. The gateway's router admits it
/// from its next start on.
pub fn admit_vehicle(data_dir: &std::path::Path, id: &str) -> PathBuf {
    let dir = data_dir.display().to_string();
    gateway_credentials(&["vehicle", id, "--data-dir", &dir]);
    vehicle_credentials(data_dir, id)
}

/// Ports and paths of one gateway under test.
#[derive(Debug, Clone)]
pub struct GatewayPorts {
    pub http_port: u16,
    pub zenoh_endpoint: String,
    pub data_dir: PathBuf,
    pub token: String,
    pub name: String,
    pub connect: Vec<String>,
    /// Vehicles admitted to the fleet when the gateway starts (the router reads its fleet at
    /// start; `start_vehicle` needs the vehicle here).
    pub vehicles: Vec<String>,
}

impl GatewayPorts {
    /// Fresh free ports, data in `data_dir`.
    pub fn new(data_dir: &std::path::Path, name: &str) -> Self {
        Self {
            http_port: free_port(),
            zenoh_endpoint: format!("tls/127.0.0.1:{}", free_port()),
            data_dir: data_dir.to_path_buf(),
            token: "test-token".into(),
            name: name.into(),
            connect: vec![],
            vehicles: vec![],
        }
    }

    /// These ports with `ids` admitted at start.
    pub fn with_vehicles(mut self, ids: &[&str]) -> Self {
        self.vehicles.extend(ids.iter().map(|s| s.to_string()));
        self
    }

    /// Set `other` up as a second gateway of this one's fleet (its certificate from this one's
    /// CA, both admitting each other) connecting to this one; call before starting either.
    pub fn join(&self, other: &mut GatewayPorts) {
        self.ensure_pki();
        let out = other.data_dir.join("pki").display().to_string();
        let dir = self.data_dir.display().to_string();
        gateway_credentials(&["gateway", &other.name, "--data-dir", &dir, "--out", &out]);
        other.connect = vec![self.zenoh_endpoint.clone()];
    }

    /// Create this gateway's CA and its own certificate if there are none yet (what its first
    /// start would do).
    pub fn ensure_pki(&self) {
        let dir = self.data_dir.display().to_string();
        gateway_credentials(&["init", "--name", &self.name, "--data-dir", &dir]);
    }

    /// Admit vehicle `id` now (the router admits it from the gateway's next start).
    pub fn admit(&self, id: &str) -> PathBuf {
        self.ensure_pki();
        admit_vehicle(&self.data_dir, id)
    }

    /// Start the gateway and wait until its HTTP API answers.
    pub fn start(&self, extra: &[&str]) -> ChildGuard {
        self.ensure_pki();
        for id in &self.vehicles {
            admit_vehicle(&self.data_dir, id);
        }
        let mut args = vec![
            "--http".to_string(),
            format!("127.0.0.1:{}", self.http_port),
            "--zenoh-listen".into(),
            self.zenoh_endpoint.clone(),
            "--data-dir".into(),
            self.data_dir.display().to_string(),
            "--token".into(),
            self.token.clone(),
            "--name".into(),
            self.name.clone(),
        ];
        for endpoint in &self.connect {
            args.push("--zenoh-connect".into());
            args.push(endpoint.clone());
        }
        args.extend(extra.iter().map(|s| s.to_string()));
        let gateway = ChildGuard::spawn_logged(
            "gateway",
            binary("gateway"),
            &args,
            self.data_dir
                .join(format!("gateway-{}.stderr", self.http_port)),
        );
        let up = wait_for(Duration::from_secs(20), || {
            http(self.http_port, "GET", "/api/vehicles", None, None).ok()
        });
        assert!(up.is_some(), "the gateway's HTTP API did not come up");
        gateway
    }

    /// Start `vehicle-agent run --id id` connected to this gateway.
    pub fn start_vehicle(&self, id: &str, seed: u64) -> ChildGuard {
        self.start_vehicle_with(id, seed, &[])
    }

    /// Start `vehicle-agent run --id id` with `extra` arguments (e.g. `--time-scale 10`).
    pub fn start_vehicle_with(&self, id: &str, seed: u64, extra: &[&str]) -> ChildGuard {
        let credentials = vehicle_credentials(&self.data_dir, id);
        assert!(
            credentials.exists(),
            "vehicle {id} is not admitted: add it to GatewayPorts::vehicles before start()"
        );
        ChildGuard::spawn(
            id,
            binary("vehicle-agent"),
            &run_args(id, &self.zenoh_endpoint, &credentials, seed, extra),
        )
    }

    /// `GET /api/vehicles/{id}` as JSON, if it answers 200.
    pub fn vehicle(&self, id: &str) -> Option<serde_json::Value> {
        let r = http(
            self.http_port,
            "GET",
            &format!("/api/vehicles/{id}"),
            None,
            None,
        )
        .ok()?;
        (r.status == 200).then(|| r.json())
    }

    /// Wait until vehicle `id` is online.
    pub fn wait_online(&self, id: &str, limit: Duration) -> bool {
        wait_for(limit, || {
            (self.vehicle(id)?["online"] == true).then_some(())
        })
        .is_some()
    }

    /// A request with this gateway's token.
    pub fn send(&self, method: &str, path: &str, body: &str) -> Response {
        http(self.http_port, method, path, Some(&self.token), Some(body)).expect("http")
    }

    /// The audit trail.
    pub fn events(&self) -> Vec<serde_json::Value> {
        http(self.http_port, "GET", "/api/events", None, None)
            .expect("http")
            .json()
            .as_array()
            .cloned()
            .unwrap_or_default()
    }
}

/// Arguments of `vehicle-agent run` for vehicle `id` connecting to `endpoint` with the
/// credentials bundle `credentials`.
pub fn run_args(
    id: &str,
    endpoint: &str,
    credentials: &std::path::Path,
    seed: u64,
    extra: &[&str],
) -> Vec<String> {
    let mut args = vec![
        "run".to_string(),
        "--id".into(),
        id.into(),
        "--connect".into(),
        endpoint.into(),
        "--credentials".into(),
        credentials.display().to_string(),
        "--seed".into(),
        seed.to_string(),
    ];
    args.extend(extra.iter().map(|s| s.to_string()));
    args
}

/// Kristineberg's farm origin (vehicle-agent's built-in scenario), degrees.
pub const KRISTINEBERG_ORIGIN: (f64, f64) = (58.249721, 11.44624);

/// A waypoint plan as the HTTP API takes it: points `offsets_m` (north, east) from the
/// Kristineberg origin at `depth_m`, 1 m/s, sidescan on.
pub fn waypoint_plan(plan_id: &str, depth_m: f64, offsets_m: &[(f64, f64)]) -> String {
    let origin = KRISTINEBERG_ORIGIN;
    let waypoints: Vec<serde_json::Value> = offsets_m
        .iter()
        .map(|(n, e)| {
            serde_json::json!({
                "lat": origin.0 + n / 111_320.0,
                "lon": origin.1 + e / (111_320.0 * origin.0.to_radians().cos()),
                "depth_m": depth_m,
                "speed_mps": 1.0,
                "sensors": ["sidescan"],
            })
        })
        .collect();
    serde_json::json!({"plan_id": plan_id, "waypoints": waypoints}).to_string()
}

/// Horizontal distance between two vehicle views' `lat`/`lon`, m (flat earth; NaN when either
/// has no position).
pub fn distance_m(a: &serde_json::Value, b: &serde_json::Value) -> f64 {
    let (Some(lat1), Some(lon1), Some(lat2), Some(lon2)) = (
        a["lat"].as_f64(),
        a["lon"].as_f64(),
        b["lat"].as_f64(),
        b["lon"].as_f64(),
    ) else {
        return f64::NAN;
    };
    let dn = (lat2 - lat1) * 111_320.0;
    let de = (lon2 - lon1) * 111_320.0 * lat1.to_radians().cos();
    dn.hypot(de)
}
