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
    assert!(size_of::<FhgpcTuning>() == 104);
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
    assert!(offset_of!(FhgpcTuning, oscillation_monitor) == 88);
    assert!(offset_of!(FhgpcTuning, actuator_move_penalty) == 92);
    assert!(offset_of!(FhgpcTuning, backlash_compensation) == 96);
    assert!(offset_of!(FhgpcTuning, time_budget_us) == 100);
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
    assert!(size_of::<FhgpcDiagnostics>() == 88);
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
    assert!(offset_of!(FhgpcDiagnostics, oscillations) == 80);
};

/// docs/ABI.md keeps in step with the header: it names every constant and
/// function the header declares (a building block's function through its
/// group, `fhgpc_qp_*`), so a new symbol without a contract fails here.
#[cfg(test)]
mod tests {
    #[test]
    fn the_contract_names_every_symbol_of_the_header() {
        let root = concat!(env!("CARGO_MANIFEST_DIR"), "/..");
        let header = std::fs::read_to_string(format!("{root}/include/fhgpc.h")).unwrap();
        let contract = std::fs::read_to_string(format!("{root}/docs/ABI.md")).unwrap();
        let words = |prefix: &'static str| {
            let text = &header;
            text.match_indices(prefix)
                .filter(move |(i, _)| {
                    text[..*i]
                        .chars()
                        .next_back()
                        .map_or(true, |c| !c.is_ascii_alphanumeric() && c != '_')
                })
                .map(move |(i, _)| {
                    let end = text[i..]
                        .find(|c: char| !c.is_ascii_alphanumeric() && c != '_')
                        .map_or(text.len(), |e| i + e);
                    &text[i..end]
                })
        };
        // The include guard and the layout check's own macros are the
        // header's machinery, not part of the contract.
        let machinery = [
            "FHGPC_H",
            "FHGPC_LAYOUT",
            "FHGPC_LAYOUT_CHECKED",
            "FHGPC_LAYOUT_NAME",
            "FHGPC_LAYOUT_NAME2",
            "FHGPC_LAYOUT_CHECK_",
        ];
        let mut missing: Vec<&str> = words("FHGPC_")
            .filter(|c| !machinery.contains(c) && !contract.contains(c))
            .collect();
        missing.extend(words("fhgpc_").filter(|f| {
            let group = f.split('_').nth(1).unwrap_or("");
            !contract.contains(f) && !contract.contains(&format!("fhgpc_{group}_*"))
        }));
        missing.sort_unstable();
        missing.dedup();
        assert!(missing.is_empty(), "not in docs/ABI.md: {missing:?}");
    }
}
