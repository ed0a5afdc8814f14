# JSON and CSV adapters of the simulation's and the picture's plain structs:
# no command-line parsing, no printing.
add_library(usv_io io.cpp trajectory.cpp experiment.cpp)
target_include_directories(usv_io PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(usv_io PUBLIC usv_sim usv_picture nlohmann_json::nlohmann_json PRIVATE usv_options)
