// Chapter 5 in closed loop through the C ABI: the varying plant of section
// 5.2.4 (tau 120 -> 60 at 5535 s, -> 20 at 10640 s, f exp_b -> cubic at
// 16040 s, tuning unchanged), with iae_late <= 1.15 x the known-model
// ORACLE's (assertions in chapter5_abi_loop.hpp).
#include "chapter5_abi_loop.hpp"

int main() {
  chapter5::closed_loop("varying", 1.15);
  return fhgpc_test::finish("test_chapter5_loops_varying");
}
