//! `L D Lᵀ` factor of the Gram matrix `G = M_W M_Wᵀ` of the working set,
//! updated by one row at a time (append, delete) in `O(k²)`.
//!
//! Storage is fixed at construction: `L` row-major with stride `cap`, unit
//! diagonal implied.
//!
//! The forward substitution `y = L⁻¹ r` of the last [`GramLdl::solve_kept`]
//! is kept: its entry `i` depends only on rows `..=i` of `L` and of `r`,
//! which an append leaves alone and a deletion at `p` leaves alone before
//! `p`, so the next solve with the same right-hand side entries forms only
//! the entries after them (DAQP's reuse of its forward solve), bit for bit
//! as a full solve would.

use dense_kernels::{axpy, dot_serial_tail};

use crate::qp::{size_product, try_filled, QpError};

#[derive(Debug, Clone)]
pub(crate) struct GramLdl {
    cap: usize,
    k: usize,
    l: Vec<f64>,
    d: Vec<f64>,
    tmp: Vec<f64>,
    // y = L⁻¹ r of the last `solve_kept`, valid in its first `fwd_ok` entries
    fwd: Vec<f64>,
    fwd_ok: usize,
}

impl GramLdl {
    pub(crate) fn new(cap: usize) -> Result<Self, QpError> {
        Ok(Self {
            cap,
            k: 0,
            l: try_filled(size_product(cap, cap)?, 0.0)?,
            d: try_filled(cap, 0.0)?,
            tmp: try_filled(cap, 0.0)?,
            fwd: try_filled(cap, 0.0)?,
            fwd_ok: 0,
        })
    }

    pub(crate) fn clear(&mut self) {
        self.k = 0;
        self.fwd_ok = 0;
    }

    /// Forgets the kept forward substitution (its right-hand side changes).
    pub(crate) fn forget_forward(&mut self) {
        self.fwd_ok = 0;
    }

    pub(crate) fn len(&self) -> usize {
        self.k
    }

    /// Appends the row/column `[g; gamma]` and returns the new pivot
    /// `D_k = gamma − ℓᵀ D ℓ` (zero when the new row is dependent). The caller
    /// undoes it with [`GramLdl::pop`] if it rejects the pivot.
    pub(crate) fn push(&mut self, g: &[f64], gamma: f64) -> f64 {
        let k = self.k;
        debug_assert!(k < self.cap && g.len() == k);
        let c = self.cap;
        let mut dk = gamma;
        for i in 0..k {
            let row = &self.l[i * c..i * c + i];
            let mut y = g[i];
            for (lij, tj) in row.iter().zip(&self.tmp[..i]) {
                y -= lij * tj;
            }
            self.tmp[i] = y;
            let li = y / self.d[i];
            self.l[k * c + i] = li;
            dk -= y * li;
        }
        self.d[k] = dk;
        self.k = k + 1;
        dk
    }

    /// Drops the last row (undo of a rejected [`GramLdl::push`]).
    pub(crate) fn pop(&mut self) {
        self.k -= 1;
        self.fwd_ok = self.fwd_ok.min(self.k);
    }

    /// Deletes row and column `r`: the trailing block gets the rank-one
    /// update `L₂₂D₂L₂₂ᵀ + d_r ℓ ℓᵀ` (Gill, Golub, Murray & Saunders, method
    /// C1), then rows and columns shift up.
    pub(crate) fn remove(&mut self, r: usize) {
        let k = self.k;
        let c = self.cap;
        self.fwd_ok = self.fwd_ok.min(r);
        let mut alpha = self.d[r];
        for i in r + 1..k {
            self.tmp[i] = self.l[i * c + r];
        }
        for j in r + 1..k {
            let p = self.tmp[j];
            let dj = self.d[j];
            let dbar = dj + alpha * p * p;
            let beta = p * alpha / dbar;
            alpha *= dj / dbar;
            self.d[j] = dbar;
            for i in j + 1..k {
                self.tmp[i] -= p * self.l[i * c + j];
                self.l[i * c + j] += beta * self.tmp[i];
            }
        }
        for i in r + 1..k {
            for j in 0..r {
                self.l[(i - 1) * c + j] = self.l[i * c + j];
            }
            for j in r + 1..i {
                self.l[(i - 1) * c + j - 1] = self.l[i * c + j];
            }
            self.d[i - 1] = self.d[i];
        }
        self.k = k - 1;
    }

    /// Smallest pivot of `D` (1 for an empty factor).
    pub(crate) fn min_pivot(&self) -> f64 {
        self.d[..self.k].iter().fold(1.0f64, |s, &v| s.min(v))
    }

    /// Solves `G y = rhs` in place.
    pub(crate) fn solve_mut(&self, y: &mut [f64]) {
        self.solve_leading_mut(self.k, y);
    }

    /// Solves `G₁₁ y = rhs` with the leading `k×k` block of `G`, in place.
    pub(crate) fn solve_leading_mut(&self, k: usize, y: &mut [f64]) {
        let c = self.cap;
        let y = &mut y[..k];
        // L y = rhs by rows, then D, then Lᵀ y = · by rows of L (as axpys)
        for i in 1..k {
            let (done, rest) = y.split_at_mut(i);
            rest[0] -= dot_serial_tail(&self.l[i * c..i * c + i], done);
        }
        for (yi, di) in y.iter_mut().zip(&self.d[..k]) {
            *yi /= di;
        }
        for j in (1..k).rev() {
            let (head, tail) = y.split_at_mut(j);
            axpy(-tail[0], &self.l[j * c..j * c + j], head);
        }
    }

    /// Solves `G y = r` into `y` (`k` long) with `r_t = rhs(t)`, where the
    /// entries `r_t` before those changed since the last call (by the
    /// factor's updates, or [`GramLdl::forget_forward`]) are as then; the
    /// same operations as [`GramLdl::solve_mut`] on `r`.
    pub(crate) fn solve_kept(&mut self, rhs: impl Fn(usize) -> f64, y: &mut [f64]) {
        let (k, c) = (self.k, self.cap);
        let fwd = &mut self.fwd[..k];
        for i in self.fwd_ok.min(k)..k {
            let (done, rest) = fwd.split_at_mut(i);
            rest[0] = rhs(i);
            if i > 0 {
                rest[0] -= dot_serial_tail(&self.l[i * c..i * c + i], done);
            }
        }
        self.fwd_ok = k;
        let y = &mut y[..k];
        for ((yi, fi), di) in y.iter_mut().zip(&*fwd).zip(&self.d[..k]) {
            *yi = fi / di;
        }
        for j in (1..k).rev() {
            let (head, tail) = y.split_at_mut(j);
            axpy(-tail[0], &self.l[j * c..j * c + j], head);
        }
    }

    /// Replaces the last pivot by a more accurately computed value.
    pub(crate) fn set_last_pivot(&mut self, d: f64) {
        self.d[self.k - 1] = d;
    }

    /// Length of a [`GramLdl::save_to`] record for a factor of capacity
    /// `cap`: the pivots and the strict lower triangle of `L`.
    pub(crate) fn record_len(cap: usize) -> usize {
        cap + cap * (cap - 1) / 2
    }

    /// Writes the factor (pivots, then the rows of `L`) into `out`
    /// ([`GramLdl::record_len`] long or more).
    pub(crate) fn save_to(&self, out: &mut [f64]) {
        let (k, c) = (self.k, self.cap);
        out[..k].copy_from_slice(&self.d[..k]);
        let mut at = k;
        for i in 1..k {
            out[at..at + i].copy_from_slice(&self.l[i * c..i * c + i]);
            at += i;
        }
    }

    /// The factor of `k` rows written by [`GramLdl::save_to`].
    pub(crate) fn restore_from(&mut self, k: usize, rec: &[f64]) {
        let c = self.cap;
        self.d[..k].copy_from_slice(&rec[..k]);
        let mut at = k;
        for i in 1..k {
            self.l[i * c..i * c + i].copy_from_slice(&rec[at..at + i]);
            at += i;
        }
        self.k = k;
        self.fwd_ok = 0;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Deterministic pseudo-random numbers in [-1, 1).
    fn lcg(state: &mut u64) -> f64 {
        *state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((*state >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
    }

    fn gram(rows: &[Vec<f64>]) -> Vec<Vec<f64>> {
        rows.iter()
            .map(|a| {
                rows.iter()
                    .map(|b| a.iter().zip(b).map(|(x, y)| x * y).sum())
                    .collect()
            })
            .collect()
    }

    fn reconstruct(f: &GramLdl) -> Vec<Vec<f64>> {
        let k = f.k;
        let l = |i: usize, j: usize| -> f64 {
            if i == j {
                1.0
            } else if j < i {
                f.l[i * f.cap + j]
            } else {
                0.0
            }
        };
        (0..k)
            .map(|i| {
                (0..k)
                    .map(|j| (0..k).map(|t| l(i, t) * f.d[t] * l(j, t)).sum())
                    .collect()
            })
            .collect()
    }

    #[test]
    fn push_remove_matches_gram_of_remaining_rows() {
        let mut s = 7u64;
        for trial in 0..50 {
            let n = 6;
            let mut rows: Vec<Vec<f64>> = (0..n)
                .map(|_| (0..n).map(|_| lcg(&mut s)).collect())
                .collect();
            let mut f = GramLdl::new(n + 1).unwrap();
            for i in 0..n {
                let g: Vec<f64> = (0..i)
                    .map(|j| rows[j].iter().zip(&rows[i]).map(|(a, b)| a * b).sum())
                    .collect();
                let gamma: f64 = rows[i].iter().map(|a| a * a).sum();
                assert!(f.push(&g, gamma) > 0.0);
            }
            let r = trial % n;
            f.remove(r);
            rows.remove(r);
            let g = gram(&rows);
            let gr = reconstruct(&f);
            for i in 0..n - 1 {
                for j in 0..n - 1 {
                    assert!((g[i][j] - gr[i][j]).abs() < 1e-12, "{i} {j}");
                }
            }
            let mut y: Vec<f64> = (0..n - 1).map(|_| lcg(&mut s)).collect();
            let rhs = y.clone();
            f.solve_mut(&mut y);
            for i in 0..n - 1 {
                let gy: f64 = (0..n - 1).map(|j| g[i][j] * y[j]).sum();
                assert!((gy - rhs[i]).abs() < 1e-9);
            }
        }
    }

    /// `solve_kept` through a random sequence of appends and deletions, its
    /// right-hand side entries following the rows (as `−d_W` follows the
    /// working set): the same bits as a full `solve_mut` every time.
    #[test]
    fn kept_forward_substitution_equals_the_full_solve() {
        let mut s = 3u64;
        let n = 7;
        let rows: Vec<Vec<f64>> = (0..2 * n)
            .map(|_| (0..n).map(|_| lcg(&mut s)).collect())
            .collect();
        let rhs: Vec<f64> = (0..2 * n).map(|_| lcg(&mut s)).collect();
        let dot = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(x, y)| x * y).sum::<f64>();
        let mut f = GramLdl::new(n + 1).unwrap();
        let mut set: Vec<usize> = Vec::new();
        let (mut kept, mut full) = (vec![0.0; n + 1], vec![0.0; n + 1]);
        let mut removed = 0;
        for step in 0..400 {
            let free: Vec<usize> = (0..2 * n).filter(|j| !set.contains(j)).collect();
            let push = set.len() < 2 || (set.len() < n && lcg(&mut s) > -0.3);
            if push {
                let j = free[(step * 5) % free.len()];
                let g: Vec<f64> = set.iter().map(|&w| dot(&rows[w], &rows[j])).collect();
                f.push(&g, dot(&rows[j], &rows[j]));
                set.push(j);
            } else {
                let r = (step * 3) % set.len();
                f.remove(r);
                set.remove(r);
                removed += 1;
            }
            if step % 7 == 3 {
                // a new right-hand side forgets the kept substitution
                f.forget_forward();
            }
            let k = set.len();
            f.solve_kept(|t| rhs[set[t]], &mut kept[..k]);
            for t in 0..k {
                full[t] = rhs[set[t]];
            }
            f.solve_mut(&mut full[..k]);
            for t in 0..k {
                assert_eq!(kept[t].to_bits(), full[t].to_bits(), "step {step}");
            }
        }
        assert!(removed > 50, "{removed}");
    }

    #[test]
    fn dependent_row_gives_zero_pivot() {
        let rows = [
            vec![1.0, 0.0, 0.0],
            vec![0.0, 1.0, 0.0],
            vec![2.0, -3.0, 0.0],
        ];
        let mut f = GramLdl::new(4).unwrap();
        for i in 0..3 {
            let g: Vec<f64> = (0..i)
                .map(|j| rows[j].iter().zip(&rows[i]).map(|(a, b)| a * b).sum())
                .collect();
            let gamma: f64 = rows[i].iter().map(|a| a * a).sum();
            let piv = f.push(&g, gamma);
            if i == 2 {
                assert!(piv.abs() < 1e-12);
            }
        }
    }
}
