//! IMC codec (placeholder until the IMC issue lands).
