# A simulation sample -> the renderer's plain Scene (and the trail of past
# headings): shared by the server's frames and usv-snapshot.
add_library(usv_scene scene_builder.cpp)
target_include_directories(usv_scene PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(usv_scene PUBLIC usv_sim PRIVATE usv_options)
