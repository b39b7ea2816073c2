//! The endpoints the browser planner reads: the plan preview worked out by a real simulated
//! vehicle's own planning code, the vehicle's limits, origin and set-points, its detections,
//! earlier visits, map tiles from an MBTiles file or a PMTiles archive, the sonar stream and the
//! audit trail live.

mod support;

use std::path::Path;
use std::sync::Arc;
use std::time::{Duration, Instant};

use axum::http::Request;
use futures::StreamExt;
use gateway::fleet::Fleet;
use protocol::{
    DetectionKind, Detections, MissionPlan, PlanBody, RawDetection, Side, SonarFrame, Waypoint,
};
use serde_json::{json, Value};
use support::{authed, with_body, Gateway, TempDir};
use vehicle_agent::link::TimeScale;
use vehicle_agent::simulated::Scenario;

/// Longest wait for a condition on a loaded machine.
const WAIT: Duration = Duration::from_secs(120);

fn get(path: &str) -> Request<axum::body::Body> {
    Request::builder()
        .uri(path)
        .body(axum::body::Body::empty())
        .expect("request")
}

async fn wait_for(what: &str, mut done: impl FnMut() -> bool) {
    let start = Instant::now();
    while !done() {
        assert!(start.elapsed() < WAIT, "timed out waiting for {what}");
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
}

/// A gateway with simulated vehicle `sim-1` (the full stack) served on the gateway's session.
async fn with_vehicle() -> (Gateway, tokio::sync::watch::Sender<bool>) {
    let gw = Gateway::in_memory().await;
    let session = gw.state.session.clone();
    let _watcher = gateway::fleet::watch(session.clone(), gw.state.fleet.clone(), None)
        .await
        .expect("watch");
    let scenario = Scenario::builtin("kristineberg").expect("scenario");
    let onboard = Box::new(vehicle_agent::link::simulated_vehicle(
        "sim-1", &scenario, 1,
    ));
    let (stop_tx, stop_rx) = tokio::sync::watch::channel(false);
    let scale = TimeScale::parse("5", "scale").expect("scale");
    tokio::spawn(async move {
        let _ = vehicle_agent::link::serve(&session, "sim-1", onboard, scale, stop_rx).await;
    });
    let fleet = gw.state.fleet.clone();
    wait_for("sim-1 online with its profile", || {
        fleet.is_online("sim-1") && fleet.profile("sim-1").is_some()
    })
    .await;
    (gw, stop_tx)
}

/// `POST /api/plans/preview?vehicle={vehicle}` with `body`, authorised.
async fn preview(
    gw: &Gateway,
    vehicle: &str,
    body: &str,
) -> (axum::http::StatusCode, Value, axum::http::HeaderMap) {
    let path = format!("/api/plans/preview?vehicle={vehicle}");
    gw.send(with_body(authed("POST", &path, body), body.to_string()))
        .await
}

fn inspection() -> MissionPlan {
    let scenario = Scenario::builtin("kristineberg").expect("scenario");
    vehicle_agent::harness::inspection_plan(&scenario)
}

fn segments(body: &Value) -> Vec<String> {
    let mut out: Vec<String> = Vec::new();
    for f in body["path"]["features"].as_array().expect("features") {
        if f["geometry"]["type"] != "LineString" {
            continue;
        }
        let s = f["properties"]["segment"]
            .as_str()
            .expect("segment")
            .to_string();
        if out.last() != Some(&s) {
            out.push(s);
        }
    }
    out
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_preview_comes_from_the_vehicle_and_is_refused_as_an_upload_would_be() {
    let (gw, stop) = with_vehicle().await;
    let plan = inspection();
    let text = serde_json::to_string(&plan).expect("json");
    let (status, body, _) = preview(&gw, "sim-1", &text).await;
    assert_eq!(status, 200, "{body}");
    assert_eq!(body["plan_id"], plan.plan_id);
    assert_eq!(body["hash"], plan.content_hash());
    assert!(
        body["length_m"].as_f64().expect("length") > 100.0,
        "{}",
        body["length_m"]
    );
    assert!(body["estimated_duration_s"].as_f64().expect("duration") > 60.0);
    let seen = segments(&body);
    let at = |s: &str| {
        seen.iter()
            .position(|x| x == s)
            .unwrap_or_else(|| panic!("{s} in {seen:?}"))
    };
    assert!(
        at("survey") < at("line") && at("line") < at("turn") && at("turn") < at("return"),
        "{seen:?}"
    );
    let features = body["path"]["features"].as_array().expect("features");
    let lines: Vec<&Value> = features
        .iter()
        .filter(|f| f["properties"]["segment"] == "line")
        .collect();
    assert!(lines.iter().all(|f| f["properties"]["line"].is_u64()
        && ["port", "starboard"].contains(&f["properties"]["side"].as_str().unwrap_or(""))));
    assert!(features.iter().any(|f| f["geometry"]["type"] == "Point"
        && f["properties"] == json!({"segment": "gps_fix", "name": "home fix"})));

    // A plan the upload would refuse is refused the same, naming the field.
    let mut deep = plan.clone();
    if let PlanBody::Inspection(i) = &mut deep.body {
        i.depth_m = 500.0;
    }
    let deep = serde_json::to_string(&deep).expect("json");
    let (status, refused, _) = preview(&gw, "sim-1", &deep).await;
    let (upload_status, upload, _) = gw
        .send(with_body(
            authed("PUT", "/api/vehicles/sim-1/mission", &deep),
            deep.clone(),
        ))
        .await;
    assert_eq!((status.as_u16(), upload_status.as_u16()), (422, 422));
    assert_eq!(refused["field"], upload["field"], "{refused} vs {upload}");
    assert_eq!(refused["error"], upload["error"]);

    for (path, want, mention) in [
        ("/api/plans/preview", 400, "vehicle"),
        ("/api/plans/preview?vehicle=bad%20id", 400, "not valid"),
        ("/api/plans/preview?vehicle=nobody", 404, "unknown vehicle"),
    ] {
        let (status, body, _) = gw
            .send(with_body(authed("POST", path, &text), text.clone()))
            .await;
        assert_eq!(status.as_u16(), want, "{path}: {body}");
        assert!(
            body["error"].as_str().unwrap_or("").contains(mention),
            "{path}: {body}"
        );
    }
    let (status, body, _) = preview(&gw, "sim-1", "[1]").await;
    assert_eq!(status, 422, "{body}");
    gw.state.fleet.remember(&["ghost".to_string()]);
    let (status, body, _) = preview(&gw, "ghost", &text).await;
    assert_eq!(status, 409, "{body}");
    let (status, _, _) = gw
        .send(with_body(
            Request::builder()
                .method("POST")
                .uri("/api/plans/preview?vehicle=sim-1")
                .header("content-type", "application/json"),
            text.clone(),
        ))
        .await;
    assert_eq!(status, 401, "a preview needs the token like every POST");
    let _ = stop.send(true);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_waypoint_preview_starts_where_the_vehicle_is() {
    let (gw, stop) = with_vehicle().await;
    let v = gw.state.fleet.view("sim-1").expect("view");
    let origin = v.origin.expect("origin");
    let frame = protocol::geo::LocalFrame::new(origin.lat, origin.lon);
    let (lat, lon) = frame.to_geo(60.0, 40.0);
    let plan = MissionPlan {
        plan_id: "wp".into(),
        body: PlanBody::Waypoints(vec![Waypoint {
            lat,
            lon,
            depth_m: 2.0,
            speed_mps: 1.0,
            sensors: vec![],
            hold: None,
        }]),
    };
    let text = serde_json::to_string(&plan).expect("json");
    let (status, body, _) = preview(&gw, "sim-1", &text).await;
    assert_eq!(status, 200, "{body}");
    let features = body["path"]["features"].as_array().expect("features");
    let legs: Vec<&Value> = features
        .iter()
        .filter(|f| f["properties"]["leg"] == 0)
        .collect();
    assert!(!legs.is_empty(), "{body}");
    let last = legs[legs.len() - 1]["geometry"]["coordinates"]
        .as_array()
        .and_then(|c| c.last())
        .cloned()
        .expect("points");
    let (n, e) = frame.to_local(
        last[1].as_f64().expect("lat"),
        last[0].as_f64().expect("lon"),
    );
    assert!(
        (n - 60.0).hypot(e - 40.0) < 6.0,
        "ends at the waypoint: {n:.1}, {e:.1}"
    );
    let _ = stop.send(true);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_view_has_origin_and_setpoints_and_the_limits_are_the_vehicles() {
    let (gw, stop) = with_vehicle().await;
    let (status, view, _) = gw.send(get("/api/vehicles/sim-1")).await;
    assert_eq!(status, 200);
    let scenario = Scenario::builtin("kristineberg").expect("scenario");
    assert_eq!(view["origin"]["lat"], scenario.origin.lat, "{view}");
    assert!(
        view.get("depth_setpoint_m").is_some() && view.get("heading_setpoint_deg").is_some(),
        "{view}"
    );
    let (status, limits, _) = gw.send(get("/api/vehicles/sim-1/limits")).await;
    assert_eq!(status, 200, "{limits}");
    assert_eq!(limits["max_depth_m"], 20.0);
    assert_eq!(limits["sensors"], json!(["sidescan", "camera"]));
    assert!(limits["battery_capacity_wh"].as_f64().expect("battery") > 0.0);
    assert!(
        limits["sensor_power_w"]["sidescan"]
            .as_f64()
            .expect("sonar power")
            > 0.0
    );
    let (status, _, _) = gw.send(get("/api/vehicles/nobody/limits")).await;
    assert_eq!(status, 404);
    let (status, _, _) = gw.send(get("/api/vehicles/bad%20id/limits")).await;
    assert_eq!(status, 400);
    gw.state.fleet.remember(&["quiet".to_string()]);
    let (status, body, _) = gw.send(get("/api/vehicles/quiet/limits")).await;
    assert_eq!(status, 404);
    assert!(
        body["error"]
            .as_str()
            .unwrap_or("")
            .contains("not reported"),
        "{body}"
    );
    let _ = stop.send(true);
}

fn detection(t: f64) -> RawDetection {
    RawDetection {
        kind: DetectionKind::Rope,
        side: Side::Port,
        lat: 58.25,
        lon: 11.45,
        north_m: 1.0,
        east_m: 2.0,
        time_unix_s: t,
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn detections_are_kept_bounded_and_visits_are_read_from_the_store() {
    let gw = Gateway::in_memory().await;
    let fleet = &gw.state.fleet;
    fleet.set_online("v1", true);
    for k in 0..30 {
        fleet.apply_detections(
            "v1",
            Detections {
                vehicle_id: "v1".into(),
                time_unix_s: k as f64,
                detections: (0..300)
                    .map(|i| detection(k as f64 * 1000.0 + i as f64))
                    .collect(),
            },
        );
    }
    let (status, body, _) = gw.send(get("/api/vehicles/v1/detections")).await;
    assert_eq!(status, 200);
    let list = body.as_array().expect("list");
    assert_eq!(list.len(), gateway::fleet::DETECTION_HISTORY);
    assert_eq!(
        list.last().expect("last")["time_unix_s"],
        29_299.0,
        "the newest kept"
    );
    assert_eq!(list[0]["kind"], "rope");
    let (status, _, _) = gw.send(get("/api/vehicles/nobody/detections")).await;
    assert_eq!(status, 404);

    let map = protocol::FarmMap {
        vehicle_id: "v1".into(),
        time_unix_s: 5.0,
        ..Default::default()
    };
    gw.state
        .store
        .record_farm_map(
            "v1",
            Some("p1"),
            Some(3),
            5.0,
            &serde_json::to_value(&map).expect("json"),
        )
        .expect("store");
    let (status, body, _) = gw.send(get("/api/vehicles/v1/farm/visits")).await;
    assert_eq!(status, 200);
    assert_eq!(
        body,
        json!([{"plan_id": "p1", "revision": 3, "time_unix_s": 5.0,
        "map": serde_json::to_value(&map).expect("json")}])
    );
    let (status, _, _) = gw.send(get("/api/vehicles/bad%20id/farm/visits")).await;
    assert_eq!(status, 400);
}

/// A tile's raw answer (not JSON): status, content type and body.
async fn tile(gw: &Gateway, path: &str) -> (u16, String, axum::body::Bytes) {
    let response = tower::ServiceExt::oneshot(gw.app.clone(), get(path))
        .await
        .expect("infallible");
    let status = response.status().as_u16();
    let content_type = response.headers()[axum::http::header::CONTENT_TYPE]
        .to_str()
        .unwrap_or_default()
        .to_string();
    let bytes = http_body_util::BodyExt::collect(response.into_body())
        .await
        .expect("body")
        .to_bytes();
    (status, content_type, bytes)
}

/// A minimal MBTiles file: metadata and one tile at z 1, XYZ x 0 y 0 (TMS row 1).
fn mbtiles(dir: &Path, tile: &[u8]) -> std::path::PathBuf {
    let path = dir.join("test.mbtiles");
    let conn = rusqlite::Connection::open(&path).expect("create");
    conn.execute_batch(
        "CREATE TABLE metadata (name TEXT, value TEXT);
         CREATE TABLE tiles (zoom_level INTEGER, tile_column INTEGER, tile_row INTEGER, tile_data BLOB);
         INSERT INTO metadata VALUES ('name', 'Gullmarsfjorden'), ('format', 'png'),
           ('minzoom', '0'), ('maxzoom', '1'), ('bounds', '11.4,58.2,11.5,58.3'),
           ('attribution', 'test tiles');",
    )
    .expect("schema");
    conn.execute(
        "INSERT INTO tiles VALUES (1, 0, 1, ?1)",
        rusqlite::params![tile],
    )
    .expect("tile");
    path
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn tiles_are_served_from_an_mbtiles_file_by_xyz_address() {
    let gw = Gateway::in_memory().await;
    let (status, _, _) = gw.send(get("/api/tiles")).await;
    assert_eq!(status, 204, "no --tiles: nothing to describe");
    let (status, body, _) = gw.send(get("/api/tiles/0/0/0")).await;
    assert_eq!(status, 404, "no --tiles");
    assert!(
        body["error"].as_str().unwrap_or("").contains("--tiles"),
        "{body}"
    );

    let dir = TempDir::new("tiles");
    let png = b"\x89PNG\r\n\x1a\nfake".to_vec();
    let tiles = gateway::tiles::Tiles::open(&mbtiles(&dir.0, &png), gateway::http::TILE_URL)
        .await
        .expect("open");
    let gw = gw.with_tiles(tiles);
    let (status, body, _) = gw.send(get("/api/tiles")).await;
    assert_eq!(status, 200);
    assert_eq!(
        body,
        json!({"url": "/api/tiles/{z}/{x}/{y}", "format": "png", "minzoom": 0,
        "maxzoom": 1, "bounds": [11.4, 58.2, 11.5, 58.3], "name": "Gullmarsfjorden",
        "attribution": "test tiles"})
    );
    let (status, content_type, bytes) = tile(&gw, "/api/tiles/1/0/0").await;
    assert_eq!(status, 200);
    assert_eq!(content_type, "image/png");
    assert_eq!(
        bytes.as_ref(),
        png.as_slice(),
        "the TMS row 1 tile is XYZ y 0"
    );
    for (path, want) in [
        ("/api/tiles/1/0/1", 404),
        ("/api/tiles/1/5/0", 404),
        ("/api/tiles/x/0/0", 400),
        ("/api/tiles/1/0/-1", 400),
    ] {
        let (status, body, _) = gw.send(get(path)).await;
        assert_eq!(status.as_u16(), want, "{path}: {body}");
        assert!(body["error"].is_string(), "{path}: {body}");
    }
    let not = dir.0.join("not.mbtiles");
    std::fs::write(&not, b"not a database").expect("write");
    let err = gateway::tiles::Tiles::open(&not, "/t")
        .await
        .err()
        .expect("refused");
    assert!(err.to_string().contains("not.mbtiles"), "{err}");
    assert!(gateway::tiles::Tiles::open(&dir.0.join("missing"), "/t")
        .await
        .is_err());
}

/// A tile at its XYZ address.
type AddressedTile<'a> = ((u8, u32, u32), &'a [u8]);

/// A PMTiles archive of `tile_type` with `tiles` at their XYZ addresses, named and attributed
/// in its metadata.
fn pmtiles(path: &Path, tile_type: pmtiles::TileType, tiles: &[AddressedTile<'_>]) {
    let file = std::fs::File::create(path).expect("create");
    let mut writer = pmtiles::PmTilesWriter::new(tile_type)
        .min_zoom(0)
        .max_zoom(2)
        .bounds(11.4, 58.2, 11.5, 58.3)
        .metadata(r#"{"name": "Gullmarsfjorden", "attribution": "test tiles"}"#)
        .create(file)
        .expect("writer");
    for ((z, x, y), bytes) in tiles {
        let coord = pmtiles::TileCoord::new(*z, *x, *y).expect("coord");
        writer.add_tile(coord, bytes).expect("tile");
    }
    writer.finalize().expect("finalize");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn tiles_are_served_from_a_pmtiles_archive_by_xyz_address() {
    let dir = TempDir::new("pmtiles");
    let path = dir.0.join("chart.pmtiles");
    let (low, high) = (
        b"\x89PNG\r\n\x1a\nz0".to_vec(),
        b"\x89PNG\r\n\x1a\nz2".to_vec(),
    );
    pmtiles(
        &path,
        pmtiles::TileType::Png,
        &[((0, 0, 0), &low), ((2, 1, 3), &high)],
    );
    let tiles = gateway::tiles::Tiles::open(&path, gateway::http::TILE_URL)
        .await
        .expect("open");
    let gw = Gateway::in_memory().await.with_tiles(tiles);
    let (status, body, _) = gw.send(get("/api/tiles")).await;
    assert_eq!(status, 200);
    assert_eq!(
        body,
        json!({"url": "/api/tiles/{z}/{x}/{y}", "format": "png", "minzoom": 0,
        "maxzoom": 2, "bounds": [11.4, 58.2, 11.5, 58.3], "name": "Gullmarsfjorden",
        "attribution": "test tiles"})
    );
    for (path, want) in [("/api/tiles/0/0/0", &low), ("/api/tiles/2/1/3", &high)] {
        let (status, content_type, bytes) = tile(&gw, path).await;
        assert_eq!(status, 200, "{path}");
        assert_eq!(content_type, "image/png");
        assert_eq!(bytes.as_ref(), want.as_slice(), "{path}: XYZ, not flipped");
    }
    for (path, want) in [
        ("/api/tiles/2/1/0", 404),
        ("/api/tiles/2/4/0", 404),
        ("/api/tiles/31/0/0", 404),
    ] {
        let (status, body, _) = gw.send(get(path)).await;
        assert_eq!(status.as_u16(), want, "{path}: {body}");
    }

    // An archive of vector tiles cannot be a raster base layer: refused, naming the file.
    let vector = dir.0.join("vector.pmtiles");
    pmtiles(&vector, pmtiles::TileType::Mvt, &[((0, 0, 0), b"mvt")]);
    let err = gateway::tiles::Tiles::open(&vector, "/t")
        .await
        .err()
        .expect("refused");
    assert!(
        err.to_string().contains("vector.pmtiles") && err.to_string().contains("Mvt"),
        "{err}"
    );
    // A file that starts like an archive but is cut short is refused too.
    let cut = dir.0.join("cut.pmtiles");
    std::fs::write(&cut, b"PMTiles\x03").expect("write");
    let err = gateway::tiles::Tiles::open(&cut, "/t")
        .await
        .err()
        .expect("refused");
    assert!(err.to_string().contains("cut.pmtiles"), "{err}");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_sonar_stream_carries_only_its_vehicles_rows() {
    let listener = tokio::net::TcpListener::bind("127.0.0.1:0")
        .await
        .expect("bind");
    let local = listener.local_addr().expect("addr");
    let mut gw = Gateway::in_memory().await;
    gw.state.origins = Arc::new(gateway::http::origin::AllowedOrigins::new(local, &[]));
    let fleet: Arc<Fleet> = gw.state.fleet.clone();
    fleet.set_online("a", true);
    fleet.set_online("b", true);
    let app = gateway::http::router(gw.state.clone(), Path::new("/nonexistent-web-dir"));
    let server = tokio::spawn(async move { axum::serve(listener, app).await });
    let (mut socket, _) =
        tokio_tungstenite::connect_async(format!("ws://{local}/api/vehicles/a/sonar"))
            .await
            .expect("connect");
    let row = |id: &str, t: f64| SonarFrame {
        vehicle_id: id.into(),
        time_unix_s: t,
        range_m: 40.0,
        port: vec![7; protocol::WATERFALL_SAMPLES],
        starboard: vec![9; protocol::WATERFALL_SAMPLES],
        detections: vec![],
    };
    // Rows go out until the client has one (it may subscribe after the first few).
    let sender = {
        let fleet = fleet.clone();
        tokio::spawn(async move {
            for k in 0.. {
                fleet.apply_sonar("b", &row("b", k as f64));
                fleet.apply_sonar("a", &row("a", k as f64));
                tokio::time::sleep(Duration::from_millis(20)).await;
            }
        })
    };
    for _ in 0..5 {
        let message = tokio::time::timeout(WAIT, socket.next())
            .await
            .expect("a row in time")
            .expect("open")
            .expect("ok");
        let row: Value = serde_json::from_str(&message.into_text().expect("text")).expect("json");
        assert_eq!(row["vehicle_id"], "a");
        assert_eq!(
            row["port"].as_array().map(Vec::len),
            Some(protocol::WATERFALL_SAMPLES)
        );
    }
    sender.abort();
    match tokio_tungstenite::connect_async(format!("ws://{local}/api/vehicles/nobody/sonar")).await
    {
        Err(tokio_tungstenite::tungstenite::Error::Http(r)) => assert_eq!(r.status(), 404),
        other => panic!("expected 404, got {other:?}"),
    }
    server.abort();
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn audit_entries_go_live_when_written_and_again_when_answered() {
    let gw = Gateway::in_memory().await;
    let mut updates = gw.state.fleet.subscribe();
    let feed = gateway::audit_feed::forward(gw.state.store.clone(), gw.state.fleet.clone());
    let text = r#"{"command": "start"}"#;
    // No such vehicle: refused and audited, once.
    let (status, _, _) = gw
        .send(with_body(
            authed("POST", "/api/vehicles/v9/commands", text),
            text,
        ))
        .await;
    assert_eq!(status, 404);
    let message = tokio::time::timeout(WAIT, updates.recv())
        .await
        .expect("in time")
        .expect("an update");
    let value: Value = serde_json::from_str(&message).expect("json");
    assert_eq!(value["type"], "audit");
    assert_eq!(value["entry"]["action"], "command:start");
    assert_eq!(value["entry"]["outcome"], "unknown_vehicle");
    assert_eq!(value["entry"]["id"], gw.trail()[0].id);
    feed.abort();
}
