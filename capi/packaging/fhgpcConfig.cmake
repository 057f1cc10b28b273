# CMake package configuration of libfhgpc, relocatable: it finds the library
# and header relative to its own place, <prefix>/lib/cmake/fhgpc.
#
#   find_package(fhgpc 0.1 REQUIRED)
#   target_link_libraries(app PRIVATE fhgpc::fhgpc)          # shared
#   target_link_libraries(app PRIVATE fhgpc::fhgpc_static)   # static
get_filename_component(_fhgpc_prefix "${CMAKE_CURRENT_LIST_DIR}/../../.." ABSOLUTE)

if(NOT TARGET fhgpc::fhgpc)
  add_library(fhgpc::fhgpc SHARED IMPORTED)
  set_target_properties(fhgpc::fhgpc PROPERTIES
    IMPORTED_LOCATION "${_fhgpc_prefix}/lib/libfhgpc.so.1"
    IMPORTED_SONAME "libfhgpc.so.1"
    INTERFACE_INCLUDE_DIRECTORIES "${_fhgpc_prefix}/include")
endif()

if(NOT TARGET fhgpc::fhgpc_static)
  add_library(fhgpc::fhgpc_static STATIC IMPORTED)
  include("${CMAKE_CURRENT_LIST_DIR}/fhgpcNativeLibs.cmake")
  set_target_properties(fhgpc::fhgpc_static PROPERTIES
    IMPORTED_LOCATION "${_fhgpc_prefix}/lib/libfhgpc.a"
    INTERFACE_INCLUDE_DIRECTORIES "${_fhgpc_prefix}/include"
    INTERFACE_LINK_LIBRARIES "${FHGPC_NATIVE_STATIC_LIBS}")
endif()

unset(_fhgpc_prefix)
set(fhgpc_FOUND TRUE)
