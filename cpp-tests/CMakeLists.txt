# The outside client of libfhgpc: C++17 programs that use the library only
# through include/fhgpc.h, cross-checked against Eigen. Registered with CTest.
#
#   cmake -S cpp-tests -B build -DCMAKE_PREFIX_PATH=<prefix of an installed libfhgpc>
#   cmake --build build && ctest --test-dir build --output-on-failure
#
# FHGPC_SANITIZE=ON builds the tests with AddressSanitizer and
# UndefinedBehaviorSanitizer.
cmake_minimum_required(VERSION 3.16)
project(fhgpc_cpp_tests LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)

option(FHGPC_SANITIZE "Build with -fsanitize=address,undefined" OFF)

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
foreach(src ${FHGPC_TEST_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE fhgpc::fhgpc Eigen3::Eigen)
  add_test(NAME ${name} COMMAND ${name})
endforeach()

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
