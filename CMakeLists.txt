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
find_package(PNG REQUIRED)
# The journal (server/journal.hpp): Debian's SQLite, and OpenSSL's SHA-256 for the tokens it keeps.
pkg_check_modules(SQLITE3 REQUIRED IMPORTED_TARGET sqlite3)
pkg_check_modules(LIBCRYPTO REQUIRED IMPORTED_TARGET libcrypto)
pkg_check_modules(LIBARCHIVE REQUIRED IMPORTED_TARGET libarchive)
# The tests and benchmarks only: GoogleTest, Google Benchmark, cpp-httplib
# (the tests' HTTP client), libcurl (usv-load's streaming clients).
# ./scripts/demo builds the server without them.
find_package(GTest QUIET)
find_package(benchmark QUIET)
find_package(CURL QUIET)
pkg_check_modules(HTTPLIB QUIET IMPORTED_TARGET cpp-httplib)

add_subdirectory(sim)
add_subdirectory(render)
add_subdirectory(scene)
add_subdirectory(io)
add_subdirectory(server)
add_subdirectory(apps)

if(GTest_FOUND AND benchmark_FOUND AND CURL_FOUND AND HTTPLIB_FOUND)
  enable_testing()
  add_subdirectory(tests)
  add_subdirectory(bench)
else()
  message(STATUS "Tests and benchmarks off: they need libgtest-dev, libbenchmark-dev, libcurl4-openssl-dev "
                 "and libcpp-httplib-dev (./scripts/test installs them)")
endif()
