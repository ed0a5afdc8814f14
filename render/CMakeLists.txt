# Scene struct in, pixels and PNG out. Knows nothing of the simulation.
add_library(usv_render geometry.cpp osmesa_renderer.cpp png.cpp compare.cpp)
target_include_directories(usv_render PUBLIC ${PROJECT_SOURCE_DIR})
# OSMesa only: adding -lGL would let glvnd's libGL take the gl* symbols.
target_link_libraries(usv_render PUBLIC PNG::PNG PRIVATE PkgConfig::OSMESA usv_options)
