//! DAQP (Arnström's dual active-set solver, built from C by `build.rs`)
//! through the shim `csrc/daqp_shim.c`.

use crate::common::Size;
use std::os::raw::c_int;

/// The shim's handle (opaque).
#[repr(C)]
struct Shim {
    _opaque: [u8; 0],
}

extern "C" {
    #[allow(clippy::too_many_arguments)]
    fn daqp_shim_new(
        n: c_int,
        m: c_int,
        ms: c_int,
        h: *mut f64,
        f: *mut f64,
        a: *mut f64,
        bupper: *mut f64,
        blower: *mut f64,
        primal_tol: f64,
        x: *mut f64,
        lam: *mut f64,
    ) -> *mut Shim;
    fn daqp_shim_update(s: *mut Shim) -> c_int;
    fn daqp_shim_update_warm(s: *mut Shim) -> c_int;
    fn daqp_shim_cold(s: *mut Shim);
    fn daqp_shim_save_ws(s: *mut Shim);
    fn daqp_shim_solve(s: *mut Shim) -> c_int;
    fn daqp_shim_free(s: *mut Shim);
}

/// DAQP's exit flag for an optimal solution.
pub const EXIT_OPTIMAL: i32 = 1;

/// DAQP set up for one size, in its native form: simple bounds
/// `lb <= x <= ub` and `hc` two-sided rows `vmin − vprev <= L x <= vmax − vprev`
/// (the same feasible set as the project's `2 hc` one-sided rows).
pub struct Daqp {
    shim: *mut Shim,
    n: usize,
    // DAQP keeps pointers to these; boxed slices never move.
    _h: Box<[f64]>,
    _a: Box<[f64]>,
    f: Box<[f64]>,
    bupper: Box<[f64]>,
    blower: Box<[f64]>,
    x: Box<[f64]>,
    _lam: Box<[f64]>,
}

impl Daqp {
    /// Sets up (factorises `H`, normalises the rows) with DAQP's default
    /// settings except `primal_tol`.
    pub fn new(s: &Size, primal_tol: f64) -> Self {
        let n = s.hc;
        let m = 2 * n;
        // H is symmetric, so its column-major copy is DAQP's row-major one.
        let mut h: Box<[f64]> = s.h.clone().into();
        // L, row-major: ones on and below the diagonal.
        let mut a: Box<[f64]> = (0..n * n)
            .map(|k| if k % n <= k / n { 1.0 } else { 0.0 })
            .collect();
        let mut f: Box<[f64]> = s.inst[0].0.clone().into();
        let mut bupper: Box<[f64]> = vec![0.0; m].into();
        let mut blower: Box<[f64]> = vec![0.0; m].into();
        bupper[..n].copy_from_slice(&s.ub);
        blower[..n].copy_from_slice(&s.lb);
        row_bounds(s, 0, &mut bupper[n..], &mut blower[n..]);
        let mut x: Box<[f64]> = vec![0.0; n].into();
        let mut lam: Box<[f64]> = vec![0.0; m].into();
        // SAFETY: the arrays have the sizes the shim is told, and they are
        // moved into the returned value (their heap addresses stay) for as
        // long as the handle lives.
        let shim = unsafe {
            daqp_shim_new(
                n as c_int,
                m as c_int,
                n as c_int,
                h.as_mut_ptr(),
                f.as_mut_ptr(),
                a.as_mut_ptr(),
                bupper.as_mut_ptr(),
                blower.as_mut_ptr(),
                primal_tol,
                x.as_mut_ptr(),
                lam.as_mut_ptr(),
            )
        };
        assert!(!shim.is_null(), "DAQP setup failed for hc = {n}");
        Daqp {
            shim,
            n,
            _h: h,
            _a: a,
            f,
            bupper,
            blower,
            x,
            _lam: lam,
        }
    }

    /// Writes instance `k`'s `f` and row bounds (DAQP reads them at the next
    /// solve's update).
    pub fn set_instance(&mut self, s: &Size, k: usize) {
        let n = self.n;
        self.f.copy_from_slice(&s.inst[k].0);
        row_bounds(s, k, &mut self.bupper[n..], &mut self.blower[n..]);
    }

    /// Cold solve: empty working set, then DAQP's update of `v = R⁻ᵀf` and
    /// `d` from the current data, then the solve. Returns DAQP's exit flag.
    // out of line: its own callgrind entry
    #[inline(never)]
    pub fn solve_cold(&mut self) -> i32 {
        // SAFETY: `shim` is a live handle (see `new`).
        unsafe {
            daqp_shim_cold(self.shim);
            let flag = daqp_shim_update(self.shim);
            if flag < 0 {
                return flag;
            }
            daqp_shim_solve(self.shim)
        }
    }

    /// Warm solve: as [`Daqp::solve_cold`], but starting from the working
    /// set kept by [`Daqp::save_working_set`] (DAQP factorises it first).
    #[inline(never)]
    pub fn solve_warm(&mut self) -> i32 {
        // SAFETY: `shim` is a live handle (see `new`).
        unsafe {
            let flag = daqp_shim_update_warm(self.shim);
            if flag < 0 {
                return flag;
            }
            daqp_shim_solve(self.shim)
        }
    }

    /// Keeps the working set of the last solve for [`Daqp::solve_warm`].
    pub fn save_working_set(&mut self) {
        // SAFETY: `shim` is a live handle (see `new`).
        unsafe { daqp_shim_save_ws(self.shim) }
    }

    /// The last solve's `x`.
    pub fn x(&self) -> &[f64] {
        &self.x
    }
}

/// `vmin − vprev <= (L x)_i <= vmax − vprev` of instance `k`.
fn row_bounds(s: &Size, k: usize, upper: &mut [f64], lower: &mut [f64]) {
    let vprev = s.inst[k].1;
    upper.fill(s.vmax - vprev);
    lower.fill(s.vmin - vprev);
}

impl Drop for Daqp {
    fn drop(&mut self) {
        // SAFETY: `shim` came from `daqp_shim_new` and is freed once.
        unsafe { daqp_shim_free(self.shim) }
    }
}
