# CMake package for libstampd_client, the stampd client C library.
#
#   find_package(stampd_client 0.1 REQUIRED)
#   target_link_libraries(app PRIVATE stampd_client::stampd_client)         # shared
#   target_link_libraries(app PRIVATE stampd_client::stampd_client_static)  # static
#
# Installed as <prefix>/lib/cmake/stampd_client/ (the Debian package: /usr/lib/cmake/...),
# with the libraries in <prefix>/lib and stampd.h in <prefix>/include; the prefix comes from
# this file's own place, so a copy of the tree anywhere works with CMAKE_PREFIX_PATH.

get_filename_component(_stampd_prefix "${CMAKE_CURRENT_LIST_DIR}/../../.." ABSOLUTE)
set(_stampd_libdir "${_stampd_prefix}/lib")
set(stampd_client_INCLUDE_DIR "${_stampd_prefix}/include")

if(NOT EXISTS "${stampd_client_INCLUDE_DIR}/stampd.h")
  set(stampd_client_FOUND FALSE)
  set(stampd_client_NOT_FOUND_MESSAGE
      "stampd.h is not in ${stampd_client_INCLUDE_DIR} (next to this package's lib/)")
  return()
endif()

if(EXISTS "${_stampd_libdir}/libstampd_client.so" AND NOT TARGET stampd_client::stampd_client)
  add_library(stampd_client::stampd_client SHARED IMPORTED)
  set_target_properties(stampd_client::stampd_client PROPERTIES
    IMPORTED_LOCATION "${_stampd_libdir}/libstampd_client.so"
    INTERFACE_INCLUDE_DIRECTORIES "${stampd_client_INCLUDE_DIR}")
endif()

if(EXISTS "${_stampd_libdir}/libstampd_client.a" AND NOT TARGET stampd_client::stampd_client_static)
  # The static library is Rust code: it needs the C library's threads, dl and math.
  include(CMakeFindDependencyMacro)
  find_dependency(Threads)
  add_library(stampd_client::stampd_client_static STATIC IMPORTED)
  set_target_properties(stampd_client::stampd_client_static PROPERTIES
    IMPORTED_LOCATION "${_stampd_libdir}/libstampd_client.a"
    INTERFACE_INCLUDE_DIRECTORIES "${stampd_client_INCLUDE_DIR}"
    INTERFACE_LINK_LIBRARIES "Threads::Threads;${CMAKE_DL_LIBS};m")
endif()

if(NOT TARGET stampd_client::stampd_client AND NOT TARGET stampd_client::stampd_client_static)
  set(stampd_client_FOUND FALSE)
  set(stampd_client_NOT_FOUND_MESSAGE
      "neither libstampd_client.so nor libstampd_client.a is in ${_stampd_libdir}")
endif()
unset(_stampd_libdir)
unset(_stampd_prefix)
