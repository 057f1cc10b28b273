//! `L D Lᵀ` factor of the Gram matrix `G = M_W M_Wᵀ` of the working set,
//! updated by one row at a time (append, delete) in `O(k²)`.
//!
//! Storage is fixed at construction: `L` row-major with stride `cap`, unit
//! diagonal implied.

use dense_kernels::{axpy, dot_serial_tail};

use crate::qp::{size_product, try_filled, QpError};

#[derive(Debug, Clone)]
pub(crate) struct GramLdl {
    cap: usize,
    k: usize,
    l: Vec<f64>,
    d: Vec<f64>,
    tmp: Vec<f64>,
}

impl GramLdl {
    pub(crate) fn new(cap: usize) -> Result<Self, QpError> {
        Ok(Self {
            cap,
            k: 0,
            l: try_filled(size_product(cap, cap)?, 0.0)?,
            d: try_filled(cap, 0.0)?,
            tmp: try_filled(cap, 0.0)?,
        })
    }

    pub(crate) fn clear(&mut self) {
        self.k = 0;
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
    }

    /// Deletes row and column `r`: the trailing block gets the rank-one
    /// update `L₂₂D₂L₂₂ᵀ + d_r ℓ ℓᵀ` (Gill, Golub, Murray & Saunders, method
    /// C1), then rows and columns shift up.
    pub(crate) fn remove(&mut self, r: usize) {
        let k = self.k;
        let c = self.cap;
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
