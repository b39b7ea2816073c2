//! The checks every read of a vehicle or the store begins with, and the errors they answer with,
//! so each endpoint says "unknown vehicle", "offline", a bad query string or a store failure the
//! same way.

use axum::extract::rejection::QueryRejection;
use axum::extract::Query;
use axum::http::StatusCode;

use super::{ApiError, AppState};
use crate::store::StoreError;

/// 404 naming a vehicle the gateway has never heard from (and does not admit).
pub fn unknown_vehicle(id: &str) -> ApiError {
    ApiError::new(StatusCode::NOT_FOUND, format!("unknown vehicle {id:?}"))
}

/// 409 naming a vehicle that is known but not online now.
pub fn offline_vehicle(id: &str) -> ApiError {
    ApiError::new(StatusCode::CONFLICT, format!("vehicle {id:?} is offline"))
}

/// Ok if the gateway knows vehicle `id`, else [`unknown_vehicle`].
pub fn known(state: &AppState, id: &str) -> Result<(), ApiError> {
    if state.fleet.knows(id) {
        Ok(())
    } else {
        Err(unknown_vehicle(id))
    }
}

/// The query string as `T`, or 400 naming what is wrong with it.
pub fn query_of<T>(query: Result<Query<T>, QueryRejection>) -> Result<T, ApiError> {
    query.map(|Query(q)| q).map_err(|e| {
        ApiError::new(
            StatusCode::BAD_REQUEST,
            format!("query string: {}", e.body_text()),
        )
    })
}

/// 503 for a store that failed (logged: the operator sees the message, the log keeps it).
pub fn store_error(e: StoreError) -> ApiError {
    tracing::error!("store: {e}");
    ApiError::new(
        StatusCode::SERVICE_UNAVAILABLE,
        format!("the gateway's store failed: {e}"),
    )
}
