//! Online retune of a running controller: `fhgpc_controller_retune`.

use crate::config::{report_config_error, FhgpcConfig, FhgpcTuning};
use crate::controller::{settings, FhgpcController, SettingsMessages};
use crate::panic::with_mut;
use crate::status::{try_status, FhgpcStatus, FHGPC_STATUS_OK};

/// Changes the limits and the regulator's tuning of a running controller,
/// keeping the identified model, the inverse and the histories (bumpless:
/// the next output moves by at most the new `du_max`). `*cfg` is the whole
/// new configuration and `*tuning` the whole new tuning (NULL = keep the
/// current tuning); only `du_max`, `dv_max`, `y_min`, `y_max`, `lambda`,
/// `hp`, `hc`, `ref_filter_pole`, `u_init` and `output_penalty`,
/// `qp_max_iter`, `mip_max_nodes`, `dither_amplitude`,
/// `oscillation_monitor`, `actuator_move_penalty`, `backlash_compensation`,
/// `time_budget_us` may differ from the running values. Either everything is applied or nothing.
///
/// Returns `FHGPC_STATUS_OK`; `INVALID_CONFIG` (a field out of range, a
/// field that fixes the learned model changed — `n_sets`, `u_min`, `u_max`,
/// `na`, `nb`, `nd`, `nd_max`, `sample_time`, the identifier's and the
/// supervisor's settings — or an unknown `cfg->struct_size`: the last-error
/// message names the field; nothing changed); `INVALID_INPUT` (unknown
/// `tuning->struct_size`); `NULL_POINTER` (`ctrl` or `cfg` NULL);
/// `OUT_OF_MEMORY` (the retuned controller's workspaces could not be
/// allocated; nothing changed); `INTERNAL`.
///
/// Not real-time safe: allocates the workspaces of the new horizons. Call it
/// between two samples, from the thread that steps the controller.
#[no_mangle]
pub unsafe extern "C" fn fhgpc_controller_retune(
    ctrl: *mut FhgpcController,
    cfg: *const FhgpcConfig,
    tuning: *const FhgpcTuning,
) -> FhgpcStatus {
    let msg = SettingsMessages {
        cfg_null: "controller_retune: cfg is NULL",
        cfg_size: "controller_retune: cfg->struct_size is not sizeof(FhgpcConfig)",
        tuning_size: "controller_retune: tuning->struct_size is not sizeof(FhgpcTuning)",
    };
    // SAFETY: forwarded caller contract.
    unsafe {
        with_mut(ctrl, |c| {
            let (config, tuning) = try_status!(settings(cfg, tuning, *c.tuning(), &msg));
            match c.retune(config, tuning) {
                Ok(()) => FHGPC_STATUS_OK,
                Err(e) => report_config_error(&e),
            }
        })
    }
}
