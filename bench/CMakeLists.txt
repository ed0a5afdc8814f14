add_executable(usv-bench sim_bench.cpp)
target_link_libraries(usv-bench PRIVATE usv_sim benchmark::benchmark usv_options)
