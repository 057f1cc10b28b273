//! The backlash MIQP of [`crate::BacklashMld`] solved exactly over its mode
//! sequences (DESIGN.md "Backlash compensation as a mixed-integer QP"; seed
//! section 1.4, Zabiri & Samyudia's MIQP-based MPC under backlash).
//!
//! Each move `i = 0 … hc−1` of the actuator is in one of three modes (the
//! binaries `δᵢ↑, δᵢ↓` with `δᵢ↑ + δᵢ↓ <= 1`):
//!
//! ```text
//! up:    u_a(i) = u_c(i) − w/2,  u_a(i) >= u_a(i−1)
//! down:  u_a(i) = u_c(i) + w/2,  u_a(i) <= u_a(i−1)
//! stay:  u_a(i) = u_a(i−1),      |u_c(i) − u_a(i−1)| <= w/2
//! ```
//!
//! For a fixed mode sequence every output is affine in the commands,
//! `u_a(i) = u_c(s(i)) + o(i)` with `s(i)` the last move up to `i` that was
//! not "stay" and `o(i) = ∓w/2`, or `u_a(i) = u_a(−1)` when there is none. So
//! with `z = u_c(0..hc)`, `x = [u_c, u_a, δ↑, δ↓] = T z + t` (each row of `T`
//! a unit row or zero) and the MIQP's cost `½xᵀHx + fᵀx` becomes a QP in the
//! `hc` commands alone (one leaf per sequence, `3^hc` leaves):
//!
//! ```text
//! min ½ zᵀ (TᵀHT) z + (Tᵀ(f + Ht))ᵀ z + ½tᵀHt + fᵀt
//! s.t.  u_min <= z_i <= u_max,   |z_i − z_{i−1}| <= du_max   (z_{−1} = u_c(−1))
//!       the mode rows above, u_a(i) ∈ [u_min, u_max], optionally |Δu_a(i)| <= du_a_max
//! ```
//!
//! Every constraint is a bound on one command or on a difference of two
//! (`z_i − z_j ∈ [l, u]`). Where the output is still `u_a(−1)` the leaf also
//! keeps the MLD's big-M rows `|u_a(i) − u_a(−1)| <= R`,
//! `|u_c(i) − u_a(−1)| <= R` (`R = u_max − u_min`), which bind only for an
//! output state outside the limits; elsewhere they follow from the bounds. At
//! binary points the rows of [`crate::BacklashMld::rows_to`] are exactly
//! these, so the minimum over the leaves is the MIQP's optimum.
//!
//! # Leaves
//!
//! With `hc <= 2` a leaf is solved in closed form: the unconstrained
//! minimiser if it is feasible, else the best of the minimisers along those
//! edges of the feasible polygon (at most six) whose constraint the
//! unconstrained minimiser violates — an optimum has one of them active:
//! were all its active constraints met at the unconstrained minimiser, the
//! cost would decrease along the segment towards it. Without a minimiser
//! (semidefinite) all six edges are searched. This holds for a semidefinite leaf too (a `ρ = 0` cost with a
//! "stay" move, whose command the cost no longer sees): a minimiser over the
//! polygon then lies on its boundary, and the first edge in the fixed order
//! (`z₀ = lo, z₀ = hi, z₁ = lo, z₁ = hi, z₁ − z₀ = l, z₁ − z₀ = u`) that
//! attains the minimum gives it, a deterministic choice. With a cost of
//! [`crate::BacklashMld::cost_to`] (`ρ > 0`) every leaf is strictly convex and
//! its minimiser unique. With `3 <= hc <= MAX_MODE_MOVES` a leaf whose
//! unconstrained minimiser (by Cholesky) is infeasible gets a second bound
//! from the box its rows imply (`box_bound`: the tightest bounds of each
//! command by shortest paths, Floyd–Warshall built one command at a time
//! along the depth-first path (`Paths`), a point of the box, and the convexity bound
//! `J(z) >= J(z̄) + ∇J(z̄)ᵀ(z − z̄)` minimised over the box; `z̄` itself when
//! it minimises `J` over the box and meets the leaf's rows), and is solved
//! only when neither bound reaches the best value found: by the primal
//! active-set method of `difference_qp.rs`, which works on the rows as
//! bounds on differences (a working set is a forest on the commands and
//! the origin), from the best leaf's minimiser when it meets the leaf's
//! rows, else from a corner of the box; the crate's [`QpSolver`] (which
//! needs the leaf positive definite) decides where that method stops at its
//! iteration limit.
//!
//! # Search
//!
//! The incumbent sequence (the previous sample's, shifted) is solved first.
//! Then the sequences are walked depth first over their prefixes: every
//! constraint of move `i` involves only commands up to `i`, so a prefix
//! whose bounds and difference rows have no common point (a negative cycle
//! of the difference system, by Bellman–Ford) drops all `3^(hc−i−1)` leaves
//! below it. Each leaf reached gets its reduced QP (`TᵀHT` depends only on
//! which moves are not "stay", so it is formed once per such pattern) and
//! its unconstrained minimiser: a solution when feasible, else a lower
//! bound. The leaves left are solved best bound first until the bound
//! reaches the best value found less the tie tolerance `τ = 1e-12 (|f|·R +
//! |H|·R²)` (`R = u_max − u_min`). The result is proven optimal to `τ`:
//! every leaf is solved, empty, or bounded below by the result less `τ`;
//! among leaves within `τ` of each other the first found (the incumbent's
//! first) is kept. `τ` lies far below the leaf QP's own accuracy; without
//! it the ties of the plan (the many sequences that hold the output, or
//! pin it at a limit, with the same commands: a "down" move that does not
//! move the output is a "stay") are each bounded a few ulps below the best
//! by their own rounding, and every one of them is solved.
//!
//! On the chapter 5 plan of 6 moves (`system_a_backlash_rate`, `w = 0.04`,
//! `du_max = 0.01`, 7900 plans) about 75 of the 729 leaves are feasible
//! per sample (202 depth-first steps), and the bounds leave 0.75 of them
//! for the QP on average, 9 at the 99th percentile, 52 at most (0.55, 2
//! and 51 with 8 projected Newton steps on a pending leaf's box bound
//! first, which cost as much as the difference QP and prune few of the
//! ties that make the worst plans; 2.1, 27 and 60 without `τ`; 60 on
//! average with the unconstrained bound alone). No leaf there needs the
//! dense QP.

use std::fmt;
use std::time::Instant;

mod difference_qp;

use crate::{QpBackend, QpError, QpProblem, QpSettings, QpSolver, QpStatus, WarmStart};

/// Most moves [`BacklashModes`] accepts (`3⁸ = 6561` leaves, most of them
/// dropped with their infeasible prefixes); longer horizons belong to the
/// generic [`crate::MiqpSolver`].
pub const MAX_MODE_MOVES: usize = 8;

const K: usize = MAX_MODE_MOVES;
const N: usize = 4 * K;
/// `x` index with no command behind it (`T`'s zero rows).
const NONE: usize = usize::MAX;

/// The mode of one move: the output follows the command up, down, or stays.
///
/// ```
/// use miqp_actuator::Mode;
/// assert_eq!(Mode::Up.binaries(), (1.0, 0.0));
/// assert_eq!(Mode::from_binaries(0.0, 1.0), Some(Mode::Down));
/// assert_eq!(Mode::from_binaries(1.0, 1.0), None);
/// ```
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Mode {
    /// `δ↑ = δ↓ = 0`: `u_a(i) = u_a(i−1)`, the command inside the band.
    Stay,
    /// `δ↑ = 1`: `u_a(i) = u_c(i) − w/2 >= u_a(i−1)`.
    Up,
    /// `δ↓ = 1`: `u_a(i) = u_c(i) + w/2 <= u_a(i−1)`.
    Down,
}

impl Mode {
    /// The three modes, in the order of the leaf enumeration.
    pub const ALL: [Mode; 3] = [Mode::Stay, Mode::Up, Mode::Down];

    /// `(δ↑, δ↓)`.
    pub fn binaries(self) -> (f64, f64) {
        match self {
            Mode::Stay => (0.0, 0.0),
            Mode::Up => (1.0, 0.0),
            Mode::Down => (0.0, 1.0),
        }
    }

    /// The mode of binaries rounded at `1/2`; `None` for `δ↑ = δ↓ = 1` or a
    /// NaN.
    pub fn from_binaries(up: f64, down: f64) -> Option<Mode> {
        if up.is_nan() || down.is_nan() {
            return None;
        }
        match (up > 0.5, down > 0.5) {
            (false, false) => Some(Mode::Stay),
            (true, false) => Some(Mode::Up),
            (false, true) => Some(Mode::Down),
            (true, true) => None,
        }
    }
}

/// Invalid use of [`BacklashModes`], detected before any work.
///
/// ```
/// use miqp_actuator::{BacklashModes, ModesError};
/// assert_eq!(
///     BacklashModes::new(9, 0.0, 1.0, 0.04, 0.05).unwrap_err(),
///     ModesError::Horizon { hc: 9 }
/// );
/// ```
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum ModesError {
    /// `hc` must be in `1 ..= MAX_MODE_MOVES`.
    Horizon {
        /// The horizon given.
        hc: usize,
    },
    /// `u_min < u_max` must hold, both finite.
    Limits,
    /// `w` must be finite, `>= 0` and below `u_max − u_min`; `du_max` and
    /// `du_a_max` positive (may be `INFINITY`).
    Parameter {
        /// Which parameter.
        what: &'static str,
    },
    /// A slice has the wrong length.
    Dimension {
        /// Which argument.
        what: &'static str,
        /// Required length.
        expected: usize,
        /// Given length.
        got: usize,
    },
    /// A NaN or infinity in `h`, `f` or the actuator state.
    NonFinite {
        /// Which argument.
        what: &'static str,
    },
    /// `H_ij` and `H_ji` differ by more than `1e-10 · max|H|`.
    NotSymmetric {
        /// Row of the offending entry.
        row: usize,
        /// Column of the offending entry.
        col: usize,
    },
    /// The workspace could not be allocated.
    OutOfMemory,
}

impl From<dense_kernels::AllocError> for ModesError {
    fn from(_: dense_kernels::AllocError) -> Self {
        ModesError::OutOfMemory
    }
}

impl fmt::Display for ModesError {
    fn fmt(&self, fm: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ModesError::Horizon { hc } => {
                write!(fm, "hc = {hc} outside 1..={MAX_MODE_MOVES}")
            }
            ModesError::Limits => write!(fm, "need finite u_min < u_max"),
            ModesError::Parameter { what } => write!(fm, "invalid parameter `{what}`"),
            ModesError::Dimension {
                what,
                expected,
                got,
            } => write!(fm, "`{what}` has length {got}, expected {expected}"),
            ModesError::NonFinite { what } => write!(fm, "`{what}` is not finite"),
            ModesError::NotSymmetric { row, col } => {
                write!(fm, "H is not symmetric at ({row}, {col})")
            }
            ModesError::OutOfMemory => write!(fm, "the workspace could not be allocated"),
        }
    }
}

impl std::error::Error for ModesError {}

/// The numerical outcome of [`BacklashModes::solve`].
///
/// ```
/// use miqp_actuator::ModeStatus;
/// assert!(ModeStatus::Optimal.is_optimal() && !ModeStatus::Infeasible.is_optimal());
/// ```
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum ModeStatus {
    /// The minimum over all mode sequences, proven to the tie tolerance of
    /// the module doc (every leaf solved, empty or bounded below by the
    /// result less it).
    Optimal,
    /// No mode sequence is feasible (proven).
    Infeasible,
    /// A leaf's reduced Hessian `TᵀHT` is not positive semidefinite (with
    /// `hc >= 3`: not positive definite).
    NotConvex,
    /// A leaf's data or the objective of `x` overflowed, or a leaf's QP
    /// (`hc >= 3`) hit the iteration limit.
    Numerical,
    /// The deadline of [`BacklashModes::set_deadline`] stopped the search
    /// after the incumbent sequence: the best sequence solved so far, if any
    /// ([`BacklashModes::x`] gives it), is the solution (feasible, not
    /// proven optimal).
    TimeLimit,
}

impl ModeStatus {
    /// `true` for [`ModeStatus::Optimal`].
    pub fn is_optimal(self) -> bool {
        self == ModeStatus::Optimal
    }
}

/// One sample's backlash MIQP: the cost over `x = [u_c, u_a, δ↑, δ↓]`
/// (`4hc` variables, as [`crate::BacklashMld::cost_to`] writes it), the
/// last command `u_c(−1)` and output `u_a(−1)`, and an optional limit on
/// the output's moves `|u_a(i) − u_a(i−1)| <= du_a_max` (a v-domain rate
/// limit through the local slope).
///
/// ```
/// use miqp_actuator::ModeProblem;
/// let (h, f) = ([0.0; 16], [0.0; 4]);
/// let p = ModeProblem::new(&h, &f, 0.52, 0.5).with_output_rate(0.1);
/// assert_eq!(p.du_a_max, 0.1);
/// ```
#[derive(Clone, Copy, Debug)]
pub struct ModeProblem<'a> {
    /// `H`, `4hc × 4hc`, column-major, symmetric.
    pub h: &'a [f64],
    /// `f`, `4hc`.
    pub f: &'a [f64],
    /// Last command `u_c(−1)`.
    pub u_c_prev: f64,
    /// Last actuator output `u_a(−1)`.
    pub u_a_prev: f64,
    /// Limit on `|u_a(i) − u_a(i−1)|`; `INFINITY` (the default of
    /// [`ModeProblem::new`]) for none.
    pub du_a_max: f64,
}

impl<'a> ModeProblem<'a> {
    /// The problem without an output rate limit.
    pub fn new(h: &'a [f64], f: &'a [f64], u_c_prev: f64, u_a_prev: f64) -> Self {
        Self {
            h,
            f,
            u_c_prev,
            u_a_prev,
            du_a_max: f64::INFINITY,
        }
    }

    /// Adds `|u_a(i) − u_a(i−1)| <= du_a_max`.
    pub fn with_output_rate(mut self, du_a_max: f64) -> Self {
        self.du_a_max = du_a_max;
        self
    }
}

/// One leaf: the commands' bounds, the bounds on their differences, where
/// each output comes from, and the reduced QP.
#[derive(Clone, Copy, Debug)]
struct Leaf {
    /// The sequence (base 3, move 0 least significant, [`Mode::ALL`] digits).
    code: usize,
    lo: [f64; K],
    hi: [f64; K],
    /// `dl[i][j] <= z_i − z_j <= du[i][j]` for `j < i`.
    dl: [[f64; K]; K],
    du: [[f64; K]; K],
    /// `u_a(i) = z[src[i]] + off[i]`, or `off[i]` when `src[i] == NONE`.
    src: [usize; K],
    off: [f64; K],
    g_h: [[f64; K]; K],
    g_f: [f64; K],
    c0: f64,
}

impl Leaf {
    const EMPTY: Leaf = Leaf {
        code: 0,
        lo: [0.0; K],
        hi: [0.0; K],
        dl: [[f64::NEG_INFINITY; K]; K],
        du: [[f64::INFINITY; K]; K],
        src: [NONE; K],
        off: [0.0; K],
        g_h: [[0.0; K]; K],
        g_f: [0.0; K],
        c0: 0.0,
    };

    // (plain comparisons: no operand is NaN, the data being finite)
    fn bound(&mut self, i: usize, l: f64, u: f64) {
        if l > self.lo[i] {
            self.lo[i] = l;
        }
        if u < self.hi[i] {
            self.hi[i] = u;
        }
    }

    fn pair(&mut self, i: usize, j: usize, l: f64, u: f64) {
        if l > self.dl[i][j] {
            self.dl[i][j] = l;
        }
        if u < self.du[i][j] {
            self.du[i][j] = u;
        }
    }

    /// `l <= z_i − u_a(i−1) <= u`, `u_a(i−1)` from `(src, off)`.
    fn relative(&mut self, i: usize, (src, off): (usize, f64), l: f64, u: f64) {
        if src == NONE {
            self.bound(i, off + l, off + u);
        } else {
            self.pair(i, src, off + l, off + u);
        }
    }

    /// `½zᵀGz + gᵀz + c0`.
    fn value<const HC: usize>(&self, z: &[f64; K]) -> f64 {
        let mut v = self.c0;
        for p in 0..HC {
            let gz: f64 = (0..HC).map(|q| self.g_h[p][q] * z[q]).sum();
            v += z[p] * (0.5 * gz + self.g_f[p]);
        }
        v
    }

    /// Whether the bounds and difference rows of commands `0..d` have a
    /// common point: a system of difference constraints has one iff its
    /// graph (an edge `j → i` of weight `u` for `z_i − z_j <= u`, the bounds
    /// against an origin) has no negative cycle. Bellman–Ford from `dist`
    /// (the prefix's distances, valid upper bounds here too; the origin at
    /// index `K`); when it has not settled after `d + 1` passes, a negative
    /// cycle makes some edge still violated by at least its weight over its
    /// length, so only a violation beyond `tol` counts: a nearly empty
    /// prefix is kept (its QP decides), no feasible one dropped. When the
    /// prefix of `0..d−1` had settled (`prefix_settled`: every edge met by
    /// `dist`), only command `d−1`'s edges can be violated: its in-edges
    /// relaxed once, and when its out-edges hold then, every edge does
    /// without a pass. Returns (feasible, settled).
    fn feasible_rows(
        &self,
        d: usize,
        dist: &mut [f64; K + 1],
        prefix_settled: bool,
        tol: f64,
    ) -> (bool, bool) {
        let o = K;
        if prefix_settled {
            let i = d - 1;
            let lower = |dist: &mut [f64; K + 1], a: usize, w: f64| {
                if dist[i] - (dist[a] + w) > 0.0 {
                    dist[i] = dist[a] + w;
                }
            };
            lower(dist, o, self.hi[i]);
            for j in 0..i {
                if self.du[i][j] < f64::INFINITY {
                    lower(dist, j, self.du[i][j]);
                }
            }
            let mut met = dist[o] - (dist[i] - self.lo[i]) <= 0.0;
            for j in 0..i {
                if self.dl[i][j] > f64::NEG_INFINITY {
                    met &= dist[j] - (dist[i] - self.dl[i][j]) <= 0.0;
                }
            }
            if met {
                return (true, true);
            }
        }
        // one pass over every edge, relaxing them or not; the largest
        // violation seen
        let pass = |dist: &mut [f64; K + 1], relax: bool| {
            let mut worst = 0.0f64;
            let mut edge = |dist: &mut [f64; K + 1], a: usize, b: usize, w: f64| {
                let v = dist[b] - (dist[a] + w);
                if v > 0.0 {
                    worst = worst.max(v);
                    if relax {
                        dist[b] = dist[a] + w;
                    }
                }
            };
            for i in 0..d {
                edge(dist, o, i, self.hi[i]);
                edge(dist, i, o, -self.lo[i]);
                for j in 0..i {
                    if self.du[i][j] < f64::INFINITY {
                        edge(dist, j, i, self.du[i][j]);
                    }
                    if self.dl[i][j] > f64::NEG_INFINITY {
                        edge(dist, i, j, -self.dl[i][j]);
                    }
                }
            }
            worst
        };
        for _ in 0..=d {
            if pass(dist, true) == 0.0 {
                return (true, true);
            }
        }
        (pass(dist, false) <= tol, false)
    }

    fn feasible<const HC: usize>(&self, z: &[f64; K]) -> bool {
        self.feasible_to::<HC>(z, 0.0)
    }

    /// Whether `z` meets every row to `tol`.
    fn feasible_to<const HC: usize>(&self, z: &[f64; K], tol: f64) -> bool {
        for i in 0..HC {
            if !(z[i] >= self.lo[i] - tol && z[i] <= self.hi[i] + tol) {
                return false;
            }
            for j in 0..i {
                let d = z[i] - z[j];
                if !(d >= self.dl[i][j] - tol && d <= self.du[i][j] + tol) {
                    return false;
                }
            }
        }
        true
    }
}

/// What one leaf gave.
enum LeafOutcome {
    /// Its minimiser and value.
    Solved([f64; K], f64),
    /// Its unconstrained minimiser is infeasible: the leaf needs its edges or
    /// its QP; its unconstrained minimum (a lower bound).
    Pending(f64),
    /// Empty, or bounded below by the incumbent.
    Skipped,
    Status(ModeStatus),
}

/// The exact backlash MIQP solver over mode sequences (module doc), all
/// workspace preallocated: [`BacklashModes::solve`] allocates nothing.
///
/// ```
/// use miqp_actuator::{BacklashMld, BacklashModes, Mode, ModeProblem, ModeStatus};
/// let (hc, w, du) = (2, 0.04, 0.05);
/// let mld = BacklashMld::new(hc, 0.0, 1.0, w, du).unwrap();
/// let (n, m) = (mld.n(), mld.m());
/// // at rest after moving up (command at the band's top edge), aim higher
/// let (u_c, u_a) = (0.52, 0.5);
/// let (mut h, mut f) = (vec![0.0; n * n], vec![0.0; n]);
/// let h_g = [2.0, 0.5, 0.5, 1.0];
/// let f_g = [-0.2, -0.1];
/// mld.cost_to(&h_g, &f_g, 1.0, u_c, u_a, 1e-3, 1e-6, &mut h, &mut f).unwrap();
/// let mut s = BacklashModes::new(hc, 0.0, 1.0, w, du).unwrap();
/// let p = ModeProblem::new(&h, &f, u_c, u_a);
/// assert_eq!(s.solve(&p, Some(&[Mode::Up, Mode::Stay])).unwrap(), ModeStatus::Optimal);
/// assert_eq!(s.modes().unwrap()[0], Mode::Up);
/// // x = [u_c, u_a, δ↑, δ↓] satisfies the MLD rows
/// let (mut a, mut b) = (vec![0.0; m * n], vec![0.0; m]);
/// mld.rows_to(u_c, u_a, &mut a, &mut b).unwrap();
/// let x = s.x().unwrap();
/// for r in 0..m {
///     let ax: f64 = (0..n).map(|j| a[r + j * m] * x[j]).sum();
///     assert!(ax <= b[r] + 1e-12);
/// }
/// assert!(s.leaves() >= 1 && s.leaves() <= 9);
/// ```
#[derive(Clone, Debug)]
pub struct BacklashModes {
    hc: usize,
    u_min: f64,
    u_max: f64,
    w: f64,
    du_max: f64,
    /// The leaves' QP for `hc >= 3` and its data (reduced `H`, `f`, the
    /// difference rows, bounds).
    qp: Option<QpSolver>,
    qp_h: Vec<f64>,
    qp_f: Vec<f64>,
    qp_a: Vec<f64>,
    qp_b: Vec<f64>,
    qp_lb: Vec<f64>,
    qp_ub: Vec<f64>,
    /// The leaves waiting for their edges or QP: (bound, sequence).
    order: Vec<(f64, usize)>,
    /// `TᵀHT` depends only on which moves are not "stay" (bit `i` of the
    /// index); the ones formed in this solve (`g_have`).
    g_cache: Vec<[[f64; K]; K]>,
    g_have: Vec<bool>,
    /// Column `l` of this solve's `H` is zero outside rows
    /// `h_rows[l].0 .. h_rows[l].1` (the MLD's `H` is block diagonal, its
    /// binaries' block diagonal): `reduce` forms `H t` and `TᵀHT` over
    /// those rows alone.
    h_rows: [(usize, usize); N],
    x: [f64; N],
    modes: [Mode; K],
    objective: f64,
    solved: bool,
    leaves: usize,
    pruned: usize,
    deadline: Option<Instant>,
}

/// The deadline is read every this many steps of the depth-first walk (a
/// clock read costs about a prefix's feasibility check).
const DEADLINE_STRIDE: usize = 8;

impl BacklashModes {
    /// `hc ∈ 1 ..= MAX_MODE_MOVES` moves, limits `[u_min, u_max]`, dead band
    /// `w ∈ [0, u_max − u_min)`, command rate limit `du_max > 0` (may be
    /// `INFINITY`) — the parameters of [`crate::BacklashMld::new`].
    pub fn new(hc: usize, u_min: f64, u_max: f64, w: f64, du_max: f64) -> Result<Self, ModesError> {
        if hc == 0 || hc > MAX_MODE_MOVES {
            return Err(ModesError::Horizon { hc });
        }
        if !(u_min.is_finite() && u_max.is_finite() && u_min < u_max) {
            return Err(ModesError::Limits);
        }
        if !(w.is_finite() && w >= 0.0 && w < u_max - u_min) {
            return Err(ModesError::Parameter { what: "w" });
        }
        if du_max.is_nan() || du_max <= 0.0 {
            return Err(ModesError::Parameter { what: "du_max" });
        }
        let m = hc * (hc - 1);
        let qp = if hc > 2 {
            Some(
                QpSolver::new(hc, m, QpSettings::default()).map_err(|e| match e {
                    QpError::OutOfMemory => ModesError::OutOfMemory,
                    _ => ModesError::Parameter { what: "hc" },
                })?,
            )
        } else {
            None
        };
        Ok(Self {
            hc,
            u_min,
            u_max,
            w,
            du_max,
            qp,
            qp_h: dense_kernels::try_filled(dense_kernels::try_size(hc, hc)?, 0.0)?,
            qp_f: dense_kernels::try_filled(hc, 0.0)?,
            qp_a: dense_kernels::try_filled(dense_kernels::try_size(m, hc)?, 0.0)?,
            qp_b: dense_kernels::try_filled(m, 0.0)?,
            qp_lb: dense_kernels::try_filled(hc, 0.0)?,
            qp_ub: dense_kernels::try_filled(hc, 0.0)?,
            order: dense_kernels::try_with_capacity(3usize.pow(hc as u32))?,
            g_cache: dense_kernels::try_filled(1 << hc, [[0.0; K]; K])?,
            g_have: dense_kernels::try_filled(1 << hc, false)?,
            h_rows: [(0, 0); N],
            x: [0.0; N],
            modes: [Mode::Stay; K],
            objective: f64::NAN,
            solved: false,
            leaves: 0,
            pruned: 0,
            deadline: None,
        })
    }

    /// Number of moves `hc`.
    pub fn hc(&self) -> usize {
        self.hc
    }

    /// Number of MIQP variables `4hc`.
    pub fn n(&self) -> usize {
        4 * self.hc
    }

    /// Makes the next solves stop with [`ModeStatus::TimeLimit`] once the
    /// monotonic clock ([`Instant`], `CLOCK_MONOTONIC` on Linux) has passed
    /// `deadline` (`None`: never). The clock is read every
    /// `DEADLINE_STRIDE` steps of the depth-first walk and before every
    /// pending leaf's QP, after the incumbent's (solved first, so a
    /// feasible incumbent is the answer at any deadline).
    pub fn set_deadline(&mut self, deadline: Option<Instant>) {
        self.deadline = deadline;
    }

    /// Whether the deadline has passed at step `step` of the walk (read
    /// every `DEADLINE_STRIDE` steps only).
    fn late(&self, step: usize) -> bool {
        step % DEADLINE_STRIDE == DEADLINE_STRIDE - 1
            && self.deadline.is_some_and(|d| Instant::now() >= d)
    }

    /// The MIQP optimum over every mode sequence (module doc), starting from
    /// the `incumbent` sequence (`hc` modes, e.g. the previous sample's
    /// shifted by one move) when given. `Err` for wrong lengths, non-finite
    /// data, an asymmetric `H`, or a NaN / non-positive `du_a_max`, before
    /// any work. Allocates nothing.
    pub fn solve(
        &mut self,
        p: &ModeProblem<'_>,
        incumbent: Option<&[Mode]>,
    ) -> Result<ModeStatus, ModesError> {
        self.validate(p, incumbent)?;
        self.solved = false;
        self.leaves = 0;
        self.pruned = 0;
        let first = incumbent.map(|seq| {
            seq.iter().rev().fold(0, |code, m| {
                3 * code + Mode::ALL.iter().position(|a| a == m).unwrap_or(0)
            })
        });
        // the leaf loops unrolled for each horizon
        match self.hc {
            1 => self.search::<1>(p, first),
            2 => self.search::<2>(p, first),
            3 => self.search::<3>(p, first),
            4 => self.search::<4>(p, first),
            5 => self.search::<5>(p, first),
            6 => self.search::<6>(p, first),
            7 => self.search::<7>(p, first),
            _ => self.search::<8>(p, first),
        }
    }

    /// [`BacklashModes::solve`] after validation: the incumbent, then the
    /// depth-first walk over the prefixes, then the pending leaves best
    /// bound first.
    fn search<const HC: usize>(
        &mut self,
        p: &ModeProblem<'_>,
        first: Option<usize>,
    ) -> Result<ModeStatus, ModesError> {
        let (mut best, mut best_code, mut best_z) = (f64::INFINITY, 0, [0.0; K]);
        let mut leaf = Leaf::EMPTY;
        let mut paths = Paths::EMPTY;
        self.order.clear();
        self.g_have.fill(false);
        let n = 4 * HC;
        for (l, rows) in self.h_rows[..n].iter_mut().enumerate() {
            let col = &p.h[l * n..(l + 1) * n];
            let first = col.iter().position(|&v| v != 0.0).unwrap_or(n);
            let last = col.iter().rposition(|&v| v != 0.0).map_or(first, |k| k + 1);
            *rows = (first, last);
        }
        let tie = tie_tolerance(p, self.u_max - self.u_min);
        // the incumbent first and solved at once, so that at any deadline its
        // sequence is the answer
        if let Some(code) = first {
            let mut outcome = if self.constraints_to::<HC>(p, code, &mut leaf) {
                self.bound_stage::<HC>(p, best - tie, &mut leaf, &mut paths)
            } else {
                LeafOutcome::Skipped
            };
            if let LeafOutcome::Pending(_) = outcome {
                outcome = self.solve_stage::<HC>(&leaf, best - tie, tie, None);
            }
            match outcome {
                LeafOutcome::Solved(z, v) => {
                    self.leaves += 1;
                    (best, best_code, best_z) = (v, code, z);
                }
                LeafOutcome::Pending(_) | LeafOutcome::Skipped => self.pruned += 1,
                LeafOutcome::Status(s) => return Ok(s),
            }
        }
        let mut digit = [0usize; K];
        let first_digit = |i: usize| first.map(|c| c / 3usize.pow(i as u32) % 3);
        // potentials of the prefixes' difference rows (Bellman–Ford's
        // distances, `dist[d]` for moves 0..=d, the origin at index K)
        let mut dist = [[0.0; K + 1]; K];
        let mut settled = [false; K];
        let tol = 1e-9 * (self.u_max - self.u_min);
        let (mut d, mut step, mut late) = (0, 0, false);
        loop {
            if digit[d] == 3 {
                if d == 0 {
                    break;
                }
                // (`digit[d]` is the next mode to try at depth d)
                d -= 1;
                continue;
            }
            step += 1;
            if self.late(step) {
                late = true;
                break;
            }
            let mode = Mode::ALL[digit[d]];
            digit[d] += 1;
            // (after the incumbent, too: its leaf is not this path's)
            paths.changed(d);
            if d > 0 {
                dist[d] = dist[d - 1];
            } else {
                dist[0] = [0.0; K + 1];
            }
            let prefix_settled = d == 0 || settled[d - 1];
            let feasible = self.constrain_move(p, d, mode, &mut leaf) && {
                let (feasible, now) = leaf.feasible_rows(d + 1, &mut dist[d], prefix_settled, tol);
                settled[d] = now;
                feasible
            };
            if !feasible {
                // every leaf below; the incumbent's was counted already
                let below = 3usize.pow((HC - 1 - d) as u32);
                let has_incumbent = (0..=d).all(|i| first_digit(i) == Some(digit[i] - 1));
                self.pruned += below - usize::from(has_incumbent);
                continue;
            }
            if d + 1 < HC {
                d += 1;
                digit[d] = 0;
                continue;
            }
            let code = digit[..HC].iter().rev().fold(0, |c, &m| 3 * c + m - 1);
            if Some(code) == first {
                continue;
            }
            leaf.code = code;
            match self.bound_stage::<HC>(p, best - tie, &mut leaf, &mut paths) {
                LeafOutcome::Solved(z, v) => {
                    self.leaves += 1;
                    if v < best {
                        (best, best_code, best_z) = (v, code, z);
                    }
                }
                LeafOutcome::Pending(bound) => self.order.push((bound, code)),
                LeafOutcome::Skipped => self.pruned += 1,
                LeafOutcome::Status(s) => return Ok(s),
            }
        }
        // then the pending leaves best bound first, until the bound reaches
        // the best (each formed again: storing them costs more memory than
        // forming them costs time, next to their QP)
        self.order.sort_unstable_by(|a, b| a.0.total_cmp(&b.0));
        let pending = self.order.len();
        for t in 0..pending {
            if late {
                self.pruned += pending - t;
                break;
            }
            let (bound, code) = self.order[t];
            if bound >= best - tie {
                self.pruned += pending - t;
                break;
            }
            // every leaf here: its QP costs far more than the clock read
            if self.deadline.is_some_and(|d| Instant::now() >= d) {
                late = true;
                self.pruned += pending - t;
                break;
            }
            self.constraints_to::<HC>(p, code, &mut leaf);
            self.reduce::<HC>(p, &mut leaf);
            match self.solve_stage::<HC>(
                &leaf,
                best - tie,
                tie,
                (best < f64::INFINITY).then_some(&best_z),
            ) {
                LeafOutcome::Solved(z, v) => {
                    self.leaves += 1;
                    if v < best {
                        (best, best_code, best_z) = (v, code, z);
                    }
                }
                LeafOutcome::Pending(_) | LeafOutcome::Skipped => self.pruned += 1,
                LeafOutcome::Status(s) => return Ok(s),
            }
        }
        if best == f64::INFINITY {
            return Ok(if late {
                ModeStatus::TimeLimit
            } else {
                ModeStatus::Infeasible
            });
        }
        self.write_solution::<HC>(p, best_code, &best_z);
        Ok(match (self.solved, late) {
            (true, false) => ModeStatus::Optimal,
            (true, true) => ModeStatus::TimeLimit,
            (false, _) => ModeStatus::Numerical,
        })
    }

    /// `x = [u_c, u_a, δ↑, δ↓]` after [`ModeStatus::Optimal`] (or
    /// [`ModeStatus::TimeLimit`] with a sequence).
    pub fn x(&self) -> Option<&[f64]> {
        self.solved.then(|| &self.x[..self.n()])
    }

    /// The commands `u_c(0..hc)` after [`ModeStatus::Optimal`] (or
    /// [`ModeStatus::TimeLimit`] with a sequence).
    pub fn commands(&self) -> Option<&[f64]> {
        self.solved.then(|| &self.x[..self.hc])
    }

    /// The outputs `u_a(0..hc)` after [`ModeStatus::Optimal`] (or
    /// [`ModeStatus::TimeLimit`] with a sequence).
    pub fn outputs(&self) -> Option<&[f64]> {
        self.solved.then(|| &self.x[self.hc..2 * self.hc])
    }

    /// The optimal mode sequence after [`ModeStatus::Optimal`] (or
    /// [`ModeStatus::TimeLimit`] with a sequence).
    pub fn modes(&self) -> Option<&[Mode]> {
        self.solved.then(|| &self.modes[..self.hc])
    }

    /// `½xᵀHx + fᵀx` at [`BacklashModes::x`] after [`ModeStatus::Optimal`] (or
    /// [`ModeStatus::TimeLimit`] with a sequence).
    pub fn objective(&self) -> Option<f64> {
        self.solved.then_some(self.objective)
    }

    /// Leaves whose QP the last solve solved.
    pub fn leaves(&self) -> usize {
        self.leaves
    }

    /// Leaves the last solve skipped: empty, or bounded below by the best.
    pub fn pruned(&self) -> usize {
        self.pruned
    }

    /// A leaf whose constraints are in `leaf` (sequence `leaf.code`, base 3,
    /// move 0 least significant, digits in [`Mode::ALL`] order): its
    /// reduced QP into `leaf`, then pruned against `best`, solved at its
    /// unconstrained minimiser, or pending with its bound.
    fn bound_stage<const HC: usize>(
        &mut self,
        p: &ModeProblem<'_>,
        best: f64,
        leaf: &mut Leaf,
        paths: &mut Paths,
    ) -> LeafOutcome {
        self.reduce::<HC>(p, leaf);
        if !leaf.c0.is_finite()
            || !leaf.g_f[..HC].iter().all(|v| v.is_finite())
            || !leaf.g_h[..HC]
                .iter()
                .all(|r| r[..HC].iter().all(|v| v.is_finite()))
        {
            return LeafOutcome::Status(ModeStatus::Numerical);
        }
        if HC <= 2 {
            planar_bound::<HC>(leaf, best)
        } else {
            general_bound::<HC>(leaf, best, paths)
        }
    }

    /// A pending leaf: its edges (`hc = 2`), or (`hc >= 3`) its QP by the
    /// difference QP (module doc), from `from` (the best leaf's minimiser)
    /// when it meets the leaf's rows to `1e-12 R`, else from the lower of
    /// the implied box's corners; the dense [`QpSolver`] where that stops
    /// at its iteration limit or ends outside the rows by more than `1e-9 R`
    /// (the prefix check's tolerance).
    fn solve_stage<const HC: usize>(
        &mut self,
        leaf: &Leaf,
        best: f64,
        tie: f64,
        from: Option<&[f64; K]>,
    ) -> LeafOutcome {
        if HC <= 2 {
            return planar_edges(leaf, best);
        }
        // from the best leaf's minimiser when it meets this leaf's rows (a
        // tie's minimiser, whose working set is then found at once), else
        // from the lower of the box's corners (each a point of the leaf)
        let r = self.u_max - self.u_min;
        let near = 1e-12 * r;
        let start = match from.filter(|z| leaf.feasible_to::<HC>(z, near)) {
            Some(z) => *z,
            None => {
                let Some((lo, hi)) = implied_box::<HC>(leaf) else {
                    return LeafOutcome::Skipped;
                };
                if leaf.value::<HC>(&lo) < leaf.value::<HC>(&hi) {
                    lo
                } else {
                    hi
                }
            }
        };
        match difference_qp::solve::<HC>(leaf, start, tie / r, near) {
            Some(z) if leaf.feasible_to::<HC>(&z, 1e-9 * r) => {
                LeafOutcome::Solved(z, leaf.value::<HC>(&z))
            }
            _ => self.general_qp::<HC>(leaf),
        }
    }

    /// The bounds of leaf `code` into `leaf`; `false` when they are empty
    /// on their face (see [`BacklashModes::constrain_move`]).
    fn constraints_to<const HC: usize>(
        &self,
        p: &ModeProblem<'_>,
        code: usize,
        leaf: &mut Leaf,
    ) -> bool {
        leaf.code = code;
        let mut c = code;
        for i in 0..HC {
            if !self.constrain_move(p, i, Mode::ALL[c % 3], leaf) {
                return false;
            }
            c /= 3;
        }
        true
    }

    /// The rows of move `i` in `mode` into row `i` of `leaf` (they involve
    /// only commands up to `i`, so rows `0..i` stay those of the prefix);
    /// `false` when they are empty on their face (a bound interval, or a
    /// "stay" from an output outside the limits).
    fn constrain_move(&self, p: &ModeProblem<'_>, i: usize, mode: Mode, leaf: &mut Leaf) -> bool {
        let (h, r) = (0.5 * self.w, self.u_max - self.u_min);
        let du_a = p.du_a_max;
        leaf.dl[i][..i].fill(f64::NEG_INFINITY);
        leaf.du[i][..i].fill(f64::INFINITY);
        leaf.lo[i] = self.u_min;
        leaf.hi[i] = self.u_max;
        if i == 0 {
            leaf.bound(0, p.u_c_prev - self.du_max, p.u_c_prev + self.du_max);
        } else {
            leaf.pair(i, i - 1, -self.du_max, self.du_max);
        }
        let prev = if i == 0 {
            (NONE, p.u_a_prev)
        } else {
            (leaf.src[i - 1], leaf.off[i - 1])
        };
        match mode {
            Mode::Stay => {
                leaf.relative(i, prev, -h, h);
                (leaf.src[i], leaf.off[i]) = prev;
                if prev.0 == NONE && !(prev.1 >= self.u_min && prev.1 <= self.u_max) {
                    return false;
                }
            }
            Mode::Up | Mode::Down => {
                let s = if mode == Mode::Up { 1.0 } else { -1.0 };
                // u_a(i) = z_i − s·h in the limits, moved by 0 … du_a
                leaf.bound(i, self.u_min + s * h, self.u_max + s * h);
                if s > 0.0 {
                    leaf.relative(i, prev, h, h + du_a);
                } else {
                    leaf.relative(i, prev, -h - du_a, -h);
                }
                if prev.0 == NONE {
                    // the MLD's big-M rows |u_c − u_a(i−1)|, |Δu_a| <= R
                    let ua = prev.1;
                    leaf.bound(i, ua - r, ua + r);
                    leaf.bound(i, ua - r + s * h, ua + r + s * h);
                }
                (leaf.src[i], leaf.off[i]) = (i, -s * h);
            }
        }
        leaf.lo[i] <= leaf.hi[i]
    }

    /// `x = T z + t` of leaf `code` and its QP `G = TᵀHT`, `g = Tᵀ(f + Ht)`,
    /// `c0 = ½tᵀHt + fᵀt`, over the entries of `x` driven by a command (the
    /// rows of `T` that are not zero) and the nonzero entries of `t`.
    fn reduce<const HC: usize>(&mut self, p: &ModeProblem<'_>, leaf: &mut Leaf) {
        let n = 4 * HC;
        // t: the outputs' offsets and the binaries (u_c's entries are 0)
        let mut t = [0.0; N];
        let (mut c, mut moving) = (leaf.code, 0);
        for i in 0..HC {
            t[HC + i] = leaf.off[i];
            (t[2 * HC + i], t[3 * HC + i]) = Mode::ALL[c % 3].binaries();
            c /= 3;
            if leaf.src[i] == i {
                moving |= 1 << i;
            }
        }
        let h = &p.h[..n * n];
        let mut ht = [0.0; N];
        for l in HC..n {
            // (a zero term adds ±0 to a sum that is never −0: skipping it,
            // or a zero entry of H, changes no bit)
            if t[l] == 0.0 {
                continue;
            }
            let (first, last) = self.h_rows[l];
            let col = &h[l * n..(l + 1) * n];
            for k in first..last {
                ht[k] += col[k] * t[l];
            }
        }
        leaf.c0 = (HC..n).map(|k| t[k] * (0.5 * ht[k] + p.f[k])).sum();
        // rows of T: u_c(i) ← z_i, u_a(i) ← z_src(i)
        leaf.g_f = [0.0; K];
        for i in 0..HC {
            leaf.g_f[i] += p.f[i] + ht[i];
            if leaf.src[i] != NONE {
                leaf.g_f[leaf.src[i]] += p.f[HC + i] + ht[HC + i];
            }
        }
        if !self.g_have[moving] {
            let mut driven = [(0, 0); 2 * K];
            let mut nd = 0;
            for i in 0..HC {
                driven[nd] = (i, i);
                nd += 1;
                if leaf.src[i] != NONE {
                    driven[nd] = (HC + i, leaf.src[i]);
                    nd += 1;
                }
            }
            // G_pq = Σ H_kl over the entries l driven by q (outer, in the
            // order of `driven`) and k driven by p: per p, u_c(p) first and
            // then its outputs in order, as in `driven`, so the commands'
            // block can go first (contiguous) and the outputs after, into
            // Gᵀ's rows
            let mut g_t = [[0.0; K]; K];
            for &(l, q) in &driven[..nd] {
                let (first, last) = self.h_rows[l];
                let col = &h[l * n..(l + 1) * n];
                let row = &mut g_t[q];
                for pk in first.min(HC)..last.min(HC) {
                    row[pk] += col[pk];
                }
                for i in first.clamp(HC, 2 * HC) - HC..last.clamp(HC, 2 * HC) - HC {
                    if leaf.src[i] != NONE {
                        row[leaf.src[i]] += col[HC + i];
                    }
                }
            }
            let g_h = &mut self.g_cache[moving];
            for q in 0..HC {
                for pk in 0..HC {
                    g_h[pk][q] = g_t[q][pk];
                }
            }
            self.g_have[moving] = true;
        }
        leaf.g_h = self.g_cache[moving];
    }

    fn validate(&self, p: &ModeProblem<'_>, incumbent: Option<&[Mode]>) -> Result<(), ModesError> {
        let n = self.n();
        let dim = |what, expected, got| {
            if expected == got {
                Ok(())
            } else {
                Err(ModesError::Dimension {
                    what,
                    expected,
                    got,
                })
            }
        };
        dim("h", n * n, p.h.len())?;
        dim("f", n, p.f.len())?;
        if let Some(seq) = incumbent {
            dim("incumbent", self.hc, seq.len())?;
        }
        // The dense QP's own check of H (finite, symmetric to 1e-10 of
        // max|H|), on the lengths just checked.
        QpProblem::new(p.h, p.f)
            .validate_hessian(1e-10)
            .map_err(|e| match e {
                QpError::NotSymmetric { row, col } => ModesError::NotSymmetric { row, col },
                _ => ModesError::NonFinite { what: "h" },
            })?;
        if !p.f.iter().all(|v| v.is_finite()) {
            return Err(ModesError::NonFinite { what: "f" });
        }
        if !(p.u_c_prev.is_finite() && p.u_a_prev.is_finite()) {
            return Err(ModesError::NonFinite { what: "u_prev" });
        }
        if p.du_a_max.is_nan() || p.du_a_max <= 0.0 {
            return Err(ModesError::Parameter { what: "du_a_max" });
        }
        Ok(())
    }

    /// A pending leaf with `3 <= hc`: the QP over its bounds and difference
    /// rows.
    fn general_qp<const HC: usize>(&mut self, leaf: &Leaf) -> LeafOutcome {
        let k = HC;
        let mut m = 0;
        for i in 0..k {
            for j in 0..i {
                m +=
                    usize::from(leaf.du[i][j].is_finite()) + usize::from(leaf.dl[i][j].is_finite());
            }
        }
        self.qp_a[..m * k].fill(0.0);
        let mut r = 0;
        for i in 0..k {
            self.qp_f[i] = leaf.g_f[i];
            self.qp_lb[i] = leaf.lo[i];
            self.qp_ub[i] = leaf.hi[i];
            for j in 0..k {
                self.qp_h[i + j * k] = leaf.g_h[i][j];
            }
            for j in 0..i {
                if leaf.du[i][j].is_finite() {
                    self.qp_a[r + i * m] = 1.0;
                    self.qp_a[r + j * m] = -1.0;
                    self.qp_b[r] = leaf.du[i][j];
                    r += 1;
                }
                if leaf.dl[i][j].is_finite() {
                    self.qp_a[r + i * m] = -1.0;
                    self.qp_a[r + j * m] = 1.0;
                    self.qp_b[r] = -leaf.dl[i][j];
                    r += 1;
                }
            }
        }
        let problem = QpProblem::new(&self.qp_h, &self.qp_f)
            .with_inequalities(&self.qp_a[..m * k], &self.qp_b[..m])
            .with_bounds(&self.qp_lb, &self.qp_ub);
        let Some(qp) = self.qp.as_mut() else {
            return LeafOutcome::Status(ModeStatus::Numerical);
        };
        match qp.solve(&problem, WarmStart::Cold) {
            Ok(QpStatus::Optimal) => match qp.solution() {
                Some(sol) => {
                    let mut z = [0.0; K];
                    z[..k].copy_from_slice(sol);
                    let v = leaf.value::<HC>(&z);
                    LeafOutcome::Solved(z, v)
                }
                None => LeafOutcome::Status(ModeStatus::Numerical),
            },
            Ok(QpStatus::PrimalInfeasible) => LeafOutcome::Skipped,
            Ok(QpStatus::NotConvex) => LeafOutcome::Status(ModeStatus::NotConvex),
            // (the leaves' QP has no deadline)
            Ok(QpStatus::IterationLimit | QpStatus::TimeLimit | QpStatus::NumericalFailure)
            | Err(_) => LeafOutcome::Status(ModeStatus::Numerical),
        }
    }

    /// `x` of sequence `code` at commands `z`, its modes and objective.
    fn write_solution<const HC: usize>(&mut self, p: &ModeProblem<'_>, code: usize, z: &[f64; K]) {
        let (hc, n) = (HC, 4 * HC);
        let (h, mut c) = (0.5 * self.w, code);
        let mut ua = p.u_a_prev;
        for i in 0..hc {
            let mode = Mode::ALL[c % 3];
            c /= 3;
            self.modes[i] = mode;
            ua = match mode {
                Mode::Stay => ua,
                Mode::Up => z[i] - h,
                Mode::Down => z[i] + h,
            };
            let (up, down) = mode.binaries();
            self.x[i] = z[i];
            self.x[hc + i] = ua;
            self.x[2 * hc + i] = up;
            self.x[3 * hc + i] = down;
        }
        let mut hx = [0.0; N];
        for l in 0..n {
            let col = &p.h[l * n..(l + 1) * n];
            for k in 0..n {
                hx[k] += col[k] * self.x[l];
            }
        }
        self.objective = (0..n).map(|k| self.x[k] * (0.5 * hx[k] + p.f[k])).sum();
        // (the leaf's value was finite; the same sum in another order may not be)
        self.solved = self.objective.is_finite();
    }
}

/// How far below the best value a leaf's bound must lie for the leaf to be
/// solved: `1e-12 (|f|·R + |H|·R²)` (`R = u_max − u_min`, the largest
/// entries), far below the leaf QP's own accuracy. Without it, ties (the
/// many sequences that hold the output, or pin it at a limit, with one
/// and the same commands) are each bounded a few ulps below the best by
/// their own rounding and all solved: up to 60 leaf QPs a plan on
/// `system_a_backlash_rate`.
fn tie_tolerance(p: &ModeProblem<'_>, r: f64) -> f64 {
    let largest = |s: &[f64]| s.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    1e-12 * (largest(p.f) * r + largest(p.h) * r * r)
}

/// A leaf with `3 <= hc`: its unconstrained minimiser by Cholesky (a
/// solution when feasible, else a bound).
fn general_bound<const HC: usize>(leaf: &Leaf, best: f64, paths: &mut Paths) -> LeafOutcome {
    let Some(z) = newton_point(HC, &leaf.g_h, &leaf.g_f) else {
        return LeafOutcome::Status(ModeStatus::NotConvex);
    };
    let v = leaf.value::<HC>(&z);
    if v >= best {
        return LeafOutcome::Skipped;
    }
    if leaf.feasible::<HC>(&z) {
        return LeafOutcome::Solved(z, v);
    }
    let (b, at) = box_bound::<HC>(leaf, z, BOX_PASSES, paths);
    let b = b.max(v);
    match at {
        _ if b >= best => LeafOutcome::Skipped,
        Some(z) => LeafOutcome::Solved(z, leaf.value::<HC>(&z)),
        None => LeafOutcome::Pending(b),
    }
}

/// `z = −A⁻¹b` over the leading `k` rows and columns by Cholesky, `None`
/// unless `A` is positive definite there (a pivot above `1e-13 max|A_ii|`).
// (inlined: at the bound stage's call `k = HC` is a constant, which the
// compiler propagated there only while this function had no other callers
// with a variable `k`)
#[inline(always)]
fn newton_point(k: usize, a: &[[f64; K]; K], b: &[f64; K]) -> Option<[f64; K]> {
    let mut l = [[0.0; K]; K];
    let tol = 1e-13 * (0..k).fold(0.0f64, |s, i| s.max(a[i][i].abs()));
    for j in 0..k {
        let d = a[j][j] - (0..j).map(|t| l[j][t] * l[j][t]).sum::<f64>();
        if d.is_nan() || d <= tol {
            return None;
        }
        l[j][j] = d.sqrt();
        for i in j + 1..k {
            let s = a[i][j] - (0..j).map(|t| l[i][t] * l[j][t]).sum::<f64>();
            l[i][j] = s / l[j][j];
        }
    }
    // L y = −b, Lᵀ z = y
    let mut z = [0.0; K];
    for i in 0..k {
        let s = -b[i] - (0..i).map(|t| l[i][t] * z[t]).sum::<f64>();
        z[i] = s / l[i][i];
    }
    for i in (0..k).rev() {
        let s = z[i] - (i + 1..k).map(|t| l[t][i] * z[t]).sum::<f64>();
        z[i] = s / l[i][i];
    }
    Some(z)
}

/// Coordinate-descent passes of [`box_bound`] for every leaf. Before the
/// tie tolerance, on `system_a_backlash_rate` (6 moves, 7900 plans), 3
/// passes / 30 passes for a pending leaf gave leaf QPs per plan mean 1.7,
/// p99 26, max 59 (3 / 3: 3.0, 38, 60; 30 / 30: 1.2, 26, 57 at 0.3M more
/// instructions per sample, the passes running on the ~75 feasible leaves
/// instead of the few pending).
const BOX_PASSES: usize = 3;

/// The tightest bounds `lo_i <= z_i <= hi_i` that a leaf's difference
/// system implies: shortest paths to and from the origin (Floyd–Warshall);
/// `None` when they cross (the leaf is empty). `hi` (the distances from the
/// origin) is itself a point of the leaf: shortest paths meet every edge,
/// `d(o, i) <= d(o, j) + w(j → i)`.
fn implied_box<const HC: usize>(leaf: &Leaf) -> Option<([f64; K], [f64; K])> {
    let mut paths = Paths::EMPTY;
    paths.implied_box::<HC>(leaf)
}

/// Floyd–Warshall on a leaf's difference graph (an edge `j → i` of weight
/// `u` for `z_i − z_j <= u`; the commands `0..hc` as intermediates in turn,
/// the origin `o` last), built one command at a time: the rows of command
/// `v` involve only commands up to `v`, so every distance after phases
/// `0..=d` between the commands `0..=d` and `o` is one of the prefix's, and
/// a depth-first walk extends its parent's in `O(d²)` instead of the
/// leaf's `O(hc³)`. The bounds need only the origin's row and column, and
/// adding command `v` needs only each earlier phase's pivot row and column
/// (`D⁽ᵗ⁻¹⁾[t][·]`, `D⁽ᵗ⁻¹⁾[·][t]`, fixed once `t` is added). Every entry
/// is the full algorithm's `D⁽ᵗ⁾[a][b] = min(D⁽ᵗ⁻¹⁾[a][b], D⁽ᵗ⁻¹⁾[a][t] +
/// D⁽ᵗ⁻¹⁾[t][b])` on the same operands, so the box is the same to the bit.
#[derive(Clone, Copy, Debug)]
struct Paths {
    /// `pivot_row[t][b] = D⁽ᵗ⁻¹⁾[t][b]`, `pivot_col[t][a] = D⁽ᵗ⁻¹⁾[a][t]`
    /// (the origin at index `K`).
    pivot_row: [[f64; K + 1]; K],
    pivot_col: [[f64; K + 1]; K],
    /// `from_o[d][b] = D⁽ᵈ⁾[o][b]`, `to_o[d][a] = D⁽ᵈ⁾[a][o]`.
    from_o: [[f64; K + 1]; K],
    to_o: [[f64; K + 1]; K],
    /// Commands `0..added` are those of the current leaf.
    added: usize,
}

impl Paths {
    const EMPTY: Paths = Paths {
        pivot_row: [[f64::INFINITY; K + 1]; K],
        pivot_col: [[f64::INFINITY; K + 1]; K],
        from_o: [[f64::INFINITY; K + 1]; K],
        to_o: [[f64::INFINITY; K + 1]; K],
        added: 0,
    };

    /// Move `d`'s rows changed: commands from `d` on are to be added again.
    fn changed(&mut self, d: usize) {
        self.added = self.added.min(d);
    }

    /// [`implied_box`] of `leaf`, whose commands `0..self.added` are
    /// those added before.
    fn implied_box<const HC: usize>(&mut self, leaf: &Leaf) -> Option<([f64; K], [f64; K])> {
        for v in self.added..HC {
            self.add(leaf, v);
        }
        self.added = HC;
        // (the origin's own phase would change a distance only through
        // `D[o][o] < 0`, a cycle `o → i → o` of negative weight, where
        // `hi_i − lo_i < 0` already)
        let (from, to) = (&self.from_o[HC - 1], &self.to_o[HC - 1]);
        let (mut lo, mut hi) = ([0.0; K], [0.0; K]);
        for i in 0..HC {
            (lo[i], hi[i]) = (-to[i], from[i]);
            if lo[i] > hi[i] {
                return None;
            }
        }
        Some((lo, hi))
    }

    /// Command `v` (its row `r` and column `c`) through the phases `0..v`,
    /// then phase `v` on the origin's row and column. (Every loop runs over
    /// all `K + 1` entries, a fixed length the compiler vectorises: the
    /// entries of commands after `v` are not yet this leaf's, and each is
    /// written when its command is added, before it is read.)
    fn add(&mut self, leaf: &Leaf, v: usize) {
        let o = K;
        let (mut r, mut c) = ([f64::INFINITY; K + 1], [f64::INFINITY; K + 1]);
        for b in 0..K {
            (r[b], c[b]) = (-leaf.dl[v][b], leaf.du[v][b]);
        }
        (r[v], c[v]) = (0.0, 0.0);
        (r[o], c[o]) = (-leaf.lo[v], leaf.hi[v]);
        for s in 0..v {
            let (rs, cs) = (r[s], c[s]);
            self.pivot_col[s][v] = rs;
            self.pivot_row[s][v] = cs;
            let (pr, pc) = (&self.pivot_row[s], &self.pivot_col[s]);
            for (rb, &p) in r.iter_mut().zip(pr) {
                *rb = smaller(rs + p, *rb);
            }
            for (cb, &p) in c.iter_mut().zip(pc) {
                *cb = smaller(p + cs, *cb);
            }
        }
        (self.pivot_row[v], self.pivot_col[v]) = (r, c);
        let (mut from, mut to) = if v == 0 {
            let mut zero = [f64::INFINITY; K + 1];
            zero[o] = 0.0;
            (zero, zero)
        } else {
            (self.from_o[v - 1], self.to_o[v - 1])
        };
        let (ov, vo) = (c[o], r[o]);
        (from[v], to[v]) = (ov, vo);
        // (`D[o][o]` is the last entry of both)
        for (fb, &rb) in from.iter_mut().zip(&r) {
            *fb = smaller(ov + rb, *fb);
        }
        for (tb, &cb) in to.iter_mut().zip(&c) {
            *tb = smaller(cb + vo, *tb);
        }
        (self.from_o[v], self.to_o[v]) = (from, to);
    }
}

/// A lower bound on a leaf over the box its rows imply ([`implied_box`]):
/// a point `z̄` of the box (the given point clamped, then `passes` of exact
/// coordinate descent on the box) and convexity:
///
/// ```text
/// J(z) >= J(z̄) + ∇J(z̄)ᵀ(z − z̄) >= J(z̄) + Σᵢ min(∇ᵢ (lo_i − z̄ᵢ), ∇ᵢ (hi_i − z̄ᵢ))
/// ```
///
/// `+∞` when the box is empty (the leaf is). With every term of the sum
/// zero, `z̄` minimises `J` over the box (`∇J(z̄)ᵀ(z − z̄) >= 0` on it);
/// when `z̄` also meets the leaf's difference rows, whose points all lie in
/// the box, it is the leaf's minimiser, returned beside the bound, and the
/// leaf needs no QP (on `system_a_backlash_rate`, before the tie
/// tolerance: leaf QPs a plan mean 2.09 → 1.88).
fn box_bound<const HC: usize>(
    leaf: &Leaf,
    z_free: [f64; K],
    passes: usize,
    paths: &mut Paths,
) -> (f64, Option<[f64; K]>) {
    let k = HC;
    let Some((lo, hi)) = paths.implied_box::<HC>(leaf) else {
        return (f64::INFINITY, None);
    };
    let g = &leaf.g_h;
    let mut z = z_free;
    for i in 0..k {
        z[i] = z[i].clamp(lo[i], hi[i]);
    }
    let grad = |z: &[f64; K], i: usize| leaf.g_f[i] + (0..k).map(|q| g[i][q] * z[q]).sum::<f64>();
    for _ in 0..passes {
        for i in 0..k {
            if g[i][i] > 0.0 {
                z[i] = (z[i] - grad(&z, i) / g[i][i]).clamp(lo[i], hi[i]);
            }
        }
    }
    // the bound at z and whether it is J(z) (every term zero)
    let (mut bound, mut attained) = (leaf.value::<HC>(&z), true);
    for i in 0..k {
        let gr = grad(&z, i);
        let term = (gr * (lo[i] - z[i])).min(gr * (hi[i] - z[i]));
        attained &= term == 0.0;
        bound += term;
    }
    (bound, (attained && leaf.feasible::<HC>(&z)).then_some(z))
}

/// A leaf with `hc <= 2` (module doc): one command in closed form; two by
/// the unconstrained minimiser (a solution when feasible, else a bound;
/// `−∞` for a semidefinite leaf).
fn planar_bound<const HC: usize>(leaf: &Leaf, best: f64) -> LeafOutcome {
    let k = HC;
    let g = &leaf.g_h;
    let (a, b, c) = (g[0][0], g[0][1], g[1][1]);
    let scale = a.abs() + c.abs();
    let det = a * c - b * b;
    if a < -1e-14 * scale || c < -1e-14 * scale || det < -1e-10 * (a * c).abs().max(b * b) {
        return LeafOutcome::Status(ModeStatus::NotConvex);
    }
    let v_of = |z: [f64; K]| {
        let v = leaf.value::<HC>(&z);
        if v < best {
            LeafOutcome::Solved(z, v)
        } else {
            LeafOutcome::Skipped
        }
    };
    let (lo, hi) = (leaf.lo, leaf.hi);
    if k == 1 {
        let g0 = leaf.g_f[0];
        let z0 = if a > 0.0 {
            (-g0 / a).clamp(lo[0], hi[0])
        } else if g0 < 0.0 {
            hi[0]
        } else {
            lo[0]
        };
        return v_of(commands([z0, 0.0]));
    }
    let (dl, du) = (leaf.dl[1][0], leaf.du[1][0]);
    if !(dl <= du && dl <= hi[1] - lo[0] && lo[1] - hi[0] <= du) {
        return LeafOutcome::Skipped;
    }
    match newton(leaf) {
        None => LeafOutcome::Pending(f64::NEG_INFINITY),
        Some(z) => {
            let v = leaf.value::<2>(&z);
            if v >= best {
                LeafOutcome::Skipped
            } else if leaf.feasible::<2>(&z) {
                LeafOutcome::Solved(z, v)
            } else {
                LeafOutcome::Pending(v)
            }
        }
    }
}

/// The commands `z` of a leaf with `hc <= 2`.
fn commands(z: [f64; 2]) -> [f64; K] {
    let mut out = [0.0; K];
    out[..2].copy_from_slice(&z);
    out
}

/// `z = −G⁻¹g` of a two-command leaf, `None` unless `G` is positive
/// definite.
fn newton(leaf: &Leaf) -> Option<[f64; K]> {
    let g = &leaf.g_h;
    let (a, b, c) = (g[0][0], g[0][1], g[1][1]);
    let det = a * c - b * b;
    let (g0, g1) = (leaf.g_f[0], leaf.g_f[1]);
    (a > 0.0 && det > 0.0).then(|| commands([(b * g1 - c * g0) / det, (b * g0 - a * g1) / det]))
}

/// A pending two-command leaf: the best minimiser along the edges of its
/// polygon whose constraint the unconstrained minimiser violates (an
/// optimum has one of them active: were all its active constraints met at
/// the unconstrained minimiser, the cost would decrease towards it), all
/// six edges for a semidefinite leaf.
fn planar_edges(leaf: &Leaf, best: f64) -> LeafOutcome {
    let (lo, hi, dl, du) = (leaf.lo, leaf.hi, leaf.dl[1][0], leaf.du[1][0]);
    // which sides the unconstrained minimiser is outside of
    let out = match newton(leaf) {
        Some(z) => {
            let d = z[1] - z[0];
            [
                z[0] < lo[0],
                z[0] > hi[0],
                z[1] < lo[1],
                z[1] > hi[1],
                d < dl,
                d > du,
            ]
        }
        None => [true; 6],
    };
    let mut found = ([0.0; K], f64::INFINITY);
    let mut consider = |p0: [f64; 2], dir: [f64; 2], tl: f64, tu: f64| {
        if tl <= tu && p0.iter().all(|v| v.is_finite()) {
            let (z, v) = edge(leaf, p0, dir, tl, tu);
            if v < found.1 {
                found = (z, v);
            }
        }
    };
    for (side, v) in [lo[0], hi[0]].into_iter().enumerate() {
        if out[side] {
            consider(
                [v, 0.0],
                [0.0, 1.0],
                larger(lo[1], v + dl),
                smaller(hi[1], v + du),
            );
        }
    }
    for (side, v) in [lo[1], hi[1]].into_iter().enumerate() {
        if out[2 + side] {
            consider(
                [0.0, v],
                [1.0, 0.0],
                larger(lo[0], v - du),
                smaller(hi[0], v - dl),
            );
        }
    }
    for (side, d) in [dl, du].into_iter().enumerate() {
        if out[4 + side] {
            consider(
                [0.0, d],
                [1.0, 1.0],
                larger(lo[0], lo[1] - d),
                smaller(hi[0], hi[1] - d),
            );
        }
    }
    if found.1 < best {
        LeafOutcome::Solved(found.0, found.1)
    } else {
        LeafOutcome::Skipped
    }
}

// max / min without NaN handling (the leaves' data are finite or ±∞)
fn larger(a: f64, b: f64) -> f64 {
    if a > b {
        a
    } else {
        b
    }
}

fn smaller(a: f64, b: f64) -> f64 {
    if a < b {
        a
    } else {
        b
    }
}

/// The minimiser of a two-command leaf's QP on `z = p0 + s·dir`,
/// `s ∈ [tl, tu]` (finite, `tl <= tu`), and its value; on a flat edge the
/// lower end unless the upper is lower.
fn edge(leaf: &Leaf, p0: [f64; 2], dir: [f64; 2], tl: f64, tu: f64) -> ([f64; K], f64) {
    let g = &leaf.g_h;
    let gd = [
        g[0][0] * dir[0] + g[0][1] * dir[1],
        g[1][0] * dir[0] + g[1][1] * dir[1],
    ];
    // q(p0 + s dir) = q(p0) + s·bb + ½s²·aa
    let aa = dir[0] * gd[0] + dir[1] * gd[1];
    let gp0 = g[0][0] * p0[0] + g[0][1] * p0[1] + leaf.g_f[0];
    let gp1 = g[1][0] * p0[0] + g[1][1] * p0[1] + leaf.g_f[1];
    let bb = dir[0] * gp0 + dir[1] * gp1;
    let s = if aa > 0.0 {
        (-bb / aa).clamp(tl, tu)
    } else if tu * (bb + 0.5 * aa * tu) < tl * (bb + 0.5 * aa * tl) {
        tu
    } else {
        tl
    };
    let z = commands([p0[0] + s * dir[0], p0[1] + s * dir[1]]);
    (z, leaf.value::<2>(&z))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A uniform number in `[0, 1)` of a splitmix64 stream.
    pub(super) fn r01(state: &mut u64) -> f64 {
        *state = state.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = *state;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    }

    /// The whole leaf's Floyd–Warshall, all pairs, phase by phase.
    fn floyd_warshall_box<const HC: usize>(leaf: &Leaf) -> Option<([f64; K], [f64; K])> {
        let o = HC;
        let mut dist = [[f64::INFINITY; K + 1]; K + 1];
        for i in 0..HC {
            dist[i][i] = 0.0;
            dist[o][i] = leaf.hi[i];
            dist[i][o] = -leaf.lo[i];
            for j in 0..i {
                dist[j][i] = leaf.du[i][j];
                dist[i][j] = -leaf.dl[i][j];
            }
        }
        dist[o][o] = 0.0;
        for t in 0..=HC {
            let through = dist[t];
            for row in dist[..=HC].iter_mut() {
                let at = row[t];
                for (d, &tb) in row[..=HC].iter_mut().zip(&through[..=HC]) {
                    if at + tb < *d {
                        *d = at + tb;
                    }
                }
            }
        }
        let (mut lo, mut hi) = ([0.0; K], [0.0; K]);
        for i in 0..HC {
            (lo[i], hi[i]) = (-dist[i][o], dist[o][i]);
            if lo[i] > hi[i] {
                return None;
            }
        }
        Some((lo, hi))
    }

    /// The rows of move `i` of a random leaf around a point `z*` (tenths:
    /// sums of them round), gaps of 0 to 0.3, some pairs without rows, and
    /// one row in 30 moved by 0.35 (empty leaves, negative cycles).
    fn random_move(leaf: &mut Leaf, z_star: &mut [f64; K], i: usize, s: &mut u64) {
        let tenth = |s: &mut u64, n: f64| (r01(s) * n).floor() * 0.1;
        let gap = |s: &mut u64| tenth(s, 4.0) + if r01(s) < 1.0 / 30.0 { -0.35 } else { 0.0 };
        z_star[i] = tenth(s, 20.0) - 1.0;
        (leaf.lo[i], leaf.hi[i]) = (z_star[i] - gap(s), z_star[i] + gap(s));
        for j in 0..i {
            (leaf.dl[i][j], leaf.du[i][j]) = if r01(s) < 0.4 {
                (f64::NEG_INFINITY, f64::INFINITY)
            } else {
                let d = z_star[i] - z_star[j];
                (d - gap(s), d + gap(s))
            };
        }
    }

    /// The box built command by command along random depth-first changes
    /// (move `d` and those after it drawn again, as the walk does) is the
    /// whole leaf's Floyd–Warshall box to the bit, empty or not.
    #[test]
    fn paths_along_the_walk_are_the_leaf_floyd_warshall() {
        const HC: usize = 6;
        let mut s = 11u64;
        let (mut leaf, mut paths, mut z_star) = (Leaf::EMPTY, Paths::EMPTY, [0.0; K]);
        for i in 0..HC {
            random_move(&mut leaf, &mut z_star, i, &mut s);
        }
        let (mut empty, mut inexact) = (0, 0);
        for _ in 0..20_000 {
            let d = (r01(&mut s) * HC as f64) as usize;
            for i in d..HC {
                random_move(&mut leaf, &mut z_star, i, &mut s);
            }
            paths.changed(d);
            let bits = |b: Option<([f64; K], [f64; K])>| {
                b.map(|(lo, hi)| (lo.map(f64::to_bits), hi.map(f64::to_bits)))
            };
            let reference = floyd_warshall_box::<HC>(&leaf);
            assert_eq!(bits(paths.implied_box::<HC>(&leaf)), bits(reference));
            match reference {
                None => empty += 1,
                // a distance that is no multiple of a tenth: rounded sums
                Some((lo, hi)) => {
                    let off = |v: f64| (v * 10.0 - (v * 10.0).round()).abs() > 0.0;
                    inexact += usize::from(lo[..HC].iter().chain(&hi[..HC]).any(|&v| off(v)));
                }
            }
        }
        // both kinds of leaf, and distances whose rounding the order of
        // the sums decides
        assert!(empty > 1000 && 20_000 - empty > 1000, "{empty} empty");
        assert!(inexact > 1000, "{inexact} inexact");
    }
}
