# The pure simulation library: no I/O, threads, clocks, JSON or globals.
add_library(usv_sim
  params.cpp
  comparison.cpp
  sweep.cpp
  experiment.cpp
  challenge.cpp
  metrics.cpp
  link.cpp
  simulation.cpp
  lyapunov.cpp
  sensitivity.cpp)
target_include_directories(usv_sim PUBLIC ${PROJECT_SOURCE_DIR})
# Eigen stays private: no header other modules include uses it.
target_link_libraries(usv_sim PRIVATE Eigen3::Eigen usv_options)
