//! Grid MISO Takagi-Sugeno models and partial input reduction.
//!
//! Inputs `x = [x_1, …, x_N]`. Some of them are antecedents `z_l = x_{a(l)}`,
//! each with its own triangular Ruspini partition; the rule base is the full
//! grid `(i_1, …, i_n)` (3.7), with truth value by the product t-norm (3.9)
//!
//! `β_{i_1…i_n}(z) = Π_l A_{l,i_l}(z_l)`, `Σ β = 1` (3.11),
//!
//! and consequents affine in the regressors `q_k = x_{r(k)}` (3.2):
//! `f_i(q) = p_i^0 + Σ_k p_i^k q_k` (0th order: no regressors). The output is
//! `y = Σ_i β_i(z) f_i(q)` (3.3 with 3.11, and 3.12 in the 0th-order case).
//!
//! Fixing some inputs gives the reduced model on the others (4.5–4.9):
//! the fixed antecedents' memberships are folded into the consequents of the
//! remaining grid, and fixed regressors into the constant term (4.12).

use crate::{Error, Membership, Partition, SingletonModel, MAX_ANTECEDENTS};

/// A grid MISO TS model of 0th or 1st order.
///
/// Rule `(i_1, …, i_n)` (0-based set indices, one per antecedent) has index
/// `Σ_l i_l s_l` with the last antecedent varying fastest; its parameters
/// are `params[r (m + 1) ..][..m + 1] = [p^0, p^1, …, p^m]`.
///
/// ```
/// use ts_fuzzy::{GridModel, Partition};
/// // y = d_{i_1 i_2} on a 2 × 3 grid over (x_1, x_2): bilinear between cores.
/// let p1 = Partition::uniform(0.0, 1.0, 2).unwrap();
/// let p2 = Partition::uniform(0.0, 2.0, 3).unwrap();
/// let d = vec![0.0, 1.0, 2.0, //  x_1 = 0, x_2 = 0, 1, 2
///              10.0, 11.0, 12.0]; // x_1 = 1
/// let m = GridModel::singleton(vec![p1, p2], d).unwrap();
/// assert_eq!(m.eval(&[0.5, 1.5]).unwrap(), 0.5 * 1.5 + 0.5 * 11.5);
/// // Fix x_1 = 0.5 (4.5–4.9): a SISO singleton model in x_2.
/// let reduced = m.reduce(&[(0, 0.5)]).unwrap().to_singleton().unwrap();
/// assert_eq!(reduced.consequents(), &[5.0, 6.0, 7.0]);
/// ```
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(
        try_from = "crate::serde_impl::GridRaw",
        into = "crate::serde_impl::GridRaw"
    )
)]
pub struct GridModel {
    inputs: usize,
    antecedents: Vec<(usize, Partition)>,
    regressors: Vec<usize>,
    strides: Vec<usize>,
    params: Vec<f64>,
}

impl GridModel {
    /// The general model over `inputs` inputs: `antecedents[l] = (a(l),
    /// partition of z_l)`, `regressors[k] = r(k)`, and per rule the `m + 1`
    /// parameters `[p^0, …, p^m]` (`m = regressors.len()`).
    ///
    /// Errors: an input index `>= inputs` or repeated within `antecedents`
    /// or within `regressors` ([`Error::BadInputIndex`]), more than
    /// [`MAX_ANTECEDENTS`] antecedents, `params.len() != rules (m + 1)`,
    /// a non-finite parameter ([`Error::NonFinite`] with its index in
    /// `params`). No antecedents is allowed: one rule, an affine function.
    pub fn new(
        inputs: usize,
        antecedents: Vec<(usize, Partition)>,
        regressors: Vec<usize>,
        params: Vec<f64>,
    ) -> Result<Self, Error> {
        check_indices(antecedents.iter().map(|a| a.0), inputs)?;
        check_indices(regressors.iter().copied(), inputs)?;
        if antecedents.len() > MAX_ANTECEDENTS {
            return Err(Error::TooManyInputs {
                found: antecedents.len(),
            });
        }
        let mut strides = vec![0; antecedents.len()];
        let mut rules = 1usize;
        for (l, (_, p)) in antecedents.iter().enumerate().rev() {
            strides[l] = rules;
            rules = rules.checked_mul(p.len()).ok_or(Error::TooManyRules)?;
        }
        let expected = rules
            .checked_mul(regressors.len() + 1)
            .ok_or(Error::TooManyRules)?;
        if params.len() != expected {
            return Err(Error::LengthMismatch {
                expected,
                found: params.len(),
            });
        }
        if let Some(index) = params.iter().position(|p| !p.is_finite()) {
            return Err(Error::NonFinite { index });
        }
        Ok(GridModel {
            inputs,
            antecedents,
            regressors,
            strides,
            params,
        })
    }

    /// The 0th-order model (3.7, 3.12): input `l` is antecedent `l`, one
    /// consequent `d_i` per rule.
    pub fn singleton(partitions: Vec<Partition>, consequents: Vec<f64>) -> Result<Self, Error> {
        let n = partitions.len();
        GridModel::new(
            n,
            partitions.into_iter().enumerate().collect(),
            Vec::new(),
            consequents,
        )
    }

    /// The 1st-order model (3.1–3.3) with `z = q = x`: input `l` is
    /// antecedent `l` and regressor `l`, so each rule has `n + 1` parameters.
    pub fn affine(partitions: Vec<Partition>, params: Vec<f64>) -> Result<Self, Error> {
        let n = partitions.len();
        GridModel::new(
            n,
            partitions.into_iter().enumerate().collect(),
            (0..n).collect(),
            params,
        )
    }

    /// Number of inputs `N` (the length of `x`).
    pub fn inputs(&self) -> usize {
        self.inputs
    }

    /// `(a(l), partition of z_l)` for every antecedent.
    pub fn antecedents(&self) -> &[(usize, Partition)] {
        &self.antecedents
    }

    /// The inputs `r(k)` that are consequent regressors `q_k`.
    pub fn regressors(&self) -> &[usize] {
        &self.regressors
    }

    /// Number of rules, `Π_l E_l`.
    pub fn rules(&self) -> usize {
        self.params.len() / (self.regressors.len() + 1)
    }

    /// All parameters, rule after rule, `[p^0, …, p^m]` each.
    pub fn params(&self) -> &[f64] {
        &self.params
    }

    /// The parameters `[p^0, …, p^m]` of the rule with set indices `sets`
    /// (0-based, one per antecedent); `None` if out of range.
    pub fn rule(&self, sets: &[usize]) -> Option<&[f64]> {
        if sets.len() != self.antecedents.len() {
            return None;
        }
        let mut r = 0;
        for ((&i, (_, p)), &s) in sets.iter().zip(&self.antecedents).zip(&self.strides) {
            if i >= p.len() {
                return None;
            }
            r += i * s;
        }
        let w = self.regressors.len() + 1;
        Some(&self.params[r * w..(r + 1) * w])
    }

    /// `y(x) = Σ_i β_i(z) f_i(q)` (3.3, 3.9, 3.11): visits the `2^n` active
    /// rules only, no allocation. NaN in an input that is used gives
    /// `Ok(NaN)` (as [`SingletonModel::eval`]); so does an infinite regressor
    /// input. The only error is `x.len() != inputs`.
    pub fn eval(&self, x: &[f64]) -> Result<f64, Error> {
        if x.len() != self.inputs {
            return Err(Error::LengthMismatch {
                expected: self.inputs,
                found: x.len(),
            });
        }
        let mut mu = [Membership {
            index: 0,
            weights: [0.0; 2],
        }; MAX_ANTECEDENTS];
        let mut base = 0;
        for (l, (input, p)) in self.antecedents.iter().enumerate() {
            mu[l] = p.membership(x[*input]);
            base += mu[l].index * self.strides[l];
        }
        let n = self.antecedents.len();
        let width = self.regressors.len() + 1;
        let mut y = 0.0;
        for corner in 0..1usize << n {
            let (beta, r) = self.corner(&mu[..n], base, corner);
            let row = &self.params[r * width..(r + 1) * width];
            let f = self
                .regressors
                .iter()
                .zip(&row[1..])
                .fold(row[0], |f, (&k, &p)| f + p * x[k]);
            y += beta * f;
        }
        Ok(y)
    }

    /// [`GridModel::eval`] that also rejects a NaN input
    /// ([`Error::NanInput`]) and an infinite regressor input
    /// ([`Error::NonFinite`]), naming the input index.
    pub fn try_eval(&self, x: &[f64]) -> Result<f64, Error> {
        if x.len() != self.inputs {
            return Err(Error::LengthMismatch {
                expected: self.inputs,
                found: x.len(),
            });
        }
        if let Some(index) = x.iter().position(|v| v.is_nan()) {
            return Err(Error::NanInput { index });
        }
        if let Some(&index) = self.regressors.iter().find(|&&k| x[k].is_infinite()) {
            return Err(Error::NonFinite { index });
        }
        self.eval(x)
    }

    /// The dense rule weights `β_i(z)` (3.9) into `out` (length
    /// [`GridModel::rules`]), in rule order; they sum to 1 (3.11). No
    /// allocation; NaN antecedent inputs give NaN weights.
    pub fn rule_weights_into(&self, x: &[f64], out: &mut [f64]) -> Result<(), Error> {
        if x.len() != self.inputs {
            return Err(Error::LengthMismatch {
                expected: self.inputs,
                found: x.len(),
            });
        }
        if out.len() != self.rules() {
            return Err(Error::LengthMismatch {
                expected: self.rules(),
                found: out.len(),
            });
        }
        let mut mu = [Membership {
            index: 0,
            weights: [0.0; 2],
        }; MAX_ANTECEDENTS];
        let mut base = 0;
        let mut nan = false;
        for (l, (input, p)) in self.antecedents.iter().enumerate() {
            nan |= x[*input].is_nan();
            mu[l] = p.membership(x[*input]);
            base += mu[l].index * self.strides[l];
        }
        out.fill(if nan { f64::NAN } else { 0.0 });
        let n = self.antecedents.len();
        for corner in 0..1usize << n {
            let (beta, r) = self.corner(&mu[..n], base, corner);
            out[r] = beta;
        }
        Ok(())
    }

    /// Partial input reduction (4.5–4.9, 4.12): the model on the inputs not
    /// in `fixed`, for `x_k = v` for each `(k, v)` in `fixed`.
    ///
    /// With `F` the fixed antecedents and `R` the free ones, each rule `i_R`
    /// of the reduced grid gets
    /// `p̃^k_{i_R} = Σ_{i_F} (Π_{l ∈ F} A_{l,i_l}(z_l)) p^k_{(i_F, i_R)}` (4.8–4.9)
    /// for the free regressors, and the fixed regressors move into the
    /// constant, `p̃^0 += Σ_{fixed k} p̃^k q_k` (4.12). The reduced model
    /// keeps the order of the remaining inputs (renumbered from 0), so its
    /// `eval` at `x_R` equals this model's at `x` (up to rounding). When no
    /// regressor remains it is a 0th-order model, and with one antecedent
    /// [`GridModel::to_singleton`] gives the SISO model to invert (4.11).
    ///
    /// Errors: a fixed index `>= inputs` or repeated
    /// ([`Error::BadInputIndex`]), a fixed value that is NaN
    /// ([`Error::NanInput`]) or infinite for a regressor ([`Error::NonFinite`]).
    /// Allocates the new model.
    pub fn reduce(&self, fixed: &[(usize, f64)]) -> Result<GridModel, Error> {
        check_indices(fixed.iter().map(|f| f.0), self.inputs)?;
        let mut value = vec![None; self.inputs];
        for &(k, v) in fixed {
            if v.is_nan() {
                return Err(Error::NanInput { index: k });
            }
            if v.is_infinite() && self.regressors.contains(&k) {
                return Err(Error::NonFinite { index: k });
            }
            value[k] = Some(v);
        }
        // New numbers of the remaining inputs.
        let mut renumber = vec![usize::MAX; self.inputs];
        let mut inputs = 0;
        for (k, v) in value.iter().enumerate() {
            if v.is_none() {
                renumber[k] = inputs;
                inputs += 1;
            }
        }
        let free: Vec<usize> = (0..self.antecedents.len())
            .filter(|&l| value[self.antecedents[l].0].is_none())
            .collect();
        // The fixed antecedents select 2 sets each: their memberships and
        // the rule offset of the lower ones.
        let mut fixed_mu = Vec::new();
        let mut fixed_base = 0;
        for (l, (input, p)) in self.antecedents.iter().enumerate() {
            if let Some(v) = value[*input] {
                let m = p.membership(v);
                fixed_base += m.index * self.strides[l];
                fixed_mu.push((m, self.strides[l]));
            }
        }
        let antecedents: Vec<(usize, Partition)> = free
            .iter()
            .map(|&l| {
                let (input, p) = &self.antecedents[l];
                (renumber[*input], p.clone())
            })
            .collect();
        // Old regressor slot k goes to new slot `slot[k]`, or into p^0.
        let regressors: Vec<usize> = self
            .regressors
            .iter()
            .filter(|&&k| value[k].is_none())
            .map(|&k| renumber[k])
            .collect();
        let width = self.regressors.len() + 1;
        let new_width = regressors.len() + 1;
        let new_rules: usize = antecedents.iter().map(|(_, p)| p.len()).product();
        let mut params = vec![0.0; new_rules * new_width];
        let mut sets = vec![0usize; free.len()];
        for new_rule in 0..new_rules {
            // Set indices of the free antecedents (last fastest), and the
            // matching rule offset in the full grid.
            let mut rest = new_rule;
            for (slot, &l) in free.iter().enumerate().rev() {
                let e = self.antecedents[l].1.len();
                sets[slot] = rest % e;
                rest /= e;
            }
            let free_offset: usize = free
                .iter()
                .zip(&sets)
                .map(|(&l, &i)| i * self.strides[l])
                .sum();
            let out = &mut params[new_rule * new_width..(new_rule + 1) * new_width];
            for corner in 0..1usize << fixed_mu.len() {
                let mut beta = 1.0;
                let mut r = fixed_base + free_offset;
                for (b, (m, stride)) in fixed_mu.iter().enumerate() {
                    let bit = (corner >> b) & 1;
                    beta *= m.weights[bit];
                    r += bit * stride;
                }
                let row = &self.params[r * width..(r + 1) * width];
                let mut slot = 1;
                out[0] += beta * row[0];
                for (&k, &p) in self.regressors.iter().zip(&row[1..]) {
                    match value[k] {
                        Some(q) => out[0] += beta * p * q,
                        None => {
                            out[slot] += beta * p;
                            slot += 1;
                        }
                    }
                }
            }
        }
        GridModel::new(inputs, antecedents, regressors, params)
    }

    /// The SISO singleton model (3.12) of a model with one antecedent and no
    /// regressors (for example a reduction to one input); [`Error::WrongShape`]
    /// otherwise.
    pub fn to_singleton(&self) -> Result<SingletonModel, Error> {
        match (&self.antecedents[..], self.regressors.len()) {
            ([(_, p)], 0) => SingletonModel::new(p.clone(), self.params.clone()),
            _ => Err(Error::WrongShape),
        }
    }

    /// The truth value and rule index of one active corner: bit `l` of
    /// `corner` picks the upper set of antecedent `l`.
    #[inline]
    fn corner(&self, mu: &[Membership], base: usize, corner: usize) -> (f64, usize) {
        let mut beta = 1.0;
        let mut r = base;
        for (l, m) in mu.iter().enumerate() {
            let bit = (corner >> l) & 1;
            beta *= m.weights[bit];
            r += bit * self.strides[l];
        }
        (beta, r)
    }
}

impl From<SingletonModel> for GridModel {
    /// The SISO singleton model as a one-input grid model.
    fn from(m: SingletonModel) -> Self {
        let (partition, consequents) = m.into_parts();
        GridModel {
            inputs: 1,
            antecedents: vec![(0, partition)],
            regressors: Vec::new(),
            strides: vec![1],
            params: consequents,
        }
    }
}

/// Each index below `inputs` and named once.
fn check_indices(indices: impl Iterator<Item = usize> + Clone, inputs: usize) -> Result<(), Error> {
    for (pos, index) in indices.clone().enumerate() {
        if index >= inputs || indices.clone().take(pos).any(|j| j == index) {
            return Err(Error::BadInputIndex { index, inputs });
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn p(c: &[f64]) -> Partition {
        Partition::new(c.to_vec()).unwrap()
    }

    #[test]
    fn hand_computed_bilinear_singleton() {
        // Cores x1: 0, 2; x2: 0, 1, 3. At (0.5, 2): μ1 = [0.75, 0.25],
        // μ2 = sets 1, 2 with [0.5, 0.5]; rules (0,1), (0,2), (1,1), (1,2).
        let d = vec![1.0, 2.0, 3.0, 4.0, 5.0, 6.0];
        let m = GridModel::singleton(vec![p(&[0.0, 2.0]), p(&[0.0, 1.0, 3.0])], d).unwrap();
        assert_eq!(m.rules(), 6);
        assert_eq!(m.rule(&[1, 2]), Some(&[6.0][..]));
        assert_eq!(m.rule(&[2, 0]), None);
        let y = 0.75 * 0.5 * 2.0 + 0.75 * 0.5 * 3.0 + 0.25 * 0.5 * 5.0 + 0.25 * 0.5 * 6.0;
        assert_eq!(m.eval(&[0.5, 2.0]).unwrap(), y);
        let mut beta = [0.0; 6];
        m.rule_weights_into(&[0.5, 2.0], &mut beta).unwrap();
        assert_eq!(beta, [0.0, 0.375, 0.375, 0.0, 0.125, 0.125]);
        // At the grid points the model is the consequent.
        assert_eq!(m.eval(&[2.0, 1.0]).unwrap(), 5.0);
    }

    #[test]
    fn hand_computed_first_order() {
        // Two rules on x1 ∈ {0, 1}: f_0 = 1 + 2 x1 + 3 x2, f_1 = -1 + 0 x1 + 1 x2.
        let m = GridModel::affine(
            vec![p(&[0.0, 1.0]), p(&[0.0, 10.0])],
            vec![
                1.0, 2.0, 3.0, 1.0, 2.0, 3.0, // x1 set 0, x2 sets 0, 1
                -1.0, 0.0, 1.0, -1.0, 0.0, 1.0, // x1 set 1
            ],
        )
        .unwrap();
        // At x = (0.25, 4): 0.75 (1 + 0.5 + 12) + 0.25 (-1 + 4) = 10.875.
        let close = |a: f64, b: f64| (a - b).abs() <= 1e-13;
        assert!(close(m.eval(&[0.25, 4.0]).unwrap(), 10.875));
        // Fix x2 = 4 (antecedent and regressor): x1 is still a regressor, so
        // the result is a 1st-order SISO model, f_0 = 13 + 2 x1, f_1 = 3.
        let r = m.reduce(&[(1, 4.0)]).unwrap();
        assert_eq!(r.inputs(), 1);
        assert_eq!(r.regressors(), &[0]);
        for (a, b) in r.params().iter().zip([13.0, 2.0, 3.0, 0.0]) {
            assert!(close(*a, b), "{:?}", r.params());
        }
        assert_eq!(r.to_singleton(), Err(Error::WrongShape));
        assert!(close(r.eval(&[0.25]).unwrap(), 10.875));
    }

    #[test]
    fn reduction_to_a_singleton_when_the_regressor_is_fixed() {
        // 4.12: antecedent x1 free, x2 only a regressor and fixed.
        let m = GridModel::new(
            2,
            vec![(0, p(&[0.0, 1.0, 2.0]))],
            vec![1],
            vec![0.0, 1.0, 1.0, 2.0, 4.0, -1.0],
        )
        .unwrap();
        let s = m.reduce(&[(1, 2.0)]).unwrap().to_singleton().unwrap();
        assert_eq!(s.consequents(), &[2.0, 5.0, 2.0]);
        assert_eq!(s.eval(1.5), m.eval(&[1.5, 2.0]).unwrap());
        // Fixing everything leaves the constant model.
        let c = m.reduce(&[(0, 0.5), (1, 2.0)]).unwrap();
        assert_eq!((c.inputs(), c.rules()), (0, 1));
        assert_eq!(c.eval(&[]).unwrap(), 3.5);
    }

    #[test]
    fn bad_structure_and_inputs_are_typed_errors() {
        let q = p(&[0.0, 1.0]);
        assert_eq!(
            GridModel::new(
                2,
                vec![(0, q.clone()), (0, q.clone())],
                vec![],
                vec![0.0; 4]
            ),
            Err(Error::BadInputIndex {
                index: 0,
                inputs: 2
            })
        );
        assert_eq!(
            GridModel::new(2, vec![(0, q.clone())], vec![2], vec![0.0; 4]),
            Err(Error::BadInputIndex {
                index: 2,
                inputs: 2
            })
        );
        assert_eq!(
            GridModel::singleton(vec![q.clone(), q.clone()], vec![0.0; 3]),
            Err(Error::LengthMismatch {
                expected: 4,
                found: 3
            })
        );
        assert_eq!(
            GridModel::singleton(vec![q.clone()], vec![0.0, f64::NAN]),
            Err(Error::NonFinite { index: 1 })
        );
        assert_eq!(
            GridModel::singleton(vec![q.clone(); MAX_ANTECEDENTS + 1], vec![]),
            Err(Error::TooManyInputs {
                found: MAX_ANTECEDENTS + 1
            })
        );
        let m = GridModel::affine(vec![q.clone(), q], vec![0.0; 12]).unwrap();
        assert_eq!(
            m.eval(&[0.0]),
            Err(Error::LengthMismatch {
                expected: 2,
                found: 1
            })
        );
        assert!(m.eval(&[0.0, f64::NAN]).unwrap().is_nan());
        assert_eq!(
            m.try_eval(&[0.0, f64::NAN]),
            Err(Error::NanInput { index: 1 })
        );
        assert_eq!(
            m.try_eval(&[f64::INFINITY, 0.0]),
            Err(Error::NonFinite { index: 0 })
        );
        assert_eq!(
            m.reduce(&[(1, f64::NAN)]),
            Err(Error::NanInput { index: 1 })
        );
        assert_eq!(
            m.reduce(&[(1, 0.0), (1, 0.5)]),
            Err(Error::BadInputIndex {
                index: 1,
                inputs: 2
            })
        );
        assert_eq!(m.to_singleton(), Err(Error::WrongShape));
    }

    #[test]
    fn singleton_model_converts_both_ways() {
        let s = SingletonModel::new(p(&[0.0, 1.0, 3.0]), vec![1.0, 0.0, 2.0]).unwrap();
        let g = GridModel::from(s.clone());
        assert_eq!(
            g,
            GridModel::singleton(vec![s.partition().clone()], s.consequents().to_vec()).unwrap()
        );
        assert_eq!(g.eval(&[2.0]).unwrap(), s.eval(2.0));
        assert_eq!(g.to_singleton().unwrap(), s);
    }
}
