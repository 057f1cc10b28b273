//! Generalized Predictive Control from Toeplitz/Hankel matrices (seed 4.7).
//!
//! Owns the Toeplitz and Hankel builders (4.35–4.41), the CARIMA prediction
//! matrices `H`, `P`, `Q` (4.42–4.49), the Diophantine recursion (4.20–4.33) as
//! a cross-check, the unconstrained law and constrained GPC (4.59–4.66).
