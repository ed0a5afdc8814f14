cmake_minimum_required(VERSION 3.20)
project(usv_heading_lab LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)

# USV_SANITIZE: "" (none), "address,undefined" or "thread".
set(USV_SANITIZE "" CACHE STRING "Sanitizers to build with")

# Warnings and sanitizers go on every project target through this interface
# target, never through global flags.
add_library(usv_options INTERFACE)
target_compile_options(usv_options INTERFACE -Wall -Wextra -Wpedantic)
if(USV_SANITIZE)
  target_compile_options(usv_options INTERFACE -fsanitize=${USV_SANITIZE} -fno-omit-frame-pointer
                                               -fno-sanitize-recover=all)
  target_link_options(usv_options INTERFACE -fsanitize=${USV_SANITIZE})
endif()

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(Threads REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)
pkg_check_modules(OSMESA REQUIRED IMPORTED_TARGET osmesa)
find_package(PNG REQUIRED)
find_package(GTest REQUIRED)
find_package(benchmark REQUIRED)
find_package(CURL REQUIRED)  # usv-load's streaming clients

add_subdirectory(sim)
add_subdirectory(render)
add_subdirectory(scene)
add_subdirectory(io)
add_subdirectory(server)
add_subdirectory(apps)

enable_testing()
add_subdirectory(tests)
add_subdirectory(bench)
