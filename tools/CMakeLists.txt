# JSON/CLI/CSV conversions shared by the programs (not part of the pure sim library).
add_library(usv_io usv_io.cpp)
target_include_directories(usv_io PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(usv_io PUBLIC usv_sim nlohmann_json::nlohmann_json PRIVATE usv_options)

add_executable(usv-sim usv_sim_main.cpp)
target_link_libraries(usv-sim PRIVATE usv_io Threads::Threads usv_options)

# Composes sim and render: its own target, so neither library depends on the other.
add_executable(usv-snapshot usv_snapshot_main.cpp)
target_link_libraries(usv-snapshot PRIVATE usv_io usv_render usv_options)
