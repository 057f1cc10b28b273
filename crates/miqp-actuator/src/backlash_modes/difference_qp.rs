//! A pending leaf's QP (`hc >= 3`) by a primal active-set method that
//! uses the form of its rows: every one is a bound on a command or on a
//! difference of two,
//!
//! ```text
//! min ½zᵀGz + gᵀz   s.t.  s (z_i − z_j) <= b   (z_K = 0: a bound row),
//! ```
//!
//! so a working set is a graph on the commands and the origin `K`, and
//! linearly independent exactly when it is a forest. Its equality QP then
//! moves each tree not holding the origin as one (`z + N y`, `N` the trees'
//! indicator columns), by the Newton step of the reduced `NᵀGN y = −Nᵀ∇J`
//! (a tree holding the origin is fixed), and its multipliers solve
//! `∇J + Σ_W λ_c a_c = 0` leaf to root along each tree. A blocking row joins
//! two trees (it is independent of the working set: it moves along the
//! step), so the working set stays a forest. From a feasible point the
//! iterates stay feasible and the cost decreases; at the equality QP's
//! minimiser the most negative multiplier below `−ε` leaves the set, and
//! without one the point is the leaf's minimiser (KKT, `G` positive
//! definite). Cycling at a degenerate vertex is not excluded: after
//! `ITERATIONS` the caller falls back to the dense [`crate::QpSolver`].
//!
//! On the worst plans of chapter 5's `system_a_backlash_rate` (6 moves, 40
//! to 52 leaf QPs a plan, `tests/data/backlash_worst_plans.txt`) a leaf's
//! QP costs about 6.6k instructions here, the dense solver's about 36k
//! (its set-up alone, the rows' `R⁻ᵀa`, factors and Gram columns, ~19k).

use super::{newton_point, Leaf, K};

/// Rows of a leaf: two bounds per command, two per pair.
const ROWS: usize = K * (K + 1);
/// Iterations before the fallback (each adds or drops one row; on
/// `system_a_backlash_rate`'s 7900 plans 2.9 a QP on average, 12 at most).
const ITERATIONS: usize = 8 * K;
/// The origin's node.
const O: usize = K;

/// `s (z_i − z_j) <= b`.
#[derive(Clone, Copy)]
struct Row {
    i: usize,
    j: usize,
    s: f64,
    b: f64,
}

/// The minimiser of `leaf`'s QP from `z`, a point meeting its rows (to
/// rounding); `None` at the iteration limit or for a reduced Hessian that
/// is not positive definite (the caller's dense QP decides). `eps`: the
/// multipliers' tolerance (in the gradient's units); `active`: the slack
/// below which a row starts in the working set.
pub(super) fn solve<const HC: usize>(
    leaf: &Leaf,
    z: [f64; K],
    eps: f64,
    active: f64,
) -> Option<[f64; K]> {
    let mut rows = [Row {
        i: 0,
        j: O,
        s: 0.0,
        b: 0.0,
    }; ROWS];
    let mut m = 0;
    let mut push = |i: usize, j: usize, s: f64, b: f64| {
        rows[m] = Row { i, j, s, b };
        m += 1;
    };
    for i in 0..HC {
        push(i, O, 1.0, leaf.hi[i]);
        push(i, O, -1.0, -leaf.lo[i]);
        for j in 0..i {
            if leaf.du[i][j] < f64::INFINITY {
                push(i, j, 1.0, leaf.du[i][j]);
            }
            if leaf.dl[i][j] > f64::NEG_INFINITY {
                push(i, j, -1.0, -leaf.dl[i][j]);
            }
        }
    }
    let g = &leaf.g_h;
    // z and the step with the origin's entry (0)
    let (mut ze, mut pe) = ([0.0; K + 1], [0.0; K + 1]);
    ze[..HC].copy_from_slice(&z[..HC]);
    let (mut w, mut nw) = ([0usize; K], 0);
    let mut in_w = [false; ROWS];
    // the rows active at the start that keep the working set a forest (at
    // an optimum found before, e.g. a tie's, the first multipliers end it)
    let mut label = roots();
    for (c, r) in rows[..m].iter().enumerate() {
        let slack = r.b - r.s * (ze[r.i] - ze[r.j]);
        if slack <= active && label[r.i] != label[r.j] {
            join(&mut label, r);
            in_w[c] = true;
            w[nw] = c;
            nw += 1;
        }
    }
    for _ in 0..ITERATIONS {
        // the trees of the working set: labels, the origin's tree fixed
        let mut label = roots();
        for &c in &w[..nw] {
            join(&mut label, &rows[c]);
        }
        let grad = gradient::<HC>(leaf, &ze);
        // reduced Newton step over the free trees
        let (mut tree, mut nt) = ([usize::MAX; K + 1], 0);
        let mut of = [usize::MAX; K];
        for v in 0..HC {
            let l = label[v];
            if l == O {
                continue;
            }
            if tree[l] == usize::MAX {
                tree[l] = nt;
                nt += 1;
            }
            of[v] = tree[l];
        }
        let (mut a, mut q) = ([[0.0; K]; K], [0.0; K]);
        for i in 0..HC {
            if of[i] == usize::MAX {
                continue;
            }
            q[of[i]] += grad[i];
            for j in 0..HC {
                if of[j] != usize::MAX {
                    a[of[i]][of[j]] += g[i][j];
                }
            }
        }
        let y = newton_point(nt, &a, &q)?;
        for i in 0..HC {
            pe[i] = if of[i] == usize::MAX { 0.0 } else { y[of[i]] };
        }
        // ratio test over the rows outside the working set
        let (mut alpha, mut block) = (1.0, usize::MAX);
        for (c, r) in rows[..m].iter().enumerate() {
            if in_w[c] {
                continue;
            }
            let ap = r.s * (pe[r.i] - pe[r.j]);
            if ap > 0.0 {
                let slack = (r.b - r.s * (ze[r.i] - ze[r.j])).max(0.0);
                if slack < alpha * ap {
                    (alpha, block) = (slack / ap, c);
                }
            }
        }
        for i in 0..HC {
            ze[i] += alpha * pe[i];
        }
        if block != usize::MAX {
            in_w[block] = true;
            w[nw] = block;
            nw += 1;
            continue;
        }
        // the equality QP's minimiser: the multipliers, leaf to root
        let grad = gradient::<HC>(leaf, &ze);
        let lambda = multipliers::<HC>(&rows, &w[..nw], &grad);
        let (mut worst, mut at) = (-eps, usize::MAX);
        for (t, &l) in lambda[..nw].iter().enumerate() {
            if l < worst {
                (worst, at) = (l, t);
            }
        }
        if at == usize::MAX {
            let mut z = [0.0; K];
            z[..HC].copy_from_slice(&ze[..HC]);
            return Some(z);
        }
        in_w[w[at]] = false;
        w.copy_within(at + 1..nw, at);
        nw -= 1;
    }
    None
}

/// Every node its own tree.
fn roots() -> [usize; K + 1] {
    let mut label = [0; K + 1];
    for (v, l) in label.iter_mut().enumerate() {
        *l = v;
    }
    label
}

/// The trees of row `r`'s ends joined (under the origin's label when one
/// holds it, so that the origin's tree keeps `O`).
fn join(label: &mut [usize; K + 1], r: &Row) {
    let (a, b) = (label[r.i], label[r.j]);
    let (keep, gone) = if a == O || b == O {
        (O, if a == O { b } else { a })
    } else {
        (a.min(b), a.max(b))
    };
    for l in label.iter_mut() {
        if *l == gone {
            *l = keep;
        }
    }
}

/// `∇J = Gz + g` (the origin's entry 0).
fn gradient<const HC: usize>(leaf: &Leaf, ze: &[f64; K + 1]) -> [f64; K + 1] {
    let mut grad = [0.0; K + 1];
    for i in 0..HC {
        grad[i] = leaf.g_f[i] + (0..HC).map(|q| leaf.g_h[i][q] * ze[q]).sum::<f64>();
    }
    grad
}

/// `λ` of the working set `w` (a forest) with `∇J + Σ λ_c a_c = 0` at every
/// command: each tree from its root (the origin, else any node) by
/// breadth-first search, then from the last node reached back, each node's
/// residual settled by the row to its parent (`a_c` has `±1` there).
fn multipliers<const HC: usize>(rows: &[Row], w: &[usize], grad: &[f64; K + 1]) -> [f64; K] {
    let nw = w.len();
    let mut seen = [false; K + 1];
    let (mut order, mut n) = ([0usize; K + 1], 0);
    let mut up = [usize::MAX; K + 1];
    let mut used = [false; K];
    for root in std::iter::once(O).chain(0..HC) {
        if seen[root] {
            continue;
        }
        seen[root] = true;
        order[n] = root;
        n += 1;
        let mut head = n - 1;
        while head < n {
            let u = order[head];
            head += 1;
            for t in 0..nw {
                let r = rows[w[t]];
                if used[t] || (r.i != u && r.j != u) {
                    continue;
                }
                let v = if r.i == u { r.j } else { r.i };
                used[t] = true;
                seen[v] = true;
                up[v] = t;
                order[n] = v;
                n += 1;
            }
        }
    }
    let mut res = *grad;
    let mut lambda = [0.0; K];
    for &v in order[..n].iter().rev() {
        let t = up[v];
        if t == usize::MAX {
            continue;
        }
        let r = rows[w[t]];
        let a_v = if r.i == v { r.s } else { -r.s };
        let l = -res[v] * a_v;
        lambda[t] = l;
        let u = if r.i == v { r.j } else { r.i };
        res[u] -= l * a_v;
    }
    lambda
}

#[cfg(test)]
mod tests {
    use super::super::tests::r01;
    use super::super::{implied_box, BacklashModes, LeafOutcome};
    use super::*;

    /// Random 6-command leaves around a point `z*` that meets every row,
    /// a third of the rows tight at `z*` (degenerate vertices) and some
    /// pairs without rows, solved from the box's upper corner: the same
    /// minimiser and value as the dense QP of the bounds and difference
    /// rows (`general_qp`), and no fallback.
    #[test]
    fn leaves_agree_with_the_dense_qp() {
        const HC: usize = 6;
        let mut s = 7u64;
        let mut modes = BacklashModes::new(HC, 0.0, 1.0, 0.04, 0.01).unwrap();
        let mut active = 0;
        for _ in 0..2000 {
            let mut leaf = Leaf::EMPTY;
            let mut z_star = [0.0; K];
            for v in z_star[..HC].iter_mut() {
                *v = r01(&mut s);
            }
            let gap = |s: &mut u64| {
                if r01(s) < 0.33 {
                    0.0
                } else {
                    0.2 * r01(s)
                }
            };
            for i in 0..HC {
                leaf.lo[i] = z_star[i] - gap(&mut s);
                leaf.hi[i] = z_star[i] + gap(&mut s);
                for j in 0..i {
                    if r01(&mut s) < 0.6 {
                        let d = z_star[i] - z_star[j];
                        leaf.dl[i][j] = d - gap(&mut s);
                        leaf.du[i][j] = d + gap(&mut s);
                    }
                }
            }
            // G = MᵀM + 0.01 I, g pulling away from z*
            let mut m = [[0.0; K]; K];
            for row in m[..HC].iter_mut() {
                for v in row[..HC].iter_mut() {
                    *v = 2.0 * r01(&mut s) - 1.0;
                }
            }
            for p in 0..HC {
                for q in 0..HC {
                    leaf.g_h[p][q] = (0..HC).map(|t| m[t][p] * m[t][q]).sum::<f64>()
                        + if p == q { 0.01 } else { 0.0 };
                }
                leaf.g_f[p] = 4.0 * r01(&mut s) - 2.0;
            }
            let (_, hi) = implied_box::<HC>(&leaf).expect("z* meets the rows");
            let z = solve::<HC>(&leaf, hi, 1e-12, 1e-12).expect("no fallback");
            assert!(leaf.feasible_to::<HC>(&z, 1e-12));
            let LeafOutcome::Solved(z_d, v_d) = modes.general_qp::<HC>(&leaf) else {
                panic!("the dense QP failed");
            };
            let v = leaf.value::<HC>(&z);
            assert!((v - v_d).abs() <= 1e-9 * (1.0 + v_d.abs()), "{v} {v_d}");
            for i in 0..HC {
                assert!((z[i] - z_d[i]).abs() <= 1e-6, "{:?} {:?}", z, z_d);
            }
            let free =
                leaf.feasible_to::<HC>(&newton_point(HC, &leaf.g_h, &leaf.g_f).unwrap(), 0.0);
            active += usize::from(!free);
        }
        // most optima have active rows
        assert!(active > 1500, "{active}");
    }
}
