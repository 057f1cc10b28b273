//! Problems that `scripts/proptest-explore` found in the property tests of
//! the crates built on the dense QP, kept here as deterministic tests of the
//! solver itself, each checked against an answer derived independently of it
//! (by hand where the active set allows, and Clarabel).

use miqp_actuator::{
    ClarabelQp, ClarabelSettings, QpBackend, QpProblem, QpSettings, QpSolver, QpStatus, WarmStart,
};

// The QP of gpc-toeplitz's constrained move (tests/constrained.rs,
// `hard_limits_hold_and_match_clarabel`, PROPTEST_RNG_SEED
// 5505426820684135998 ×10, shrunk case c367630e…): poles 0.980 and 0.974,
// b = [0.143, 0.683], one sample of dead time, hp = 25, hc = 5, λ = 1.16,
// |Δv| <= 0.363 and the soft limit y <= -0.762 with slack s. Variables
// (Δv_0..Δv_4, s), H = (GᵀG + λI) ⊕ ρ_q, f = (−Gᵀe, ρ_l/2) (J halved, as
// gpc-toeplitz writes it), rows (G_r, −1) x <= y_max − free_r. The output
// limit cannot be met: every move sits on its lower rate bound and the slack
// covers the largest violation. The multipliers of the rate bounds are ~1e7
// in the solver's normalised units; the working rows' slacks were left at
// 1.8e-9, their rounding floor, against `primal_tol` = 1e-9: every
// refactorisation repeated it and the solve ended in IterationLimit
// (Clarabel solves it).
#[rustfmt::skip]
const H: [f64; 36] = [
    191826.6882546318, 175363.57555529656, 159483.50635176286, 144220.86925384955,
    129611.18112769486, 0.0, 175363.57555529656, 160455.63039639438,
    146056.20649604316, 132200.86024901757, 118921.02198884933, 0.0,
    159483.50635176286, 146056.20649604316, 133076.19406827746, 120568.3003546759,
    108565.31807862793, 0.0, 144220.86925384955, 132200.86024901757,
    120568.3003546759, 109349.14024270196, 98565.63845836172, 0.0,
    129611.18112769486, 118921.02198884933, 108565.31807862793, 98565.63845836172,
    88945.54803599969, 0.0, 0.0, 0.0,
    0.0, 0.0, 0.0, 100.0,
];
#[rustfmt::skip]
const F: [f64; 6] = [
    1209251.9223858577, 1104263.576997988, 1003136.6556276957, 906095.0465577056,
    813358.3204329733, 5000.0,
];
#[rustfmt::skip]
const A: [f64; 150] = [
    0.1428135341057408, 1.104823667163585, 2.848281036410044, 5.3367467701766325,
    8.535051830719508, 12.409257546017606, 16.926617296981718, 22.05553932744259,
    27.76555064518653, 34.027261983183045, 40.812333791001244, 48.09344322724067,
    55.8442521246089, 64.03937590006267, 72.65435338319247, 81.66561753677338,
    91.05046704412636, 100.78703873863788, 110.85428085146799, 121.2319270541429,
    131.90047127337388, 142.84114325607405, 154.03588486315604, 165.46732707128902,
    177.11876766237225, 0.0, 0.1428135341057408, 1.104823667163585,
    2.848281036410044, 5.3367467701766325, 8.535051830719508, 12.409257546017606,
    16.926617296981718, 22.05553932744259, 27.76555064518653, 34.027261983183045,
    40.812333791001244, 48.09344322724067, 55.8442521246089, 64.03937590006267,
    72.65435338319247, 81.66561753677338, 91.05046704412636, 100.78703873863788,
    110.85428085146799, 121.2319270541429, 131.90047127337388, 142.84114325607405,
    154.03588486315604, 165.46732707128902, 0.0, 0.0,
    0.1428135341057408, 1.104823667163585, 2.848281036410044, 5.3367467701766325,
    8.535051830719508, 12.409257546017606, 16.926617296981718, 22.05553932744259,
    27.76555064518653, 34.027261983183045, 40.812333791001244, 48.09344322724067,
    55.8442521246089, 64.03937590006267, 72.65435338319247, 81.66561753677338,
    91.05046704412636, 100.78703873863788, 110.85428085146799, 121.2319270541429,
    131.90047127337388, 142.84114325607405, 154.03588486315604, 0.0,
    0.0, 0.0, 0.1428135341057408, 1.104823667163585,
    2.848281036410044, 5.3367467701766325, 8.535051830719508, 12.409257546017606,
    16.926617296981718, 22.05553932744259, 27.76555064518653, 34.027261983183045,
    40.812333791001244, 48.09344322724067, 55.8442521246089, 64.03937590006267,
    72.65435338319247, 81.66561753677338, 91.05046704412636, 100.78703873863788,
    110.85428085146799, 121.2319270541429, 131.90047127337388, 142.84114325607405,
    0.0, 0.0, 0.0, 0.0,
    0.1428135341057408, 1.104823667163585, 2.848281036410044, 5.3367467701766325,
    8.535051830719508, 12.409257546017606, 16.926617296981718, 22.05553932744259,
    27.76555064518653, 34.027261983183045, 40.812333791001244, 48.09344322724067,
    55.8442521246089, 64.03937590006267, 72.65435338319247, 81.66561753677338,
    91.05046704412636, 100.78703873863788, 110.85428085146799, 121.2319270541429,
    131.90047127337388, -1.0, -1.0, -1.0,
    -1.0, -1.0, -1.0, -1.0,
    -1.0, -1.0, -1.0, -1.0,
    -1.0, -1.0, -1.0, -1.0,
    -1.0, -1.0, -1.0, -1.0,
    -1.0, -1.0, -1.0, -1.0,
    -1.0, -1.0,
];
#[rustfmt::skip]
const B: [f64; 25] = [
    -8.713601285166705, -20.05055352254086, -35.512989771465776, -54.90528729812793,
    -78.0386767230105, -104.73102846899852, -134.8066454701328, -168.09606196403445,
    -204.4358481959086, -243.66842086678975, -285.64185916331553, -330.20972621081444,
    -377.23089579586997, -426.5693842087801, -478.0941870604738, -531.6791209324732,
    -587.2026697224112, -644.5478355514251, -703.6019941034554, -764.2567542700858,
    -826.4078219780718, -889.9548680801136, -954.8014001927547, -1020.8546383685136,
    -1088.0253944924957,
];
const DV_MAX: f64 = 0.3632607829949481;

#[test]
fn a_gpc_saturated_against_a_soft_output_limit_is_solved() {
    let lb = [-DV_MAX, -DV_MAX, -DV_MAX, -DV_MAX, -DV_MAX, 0.0];
    let ub = [DV_MAX, DV_MAX, DV_MAX, DV_MAX, DV_MAX, f64::INFINITY];
    let p = QpProblem::new(&H, &F)
        .with_inequalities(&A, &B)
        .with_bounds(&lb, &ub);
    // By hand: with every move at −Δv_max the cost in s alone is
    // ½·100 s² + 5000 s, increasing for s >= 0, so s is the largest
    // violation max_r (a_rᵀx − b_r) (a row of A is (G_r, −1)).
    let mut want = lb;
    let s = (0..25)
        .map(|r| (0..5).map(|j| A[r + 25 * j] * lb[j]).sum::<f64>() - B[r])
        .fold(0.0f64, f64::max);
    want[5] = s;
    // gpc-toeplitz's iteration limit, and the default
    for max_iter in [100, QpSettings::DEFAULT.max_iter] {
        let settings = QpSettings {
            max_iter,
            ..QpSettings::default()
        };
        let mut qp = QpSolver::new(6, 25, settings).unwrap();
        assert_eq!(qp.solve(&p, WarmStart::Cold).unwrap(), QpStatus::Optimal);
        // a vertex: the working rows fix x to rounding (before the refinement
        // step of the a-posteriori check, x carried 1.2e-9 of the
        // cancellation in x = −H⁻¹f − Pᵀλ, a rate bound violated by 1.1e-9)
        let x = qp.solution().unwrap().to_vec();
        for (a, b) in x.iter().zip(&want) {
            assert!(
                (a - b).abs() <= 1e-14 * b.abs().max(1.0),
                "{x:?} vs {want:?}"
            );
        }
        // the same from its own active set
        assert_eq!(
            qp.solve(&p, WarmStart::Previous).unwrap(),
            QpStatus::Optimal
        );
        assert_eq!(qp.solution().unwrap(), &x[..]);
    }
    let mut c = ClarabelQp::new(ClarabelSettings::default());
    assert_eq!(c.solve(&p, WarmStart::Cold).unwrap(), QpStatus::Optimal);
    // an interior point: within its tolerance of the vertex
    let cx = c.solution().unwrap();
    for (a, b) in cx.iter().zip(&want) {
        assert!(
            (a - b).abs() <= 1e-9 * b.abs().max(1.0),
            "{cx:?} vs {want:?}"
        );
    }
}
