# The ship picture as data and its tessellation: no GL, no simulation.
add_library(usv_picture picture.cpp geometry.cpp)
target_include_directories(usv_picture PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(usv_picture PRIVATE usv_options)

# Scene struct in, pixels and PNG out. Knows nothing of the simulation.
add_library(usv_render osmesa_renderer.cpp png.cpp compare.cpp)
target_include_directories(usv_render PUBLIC ${PROJECT_SOURCE_DIR})
# OSMesa only: adding -lGL would let glvnd's libGL take the gl* symbols.
target_link_libraries(usv_render PUBLIC usv_picture PNG::PNG PRIVATE PkgConfig::OSMESA usv_options)
