# The three programs and the command-line parser they share.
add_library(usv_cli cli.cpp)
target_include_directories(usv_cli PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(usv_cli PUBLIC usv_io PRIVATE usv_options)

add_executable(usv-sim usv_sim_main.cpp)
target_link_libraries(usv-sim PRIVATE usv_cli Threads::Threads usv_options)

# Composes sim and render through the scene builder, so neither library depends on the other.
add_executable(usv-snapshot usv_snapshot_main.cpp)
target_link_libraries(usv-snapshot PRIVATE usv_cli usv_scene usv_render usv_options)

add_executable(usv-server usv_server_main.cpp)
target_link_libraries(usv-server PRIVATE usv_cli usv_server usv_render_service usv_scene usv_options)
# The dashboard's folder when --web is not given: the checkout's web/.
target_compile_definitions(usv-server PRIVATE USV_DEFAULT_WEB_DIR="${PROJECT_SOURCE_DIR}/web"
                           USV_DEFAULT_LESSONS_DIR="${PROJECT_SOURCE_DIR}/lessons")
