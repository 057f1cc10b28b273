# CMake package configuration of libfhgpc, relocatable: it finds the library
# and header relative to its own place, <prefix>/lib/cmake/fhgpc, and the
# file names of the target it was installed for in fhgpcLibraries.cmake
# (written by scripts/install-lib).
#
#   find_package(fhgpc 0.1 REQUIRED)
#   target_link_libraries(app PRIVATE fhgpc::fhgpc)          # shared
#   target_link_libraries(app PRIVATE fhgpc::fhgpc_static)   # static
get_filename_component(_fhgpc_prefix "${CMAKE_CURRENT_LIST_DIR}/../../.." ABSOLUTE)
include("${CMAKE_CURRENT_LIST_DIR}/fhgpcLibraries.cmake")

# A target without shared libraries (a bare-metal PLC runtime) has only
# the static one.
if(FHGPC_SHARED_FILE AND NOT TARGET fhgpc::fhgpc)
  add_library(fhgpc::fhgpc SHARED IMPORTED)
  set_target_properties(fhgpc::fhgpc PROPERTIES
    IMPORTED_LOCATION "${_fhgpc_prefix}/lib/${FHGPC_SHARED_FILE}"
    IMPORTED_SONAME "${FHGPC_SHARED_FILE}"
    INTERFACE_INCLUDE_DIRECTORIES "${_fhgpc_prefix}/include")
endif()

if(NOT TARGET fhgpc::fhgpc_static)
  add_library(fhgpc::fhgpc_static STATIC IMPORTED)
  set_target_properties(fhgpc::fhgpc_static PROPERTIES
    IMPORTED_LOCATION "${_fhgpc_prefix}/lib/${FHGPC_STATIC_FILE}"
    INTERFACE_INCLUDE_DIRECTORIES "${_fhgpc_prefix}/include")
  if(FHGPC_NATIVE_STATIC_LIBS)
    set_target_properties(fhgpc::fhgpc_static PROPERTIES
      INTERFACE_LINK_LIBRARIES "${FHGPC_NATIVE_STATIC_LIBS}")
  endif()
endif()

unset(_fhgpc_prefix)
set(fhgpc_FOUND TRUE)
