# A C++ controller over libstampd_client, found as a CMake package:
#   cmake -S client-lib/examples/cpp -B build -DCMAKE_PREFIX_PATH=/usr   # or a staged prefix
#   cmake --build build && build/speed_controller - - 2000 1500
cmake_minimum_required(VERSION 3.16)
project(stampd_speed_controller LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)

find_package(stampd_client 0.1 REQUIRED)

add_executable(speed_controller speed_controller.cpp)
target_compile_options(speed_controller PRIVATE -Wall -Wextra -Werror)
# STAMPD_STATIC=ON links libstampd_client.a instead of the shared library.
option(STAMPD_STATIC "link the static libstampd_client" OFF)
if(STAMPD_STATIC)
  target_link_libraries(speed_controller PRIVATE stampd_client::stampd_client_static)
else()
  target_link_libraries(speed_controller PRIVATE stampd_client::stampd_client)
endif()
