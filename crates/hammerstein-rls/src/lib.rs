//! Online identification of the fuzzy Hammerstein model (seed chapter 3).
//!
//! Owns recursive least squares with forgetting and covariance safeguards, the
//! generalised fuzzy Hammerstein regressor (3.19), the projection onto the
//! linear constraints (3.24–3.29), extraction of `a`, `b`, `d` at unity static
//! gain (3.15, 3.27), prediction, dead-time estimation and batch least squares.
