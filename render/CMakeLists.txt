# The ship picture as data and its tessellation: no GL, no simulation.
add_library(usv_picture picture.cpp geometry.cpp)
target_include_directories(usv_picture PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(usv_picture PRIVATE usv_options)

# Scene struct in, pixels and PNG out. Knows nothing of the simulation.
# Backends: OSMesa where it is installed (Mesa 25.1 and later have none) and
# EGL without a display where libEGL is; at least one. GL functions come
# from the backend's GetProcAddress: never link -lGL or -lOpenGL, whose gl*
# symbols would take the place of OSMesa's (render/gl_pipeline.hpp).
option(USV_WITH_OSMESA "Build the OSMesa backend where OSMesa is installed" ON)
option(USV_WITH_EGL "Build the EGL backend where libEGL is installed" ON)
if(USV_WITH_OSMESA)
  pkg_check_modules(OSMESA IMPORTED_TARGET osmesa)
endif()
if(USV_WITH_EGL)
  pkg_check_modules(EGL IMPORTED_TARGET egl)
endif()
if(NOT OSMESA_FOUND AND NOT EGL_FOUND)
  message(FATAL_ERROR "No render backend: install libegl-dev and libegl-mesa0 (EGL), or libosmesa6-dev (OSMesa)")
endif()
add_library(usv_render renderer.cpp gl_pipeline.cpp png.cpp compare.cpp)
target_include_directories(usv_render PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(usv_render PUBLIC usv_picture PNG::PNG PRIVATE usv_options)
set(USV_RENDER_BACKENDS "")
if(OSMESA_FOUND)
  target_sources(usv_render PRIVATE osmesa_renderer.cpp)
  target_link_libraries(usv_render PRIVATE PkgConfig::OSMESA)
  target_compile_definitions(usv_render PRIVATE USV_HAVE_OSMESA=1)
  list(APPEND USV_RENDER_BACKENDS osmesa)
endif()
if(EGL_FOUND)
  target_sources(usv_render PRIVATE egl_renderer.cpp)
  target_link_libraries(usv_render PRIVATE PkgConfig::EGL)
  target_compile_definitions(usv_render PRIVATE USV_HAVE_EGL=1)
  list(APPEND USV_RENDER_BACKENDS egl)
endif()
set(USV_RENDER_BACKENDS ${USV_RENDER_BACKENDS} PARENT_SCOPE)
message(STATUS "Render backends: ${USV_RENDER_BACKENDS}")
