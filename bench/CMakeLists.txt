add_executable(usv-bench sim_bench.cpp)
target_link_libraries(usv-bench PRIVATE usv_sim benchmark::benchmark usv_options)

add_executable(usv-load usv_load.cpp)
target_link_libraries(usv-load PRIVATE usv_io nlohmann_json::nlohmann_json PkgConfig::HTTPLIB CURL::libcurl Threads::Threads usv_options)

add_executable(usv-render-bench render_bench.cpp)
target_link_libraries(usv-render-bench PRIVATE usv_render benchmark::benchmark usv_options)

add_executable(usv-server-bench server_bench.cpp)
target_link_libraries(usv-server-bench PRIVATE usv_server benchmark::benchmark usv_options)

add_executable(usv-restore-bench restore_bench.cpp)
target_link_libraries(usv-restore-bench PRIVATE usv_server PkgConfig::SQLITE3 usv_options)
