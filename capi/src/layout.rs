//! The byte layout of the controller structs, fixed by the contract
//! (docs/ABI.md, "Struct layouts") so that they map onto IEC 61131-3
//! STRUCTs; the header checks the same offsets with `_Static_assert`
//! (`capi/cbindgen.toml`, trailer).

use core::mem::{offset_of, size_of};

use crate::{FhgpcConfig, FhgpcDiagnostics, FhgpcStepInput, FhgpcStepOutput, FhgpcTuning};

const _: () = {
    assert!(size_of::<FhgpcConfig>() == 152);
    assert!(offset_of!(FhgpcConfig, struct_size) == 0);
    assert!(offset_of!(FhgpcConfig, sample_time) == 8);
    assert!(offset_of!(FhgpcConfig, n_sets) == 16);
    assert!(offset_of!(FhgpcConfig, u_min) == 24);
    assert!(offset_of!(FhgpcConfig, u_max) == 32);
    assert!(offset_of!(FhgpcConfig, du_max) == 40);
    assert!(offset_of!(FhgpcConfig, na) == 48);
    assert!(offset_of!(FhgpcConfig, nb) == 52);
    assert!(offset_of!(FhgpcConfig, nd) == 56);
    assert!(offset_of!(FhgpcConfig, nd_max) == 60);
    assert!(offset_of!(FhgpcConfig, forgetting) == 64);
    assert!(offset_of!(FhgpcConfig, p0) == 72);
    assert!(offset_of!(FhgpcConfig, hp) == 80);
    assert!(offset_of!(FhgpcConfig, hc) == 84);
    assert!(offset_of!(FhgpcConfig, lambda) == 88);
    assert!(offset_of!(FhgpcConfig, dv_max) == 96);
    assert!(offset_of!(FhgpcConfig, y_min) == 104);
    assert!(offset_of!(FhgpcConfig, y_max) == 112);
    assert!(offset_of!(FhgpcConfig, xi) == 120);
    assert!(offset_of!(FhgpcConfig, ref_filter_pole) == 128);
    assert!(offset_of!(FhgpcConfig, backlash) == 136);
    assert!(offset_of!(FhgpcConfig, u_init) == 144);
    assert!(size_of::<FhgpcTuning>() == 88);
    assert!(offset_of!(FhgpcTuning, struct_size) == 0);
    assert!(offset_of!(FhgpcTuning, output_penalty) == 8);
    assert!(offset_of!(FhgpcTuning, qp_max_iter) == 16);
    assert!(offset_of!(FhgpcTuning, mip_max_nodes) == 20);
    assert!(offset_of!(FhgpcTuning, prior_time_constant) == 24);
    assert!(offset_of!(FhgpcTuning, covariance_max) == 32);
    assert!(offset_of!(FhgpcTuning, forgetting_max) == 40);
    assert!(offset_of!(FhgpcTuning, noise_std) == 48);
    assert!(offset_of!(FhgpcTuning, excitation_threshold) == 56);
    assert!(offset_of!(FhgpcTuning, accept_window) == 64);
    assert!(offset_of!(FhgpcTuning, dither_amplitude) == 72);
    assert!(offset_of!(FhgpcTuning, probe_amplitude) == 80);
    assert!(size_of::<FhgpcStepInput>() == 40);
    assert!(offset_of!(FhgpcStepInput, struct_size) == 0);
    assert!(offset_of!(FhgpcStepInput, setpoint) == 8);
    assert!(offset_of!(FhgpcStepInput, y) == 16);
    assert!(offset_of!(FhgpcStepInput, y_quality) == 24);
    assert!(offset_of!(FhgpcStepInput, mode) == 28);
    assert!(offset_of!(FhgpcStepInput, u_applied) == 32);
    assert!(size_of::<FhgpcStepOutput>() == 24);
    assert!(offset_of!(FhgpcStepOutput, struct_size) == 0);
    assert!(offset_of!(FhgpcStepOutput, u) == 8);
    assert!(offset_of!(FhgpcStepOutput, fallback_level) == 16);
    assert!(offset_of!(FhgpcStepOutput, flags) == 20);
    assert!(size_of::<FhgpcDiagnostics>() == 80);
    assert!(offset_of!(FhgpcDiagnostics, struct_size) == 0);
    assert!(offset_of!(FhgpcDiagnostics, steps) == 8);
    assert!(offset_of!(FhgpcDiagnostics, w) == 16);
    assert!(offset_of!(FhgpcDiagnostics, v) == 24);
    assert!(offset_of!(FhgpcDiagnostics, dv) == 32);
    assert!(offset_of!(FhgpcDiagnostics, u) == 40);
    assert!(offset_of!(FhgpcDiagnostics, y_pred) == 48);
    assert!(offset_of!(FhgpcDiagnostics, prediction_error) == 56);
    assert!(offset_of!(FhgpcDiagnostics, nd_estimate) == 64);
    assert!(offset_of!(FhgpcDiagnostics, qp_iterations) == 68);
    assert!(offset_of!(FhgpcDiagnostics, mip_nodes) == 72);
    assert!(offset_of!(FhgpcDiagnostics, flags) == 76);
};
