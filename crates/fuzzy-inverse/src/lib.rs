//! Exact and adaptive inversion of the static nonlinearity (seed 4.6–4.6.1.3).
//!
//! Turns the GPC's virtual input `v` into the plant input `u = f⁻¹(v)` so that
//! the loop sees approximately linear dynamics.
