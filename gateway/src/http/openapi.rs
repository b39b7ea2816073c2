//! The OpenAPI 3.1 document at `/api/openapi.json`, generated from the handlers' `utoipa::path`
//! annotations and the message types' schemas (`protocol`'s `openapi` feature).

use std::sync::OnceLock;

use axum::http::header;
use axum::response::{IntoResponse, Response};
use utoipa::openapi::security::{Http, HttpAuthScheme, SecurityScheme};
use utoipa::openapi::OpenApi as Document;
use utoipa::{Modify, OpenApi};

/// Prefix of every API path.
pub const API_PREFIX: &str = "/api";

#[derive(OpenApi)]
#[openapi(
    info(
        title = "Kelpie shore gateway API",
        version = "1",
        description = "Fleet state, missions, operator commands and the audit trail of a Kelpie \
            shore station. Every request that changes anything needs `Authorization: Bearer \
            <token>`. Errors are `{\"error\": \"...\"}` (with `field` when one field is at fault). \
            Commands and plans take an optional `Idempotency-Key` header: a repeated request with \
            the same key is answered with the first answer (header `Idempotent-Replayed: true`) \
            and is not sent to the vehicle again."
    ),
    components(schemas(crate::fleet::FleetUpdate)),
    tags(
        (name = "fleet", description = "What the vehicles report"),
        (name = "commands", description = "Commanding a vehicle (bearer token, audited)"),
        (name = "audit", description = "The audit trail"),
        (name = "map", description = "Map tiles for a browser with no internet (--tiles)"),
        (name = "meta", description = "This document"),
    ),
    modifiers(&BearerScheme)
)]
struct ApiDoc;

/// Adds the bearer token scheme the commanding operations name.
struct BearerScheme;

impl Modify for BearerScheme {
    fn modify(&self, doc: &mut Document) {
        let components = doc.components.get_or_insert_with(Default::default);
        components.add_security_scheme(
            "bearer",
            SecurityScheme::Http(Http::new(HttpAuthScheme::Bearer)),
        );
    }
}

/// The whole document: the info above and every route of the route table under `/api`.
pub fn document() -> Document {
    let (_, paths) = super::routes::api();
    ApiDoc::openapi().nest(API_PREFIX, paths)
}

/// The document as JSON text, built once.
pub fn document_json() -> &'static str {
    static JSON: OnceLock<String> = OnceLock::new();
    JSON.get_or_init(|| {
        document()
            .to_json()
            .unwrap_or_else(|e| format!("{{\"error\": \"{e}\"}}"))
    })
}

/// This API's OpenAPI document.
#[utoipa::path(get, path = "/openapi.json", tag = "meta",
    responses((status = 200, description = "The OpenAPI 3.1 document of this API", content_type = "application/json")))]
pub async fn get_openapi() -> Response {
    (
        [(header::CONTENT_TYPE, "application/json")],
        document_json(),
    )
        .into_response()
}
