//! Property tests of grid MISO models and partial input reduction, against
//! a dense evaluation over every rule.

use proptest::prelude::*;
use ts_fuzzy::{GridModel, Partition};

/// A partition of 2..=5 sets over roughly [-3, 3], uniform or not.
fn partition() -> impl Strategy<Value = Partition> {
    prop_oneof![
        (2usize..=5).prop_map(|n| Partition::uniform(-2.0, 2.0, n).unwrap()),
        prop::collection::vec(0.1..2.0f64, 1..=4).prop_map(|gaps| {
            let mut c = vec![-2.5];
            for g in gaps {
                let next = c[c.len() - 1] + g;
                c.push(next);
            }
            Partition::new(c).unwrap()
        }),
    ]
}

/// A model over 1..=4 inputs: each input an antecedent or not, a regressor
/// or not (at least one antecedent), with random parameters; plus a point.
fn model_and_point() -> impl Strategy<Value = (GridModel, Vec<f64>, Vec<bool>)> {
    (1usize..=4)
        .prop_flat_map(|n| {
            (
                prop::collection::vec(partition(), n),
                prop::collection::vec(any::<(bool, bool)>(), n),
                prop::collection::vec(-4.0..4.0f64, n),
                prop::collection::vec(any::<bool>(), n),
                prop::collection::vec(-5.0..5.0f64, 5usize.pow(n as u32) * (n + 1)),
            )
        })
        .prop_map(|(parts, roles, x, fix, pool)| {
            let n = x.len();
            let mut antecedents = Vec::new();
            let mut regressors = Vec::new();
            for (k, (p, (ante, reg))) in parts.into_iter().zip(roles).enumerate() {
                if ante || k == 0 {
                    antecedents.push((k, p));
                }
                if reg {
                    regressors.push(k);
                }
            }
            let rules: usize = antecedents.iter().map(|(_, p)| p.len()).product();
            let params = pool[..rules * (regressors.len() + 1)].to_vec();
            let m = GridModel::new(n, antecedents, regressors, params).unwrap();
            (m, x, fix)
        })
}

/// `Σ_i β_i f_i` over every rule, β from dense memberships of each
/// antecedent (3.9): no use of the sparse corner walk.
fn dense_eval(m: &GridModel, x: &[f64]) -> f64 {
    let dense: Vec<Vec<f64>> = m
        .antecedents()
        .iter()
        .map(|(k, p)| {
            let mut mu = vec![0.0; p.len()];
            p.memberships_into(x[*k], &mut mu).unwrap();
            mu
        })
        .collect();
    let sizes: Vec<usize> = dense.iter().map(Vec::len).collect();
    let mut y = 0.0;
    let mut sets = vec![0; sizes.len()];
    loop {
        let beta: f64 = sets.iter().zip(&dense).map(|(&i, mu)| mu[i]).product();
        let row = m.rule(&sets).unwrap();
        let f = row[0]
            + m.regressors()
                .iter()
                .zip(&row[1..])
                .map(|(&k, p)| p * x[k])
                .sum::<f64>();
        y += beta * f;
        // Next grid index, last antecedent fastest.
        let mut l = sizes.len();
        loop {
            if l == 0 {
                return y;
            }
            l -= 1;
            sets[l] += 1;
            if sets[l] < sizes[l] {
                break;
            }
            sets[l] = 0;
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(proptest_cases::cases(300)))]

    #[test]
    fn sparse_eval_matches_dense_eval((m, x, _) in model_and_point()) {
        let y = m.eval(&x).unwrap();
        let reference = dense_eval(&m, &x);
        prop_assert!((y - reference).abs() <= 1e-12 * (1.0 + reference.abs()), "{y} vs {reference}");
        let mut beta = vec![0.0; m.rules()];
        m.rule_weights_into(&x, &mut beta).unwrap();
        prop_assert!((beta.iter().sum::<f64>() - 1.0).abs() <= 1e-12);
        prop_assert!(beta.iter().all(|b| (0.0..=1.0).contains(b)));
    }

    #[test]
    fn reduction_agrees_with_full_evaluation(
        (m, x, fix) in model_and_point(),
        others in prop::collection::vec(-4.0..4.0f64, 4),
    ) {
        let fixed: Vec<(usize, f64)> = (0..x.len()).filter(|&k| fix[k]).map(|k| (k, x[k])).collect();
        let r = m.reduce(&fixed).unwrap();
        prop_assert_eq!(r.inputs(), x.len() - fixed.len());
        // At the point itself and at points that move only the free inputs.
        for shift in [None, Some(&others)] {
            let mut full = x.clone();
            let mut free = Vec::new();
            for k in 0..x.len() {
                if !fix[k] {
                    if let Some(o) = shift {
                        full[k] = o[k];
                    }
                    free.push(full[k]);
                }
            }
            let y = m.eval(&full).unwrap();
            let yr = r.eval(&free).unwrap();
            prop_assert!((y - yr).abs() <= 1e-12 * (1.0 + y.abs()), "{y} vs {yr}");
        }
        // Without remaining regressors the reduced model is 0th order.
        if r.regressors().is_empty() && r.antecedents().len() == 1 {
            let s = r.to_singleton().unwrap();
            let k = r.antecedents()[0].0;
            let free: Vec<f64> = (0..x.len()).filter(|&j| !fix[j]).map(|j| x[j]).collect();
            prop_assert_eq!(s.eval(free[k]), r.eval(&free).unwrap());
        }
    }
}
