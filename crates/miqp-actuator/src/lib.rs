//! The optimisation layer under the GPC and the actuator models.
//!
//! Owns a dense convex QP solver for real-time use, MIQP by branch-and-bound
//! over it, a Clarabel backend as reference and fallback, and the actuator
//! models (saturation, rate limit, backlash) with their constraints over a
//! horizon.
