//! The API's one route table: axum serves exactly these handlers and the OpenAPI document is
//! generated from the same list, so the two cannot drift apart.

use axum::Router;
use utoipa::openapi::OpenApi;
use utoipa_axum::router::OpenApiRouter;
use utoipa_axum::routes;

use super::{
    api, commands, fleet_inspections, openapi, preview, sonar, tiles, vehicle_feeds, visit_reports,
    ws, AppState,
};

/// The API's routes (relative to `/api`) and their OpenAPI paths (relative too).
pub fn api() -> (Router<AppState>, OpenApi) {
    OpenApiRouter::new()
        .routes(routes!(api::list_vehicles))
        .routes(routes!(api::get_vehicle))
        .routes(routes!(api::get_farm))
        .routes(routes!(api::get_vehicle_events))
        .routes(routes!(commands::post_command))
        .routes(routes!(commands::put_mission))
        .routes(routes!(api::get_missions))
        .routes(routes!(api::get_stored_track))
        .routes(routes!(api::get_tracks))
        .routes(routes!(api::get_events))
        .routes(routes!(preview::post_preview))
        .routes(routes!(
            fleet_inspections::list_fleet_inspections,
            fleet_inspections::create_fleet_inspection
        ))
        .routes(routes!(fleet_inspections::preview_fleet_inspection))
        .routes(routes!(fleet_inspections::get_fleet_inspection))
        .routes(routes!(fleet_inspections::get_fleet_map))
        .routes(routes!(fleet_inspections::post_fleet_command))
        .routes(routes!(visit_reports::get_report))
        .routes(routes!(visit_reports::get_report_geojson))
        .routes(routes!(visit_reports::list_reports))
        .routes(routes!(vehicle_feeds::get_detections))
        .routes(routes!(vehicle_feeds::get_visits))
        .routes(routes!(vehicle_feeds::get_limits))
        .routes(routes!(sonar::upgrade))
        .routes(routes!(tiles::get_tiles))
        .routes(routes!(tiles::get_tile))
        .routes(routes!(openapi::get_openapi))
        .routes(routes!(ws::upgrade))
        .split_for_parts()
}
