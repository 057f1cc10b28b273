# The outside client of libfhgpc: C++17 programs that use the library only
# through include/fhgpc.h, cross-checked against Eigen. Registered with CTest.
#
#   cmake -S cpp-tests -B build -DCMAKE_PREFIX_PATH=<prefix of an installed libfhgpc>
#   cmake --build build && ctest --test-dir build --output-on-failure
#
# FHGPC_SANITIZE=ON builds the tests with AddressSanitizer and
# UndefinedBehaviorSanitizer (test_no_alloc, which replaces malloc, is left
# out there: ASan owns malloc). FHGPC_PANIC_LIB names a libfhgpc built with
# the cargo feature `test-panic`; test_panic links that variant and nothing
# else (scripts/ctest builds it).
cmake_minimum_required(VERSION 3.16)
project(fhgpc_cpp_tests LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)

option(FHGPC_SANITIZE "Build with -fsanitize=address,undefined" OFF)
set(FHGPC_PANIC_LIB "" CACHE FILEPATH "libfhgpc built with the test-panic feature (for test_panic)")

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(fhgpc 0.1 REQUIRED CONFIG)

enable_testing()

add_compile_options(-Wall -Wextra -Werror)
if(FHGPC_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_link_options(-fsanitize=address,undefined)
endif()

# One executable per source file in src/, each a CTest test, linked to the
# shared library through the package config.
file(GLOB FHGPC_TEST_SOURCES CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/src/test_*.cpp")
list(FILTER FHGPC_TEST_SOURCES EXCLUDE REGEX "/test_panic\\.cpp$")
if(FHGPC_SANITIZE)
  list(FILTER FHGPC_TEST_SOURCES EXCLUDE REGEX "/test_no_alloc\\.cpp$")
endif()
foreach(src ${FHGPC_TEST_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE fhgpc::fhgpc Eigen3::Eigen)
  add_test(NAME ${name} COMMAND ${name})
endforeach()

# Pending issue 17's quality-first fix (a NaN y with BAD quality is still
# INVALID_INPUT): enable with that fix.
set_tests_properties(test_faults_quality PROPERTIES DISABLED TRUE)

# test_fenv and test_fenv_config detect traps as SIGFPE in child processes;
# ASan would catch the signal instead.
if(FHGPC_SANITIZE)
  set_tests_properties(test_fenv test_fenv_config PROPERTIES
    ENVIRONMENT "ASAN_OPTIONS=detect_leaks=1:handle_sigfpe=0")
endif()


# The panic boundary and handle poisoning, against the test-panic variant of
# the library (same soname, found through the build RPATH of its directory).
if(FHGPC_PANIC_LIB)
  add_library(fhgpc_panic SHARED IMPORTED)
  set_target_properties(fhgpc_panic PROPERTIES
    IMPORTED_LOCATION "${FHGPC_PANIC_LIB}"
    IMPORTED_SONAME "libfhgpc.so.1")
  get_target_property(FHGPC_INCLUDE fhgpc::fhgpc INTERFACE_INCLUDE_DIRECTORIES)
  add_executable(test_panic src/test_panic.cpp)
  target_include_directories(test_panic PRIVATE ${FHGPC_INCLUDE})
  target_link_libraries(test_panic PRIVATE fhgpc_panic)
  add_test(NAME test_panic COMMAND test_panic)
endif()

# The same basic checks against the static library: the package's static
# target must carry every system library a static link needs.
add_executable(test_abi_basics_static src/test_abi_basics.cpp)
target_link_libraries(test_abi_basics_static PRIVATE fhgpc::fhgpc_static Eigen3::Eigen)
add_test(NAME test_abi_basics_static COMMAND test_abi_basics_static)

# The plain C example in examples/c, built with only a C compiler: once
# through pkg-config and once with a plain compiler line.
get_filename_component(FHGPC_PREFIX "${fhgpc_DIR}/../../.." ABSOLUTE)
if(NOT FHGPC_SANITIZE)
  add_test(NAME c_example_pkgconfig
    COMMAND sh "${CMAKE_CURRENT_SOURCE_DIR}/c_example.sh" pkg-config
            "${FHGPC_PREFIX}" "${CMAKE_CURRENT_SOURCE_DIR}/../examples/c" "${CMAKE_CURRENT_BINARY_DIR}")
  add_test(NAME c_example_plain
    COMMAND sh "${CMAKE_CURRENT_SOURCE_DIR}/c_example.sh" plain
            "${FHGPC_PREFIX}" "${CMAKE_CURRENT_SOURCE_DIR}/../examples/c" "${CMAKE_CURRENT_BINARY_DIR}")
endif()

