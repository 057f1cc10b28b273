//! The constraint rows of the GPC QP (4.59–4.66): only for limits that are
//! finite and can bind, built once per model, and their right-hand sides per
//! sample.
//!
//! Over `x = (Δv_f, s)` (the slack `s` only with output rows), the general
//! rows come in four blocks, in this order, each present or absent as a
//! whole:
//!
//! ```text
//! v_max:   C_{1/Δ} Δv_f       ≤ v_max − v(k−1)      (hc rows, 4.62)
//! v_min:  −C_{1/Δ} Δv_f       ≤ v(k−1) − v_min      (hc rows)
//! y_max:   H Δv_f − s          ≤ y_max − f           (hp rows, 4.66)
//! y_min:  −H Δv_f − s          ≤ f − y_min           (hp rows)
//! ```
//!
//! with `C_{1/Δ}` lower triangular ones (`v(k+i) − v(k−1) = Σ_{l ≤ i} Δv(k+l)`);
//! the rate limit `|Δv(k+i)| ≤ dv_max` is the QP's simple bounds, `s ≥ 0`
//! its lower bound.
//!
//! A row that the rate bounds imply gets `b = +∞` (the QP skips it): the
//! upper amplitude row `i` when `(i+1)·dv_max ≤ v_max − v(k−1)`, the upper
//! output row `r` when `dv_max·Σ_j |H_rj| ≤ y_max − f_r`, the lower ones
//! alike, and every row of an infinite limit. A block whose rows are all
//! implied is left out of the matrix — the feasible set, hence the
//! solution, is the same, and the QP is smaller (its set-up and every
//! iteration scale with the row count). The matrix, and with it the QP's
//! factorisation, changes only when the model changes (then it holds the
//! blocks that can bind at that sample) or when a block it lacks can bind
//! (then that block is added): at most four times per model, and never in a
//! steady state.

use nalgebra::DMatrix;

use crate::Limits;

pub(crate) const V_MAX: usize = 0;
pub(crate) const V_MIN: usize = 1;
const Y_MAX: usize = 2;
const Y_MIN: usize = 3;

/// Which of the four row blocks (`v_max`, `v_min`, `y_max`, `y_min`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub(crate) struct Blocks([bool; 4]);

impl Blocks {
    /// Whether `x` carries the slack `s` (some output block present).
    pub(crate) fn slack(&self) -> bool {
        self.0[Y_MAX] || self.0[Y_MIN]
    }

    /// Number of variables.
    pub(crate) fn n(&self, hc: usize) -> usize {
        hc + usize::from(self.slack())
    }

    fn len(block: usize, hc: usize, hp: usize) -> usize {
        if block < Y_MAX {
            hc
        } else {
            hp
        }
    }

    /// Number of general rows.
    pub(crate) fn m(&self, hc: usize, hp: usize) -> usize {
        (0..4)
            .filter(|&b| self.0[b])
            .map(|b| Blocks::len(b, hc, hp))
            .sum()
    }

    fn contains(&self, other: Blocks) -> bool {
        let [a, b] = [self.0, other.0];
        (a[0] || !b[0]) && (a[1] || !b[1]) && (a[2] || !b[2]) && (a[3] || !b[3])
    }

    fn union(&self, other: Blocks) -> Blocks {
        Blocks(std::array::from_fn(|b| self.0[b] || other.0[b]))
    }
}

/// A constraint of the QP independent of which blocks are present, so that
/// a warm start survives a change of the matrix.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Slot {
    /// Row `pos` of a block (move `pos` or prediction `pos`).
    Row { block: usize, pos: usize },
    /// The lower bound of variable `i` (`i = hc`: the slack).
    Lower(usize),
    /// The upper bound of variable `i`.
    Upper(usize),
}

/// The rows of the present blocks for one model (column-major `m × n`) and
/// `Σ_j |H_rj|`, how far the rate bounds can move each prediction per unit
/// of `dv_max`.
#[derive(Debug, Clone)]
pub(crate) struct Rows {
    hc: usize,
    hp: usize,
    blocks: Blocks,
    /// Where each block starts in the rows (an absent one is empty), and
    /// `m` at the end; `n`.
    start: [usize; 5],
    n: usize,
    a: Vec<f64>,
    h_abs: Vec<f64>,
    /// Where [`Rows::rhs_and_binding_to`] writes the rows of an absent
    /// output block.
    spare: Vec<f64>,
}

impl Rows {
    /// Storage for all four blocks.
    pub(crate) fn new(hc: usize, hp: usize) -> Result<Rows, crate::Error> {
        Ok(Rows {
            hc,
            hp,
            blocks: Blocks::default(),
            start: [0; 5],
            n: hc,
            a: dense_kernels::try_filled((2 * hc + 2 * hp) * (hc + 1), 0.0)?,
            h_abs: dense_kernels::try_filled(hp, 0.0)?,
            spare: dense_kernels::try_filled(dense_kernels::try_size(2, hp)?, 0.0)?,
        })
    }

    /// The blocks in the matrix.
    pub(crate) fn blocks(&self) -> Blocks {
        self.blocks
    }

    /// `Σ_j |H_rj|` of a new model `h` (hp × hc); the matrix itself follows
    /// in [`Rows::build`].
    pub(crate) fn set_model(&mut self, h: &DMatrix<f64>) {
        self.h_abs.fill(0.0);
        for hj in h.as_slice().chunks_exact(self.hp) {
            for (s, x) in self.h_abs.iter_mut().zip(hj) {
                *s += x.abs();
            }
        }
    }

    /// The blocks the matrix must hold for `binding` (from [`Rows::rhs_and_binding_to`]): `None`
    /// if it already holds them (`valid`: built for the current model),
    /// else the new set (after a model change exactly the binding blocks,
    /// otherwise the present ones plus the binding).
    pub(crate) fn needs(&self, binding: Blocks, valid: bool) -> Option<Blocks> {
        if !valid {
            Some(binding)
        } else if !self.blocks.contains(binding) {
            Some(self.blocks.union(binding))
        } else {
            None
        }
    }

    /// Writes the rows of `blocks` from `h` (hp × hc).
    pub(crate) fn build(&mut self, blocks: Blocks, h: &DMatrix<f64>) {
        let (hc, hp) = (self.hc, self.hp);
        let (m, n) = (blocks.m(hc, hp), blocks.n(hc));
        self.blocks = blocks;
        self.n = n;
        for b in 0..4 {
            let len = if blocks.0[b] {
                Blocks::len(b, hc, hp)
            } else {
                0
            };
            self.start[b + 1] = self.start[b] + len;
        }
        let a = &mut self.a[..m * n];
        a.fill(0.0);
        let hs = h.as_slice();
        let mut o = 0;
        let mut o_out = m;
        for b in (0..4).filter(|&b| blocks.0[b]) {
            for (j, col) in a.chunks_exact_mut(m).take(hc).enumerate() {
                let rows = &mut col[o..o + Blocks::len(b, hc, hp)];
                let hj = &hs[j * hp..(j + 1) * hp];
                match b {
                    V_MAX => rows[j..].fill(1.0),
                    V_MIN => rows[j..].fill(-1.0),
                    Y_MAX => rows.copy_from_slice(hj),
                    _ => rows.iter_mut().zip(hj).for_each(|(r, &x)| *r = -x),
                }
            }
            if b >= Y_MAX {
                o_out = o_out.min(o);
            }
            o += Blocks::len(b, hc, hp);
        }
        if blocks.slack() {
            a[hc * m + o_out..].fill(-1.0);
        }
    }

    /// The matrix, column-major `m × n`.
    pub(crate) fn a(&self) -> &[f64] {
        &self.a[..self.start[4] * self.n]
    }

    /// Number of general rows of the present blocks.
    pub(crate) fn m(&self) -> usize {
        self.start[4]
    }

    /// The right-hand sides of the present blocks into `b` (length at
    /// least `m`) — the room each limit leaves, `+∞` for a row the rate
    /// bounds imply and for every row of an infinite limit — and, from the
    /// same pass over the free response `free`, the blocks of finite limits
    /// with a row that the rate bounds do not imply, for `limits` and
    /// `v(k−1) = v`. `O(hp)`. With dv_max = ∞ the reach is ∞ (or NaN for a
    /// zero row of H) and never implied, so nothing is dropped.
    pub(crate) fn rhs_and_binding_to(
        &mut self,
        limits: &Limits,
        v: f64,
        free: &[f64],
        b: &mut [f64],
    ) -> Blocks {
        let dv = limits.dv_max;
        let mut binding = [false; 4];
        for (block, lim, room) in [
            (V_MAX, limits.v_max, limits.v_max - v),
            (V_MIN, limits.v_min, v - limits.v_min),
        ] {
            // Row i reaches (i+1)·dv_max: the last one binds first.
            binding[block] = lim.is_finite() && !implied(self.hc as f64 * dv, room);
            if self.blocks.0[block] {
                let out = &mut b[self.start[block]..self.start[block + 1]];
                for (i, o) in out.iter_mut().enumerate() {
                    *o = keep(room, (i + 1) as f64 * dv);
                }
            }
        }
        // Both output blocks in one pass; an absent block's right-hand
        // sides go to `spare`.
        let (b_up, b_lo) = b.split_at_mut(self.start[Y_MIN]);
        let (s_up, s_lo) = self.spare.split_at_mut(self.hp);
        let out_up = if self.blocks.0[Y_MAX] {
            &mut b_up[self.start[Y_MAX]..]
        } else {
            s_up
        };
        let out_lo = if self.blocks.0[Y_MIN] {
            &mut b_lo[..self.hp]
        } else {
            s_lo
        };
        let (mut up, mut lo) = (false, false);
        let rows = out_up.iter_mut().zip(out_lo.iter_mut());
        for ((ou, ol), (&f, &ha)) in rows.zip(free.iter().zip(&self.h_abs)) {
            let (room_up, room_lo, reach) = (limits.y_max - f, f - limits.y_min, ha * dv);
            up |= !implied(reach, room_up);
            lo |= !implied(reach, room_lo);
            *ou = keep(room_up, reach);
            *ol = keep(room_lo, reach);
        }
        binding[Y_MAX] = limits.y_max.is_finite() && up;
        binding[Y_MIN] = limits.y_min.is_finite() && lo;
        Blocks(binding)
    }

    /// The constraint `j` of the QP numbering (`ConstraintIndex`, no
    /// equalities) of the present blocks.
    fn slot(&self, j: usize) -> Slot {
        let (m, n) = (self.start[4], self.n);
        if j >= m {
            let k = j - m;
            return if k < n {
                Slot::Lower(k)
            } else {
                Slot::Upper(k - n)
            };
        }
        let block = (0..4)
            .find(|&b| j < self.start[b + 1])
            .expect("a row index below m");
        Slot::Row {
            block,
            pos: j - self.start[block],
        }
    }

    /// The index of `slot` in the QP numbering of the present blocks, if
    /// it is present.
    pub(crate) fn index(&self, slot: Slot) -> Option<usize> {
        let (m, n) = (self.start[4], self.n);
        match slot {
            Slot::Row { block, pos } => self.blocks.0[block].then_some(self.start[block] + pos),
            Slot::Lower(i) => (i < n).then_some(m + i),
            Slot::Upper(i) => (i < n).then_some(m + n + i),
        }
    }

    /// The blocks present as one word of a saved state: 16 plus a bit per
    /// block when the rows are built for the current model (`valid`), 32
    /// plus the bits when the model has changed since. Stale blocks still
    /// count: they bound the next warm start's length ([`Rows::shift_slots`]
    /// reads `n`, which a slack block makes `hc + 1`) until a QP builds the
    /// rows anew. State format 7 wrote 0 for stale rows, and a restored
    /// controller kept one warm slot fewer than the saved one (the
    /// `capi_step` fuzz target, `restart_exact.rs`).
    pub(crate) fn blocks_code(&self, valid: bool) -> f64 {
        let bits = (0..4)
            .filter(|&b| self.blocks.0[b])
            .map(|b| 1 << b)
            .sum::<usize>();
        let base = if valid { 16 } else { 32 };
        (base + bits) as f64
    }

    /// The blocks [`Rows::blocks_code`] wrote and whether they were built
    /// for the model (`Some(None)`: the word 0 of format 7, stale blocks
    /// not recorded), or `None` for a word it cannot have written.
    pub(crate) fn blocks_of_code(code: f64) -> Option<Option<(Blocks, bool)>> {
        if code == 0.0 {
            return Some(None);
        }
        if !(16.0..48.0).contains(&code) || code.fract() != 0.0 {
            return None;
        }
        let (valid, bits) = ((code as usize) < 32, code as usize % 16);
        let blocks = Blocks(std::array::from_fn(|b| bits & (1 << b) != 0));
        Some(Some((blocks, valid)))
    }

    /// The slot whose [`Slot::code`] is `code`, if it is one of these rows'
    /// horizons.
    pub(crate) fn slot_of_code(&self, code: f64) -> Option<Slot> {
        Slot::from_code(code, self.hc, self.hp)
    }

    /// The active set `active` (QP numbering) moved one sample on, as the
    /// next sample's warm start ([`Rows::shift_slots`]).
    pub(crate) fn shift_active_set(&self, active: &[usize], out: &mut [Slot]) -> usize {
        self.shift_slots(active.iter().map(|&j| self.slot(j)), out)
    }

    /// The constraints `slots` moved one sample on: the constraint on move
    /// `i + 1` (rate bound, amplitude row) or prediction `r + 1` (output
    /// row) becomes the one on `i` (`r`); constraints on move 0 or
    /// prediction 0 are dropped; the slack's bound is kept; then the
    /// constraints on the last move or prediction are also kept where they
    /// are (the new last move continues the old one: a saturated plan stays
    /// saturated). At most `n` slots (no working set holds more), written to
    /// `out`; returns their count.
    pub(crate) fn shift_slots<I>(&self, slots: I, out: &mut [Slot]) -> usize
    where
        I: Iterator<Item = Slot> + Clone,
    {
        let (hc, hp) = (self.hc, self.hp);
        let cap = self.n.min(out.len());
        let mut count = 0;
        for last in [false, true] {
            for slot in slots.clone() {
                let (pos, len) = match slot {
                    Slot::Row { block, pos } => (pos, Blocks::len(block, hc, hp)),
                    Slot::Lower(i) | Slot::Upper(i) if i == hc => (1, 0),
                    Slot::Lower(i) | Slot::Upper(i) => (i, hc),
                };
                let next = match (last, len) {
                    (false, 0) => Some(slot),
                    (false, _) => (pos > 0).then(|| shifted(slot, pos - 1)),
                    (true, _) => (pos + 1 == len).then_some(slot),
                };
                if let Some(s) = next {
                    if count == cap {
                        return count;
                    }
                    out[count] = s;
                    count += 1;
                }
            }
        }
        count
    }
}

/// Whether a row whose farthest reach under the rate bounds is `reach`
/// always holds with `room` left (false for a NaN reach).
fn implied(reach: f64, room: f64) -> bool {
    reach <= room
}

/// The right-hand side of a row: `room`, or `+∞` (skipped by the QP) when
/// the rate bounds imply it.
fn keep(room: f64, reach: f64) -> f64 {
    if implied(reach, room) {
        f64::INFINITY
    } else {
        room
    }
}

/// `slot` moved to position `pos` of its block (or variable `pos`).
impl Slot {
    /// The slot as one word of a saved state, an integer below 2⁵³:
    /// `3·(block + 4·pos)` for a row, `3i + 1` for a lower bound, `3i + 2`
    /// for an upper bound.
    pub(crate) fn code(self) -> f64 {
        let code = match self {
            Slot::Row { block, pos } => 3 * (block + 4 * pos),
            Slot::Lower(i) => 3 * i + 1,
            Slot::Upper(i) => 3 * i + 2,
        };
        code as f64
    }

    /// The slot [`Slot::code`] wrote, if `code` is one of a GPC with
    /// horizons `hc`, `hp` (a row within its block, a variable up to the
    /// slack's index `hc`); `None` for any other value.
    fn from_code(code: f64, hc: usize, hp: usize) -> Option<Slot> {
        if !(0.0..=(1u64 << 53) as f64).contains(&code) || code.fract() != 0.0 {
            return None;
        }
        let code = code as usize;
        let (kind, rest) = (code % 3, code / 3);
        match kind {
            0 => {
                let (block, pos) = (rest % 4, rest / 4);
                (pos < Blocks::len(block, hc, hp)).then_some(Slot::Row { block, pos })
            }
            1 => (rest <= hc).then_some(Slot::Lower(rest)),
            _ => (rest <= hc).then_some(Slot::Upper(rest)),
        }
    }
}

fn shifted(slot: Slot, pos: usize) -> Slot {
    match slot {
        Slot::Row { block, .. } => Slot::Row { block, pos },
        Slot::Lower(_) => Slot::Lower(pos),
        Slot::Upper(_) => Slot::Upper(pos),
    }
}
