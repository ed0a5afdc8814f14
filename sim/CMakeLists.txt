# The pure simulation library: no I/O, threads, clocks, JSON or globals.
add_library(usv_sim
  params.cpp
  metrics.cpp
  simulation.cpp
  lyapunov.cpp)
target_include_directories(usv_sim PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(usv_sim PUBLIC Eigen3::Eigen PRIVATE usv_options)

# The RK4 stages and the metrics write sample values as scalars and read them
# back as 2-wide vectors when GCC vectorizes them; the failed store-to-load
# forwarding on the loop's critical path cost ~30 ns a sample (docs/BENCHMARKS.md).
set_source_files_properties(simulation.cpp metrics.cpp PROPERTIES
  COMPILE_OPTIONS "-fno-tree-slp-vectorize;-fno-tree-loop-vectorize")
