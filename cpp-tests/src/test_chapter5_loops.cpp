// Chapter 5 in closed loop through the C ABI: system_a, system_b, system_c and
// system_a_backlash, each with iae_late <= 1.05 x the known-model ORACLE's
// (assertions in chapter5_abi_loop.hpp). The varying plant has its own test,
// test_chapter5_loops_varying.cpp.
#include "chapter5_abi_loop.hpp"

int main() {
  chapter5::closed_loop("system_a", 1.05);
  chapter5::closed_loop("system_b", 1.05);
  chapter5::closed_loop("system_c", 1.05);
  chapter5::closed_loop("system_a_backlash", 1.05);
  return fhgpc_test::finish("test_chapter5_loops");
}
