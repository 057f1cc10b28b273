// NaN bursts of 1, 20 and 200 samples with BAD and UNCERTAIN quality, as
// docs/ABI.md has it: with BAD or UNCERTAIN quality y is not inspected, the
// call returns OK with the output held and MEASUREMENT_REJECT set, and the
// sample count advances; the loop settles afterwards (issue 17: before the
// quality-first fix a NaN y was rejected before its quality was read).
#include <cstdio>

#include "check.hpp"
#include "fault_rig.hpp"

using namespace fhgpc_test;

int main() {
  for (int len : {1, 20, 200}) {
    std::printf("NaN burst of %d with BAD, then UNCERTAIN quality\n", len);
    Rig rig;
    const uint64_t steps = rig.steps();
    const double u0 = rig.u;
    for (uint32_t q : {FHGPC_QUALITY_BAD, FHGPC_QUALITY_UNCERTAIN}) {
      for (int k = 0; k < len; ++k) {
        FhgpcStepOutput out;
        CHECK(rig.sample(0.4, qnan(), q, FHGPC_MODE_AUTO, qnan(), &out) == FHGPC_STATUS_OK);
        CHECK(out.u == u0);
        CHECK((out.flags & FHGPC_FLAG_MEASUREMENT_REJECT) != 0);
      }
    }
    CHECK(rig.steps() == steps + 2 * static_cast<uint64_t>(len));
    rig.settles(0.4, 300, "after the burst");
  }
  return finish("test_faults_quality");
}
