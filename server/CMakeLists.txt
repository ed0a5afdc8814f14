# The only targets with threads, pacing, HTTP and JSON on the wire.
add_library(usv_server session.cpp http_server.cpp)
target_include_directories(usv_server PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(usv_server PUBLIC usv_io Threads::Threads PRIVATE PkgConfig::HTTPLIB usv_options)

add_executable(usv-server main.cpp)
target_link_libraries(usv-server PRIVATE usv_server usv_options)
