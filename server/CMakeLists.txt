# The only library with threads, pacing, HTTP and JSON on the wire.
add_library(usv_server journal.cpp http_message.cpp http_transport.cpp sockets.cpp ids.cpp sample_ring.cpp stream_channel.cpp session.cpp session_manager.cpp pacer.cpp views.cpp batch.cpp stream_hub.cpp static_files.cpp service.cpp requests.cpp routes.cpp class_routes.cpp classes.cpp archive.cpp http_server.cpp)
target_include_directories(usv_server PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(usv_server PUBLIC usv_io usv_scene Threads::Threads PRIVATE usv_options PkgConfig::SQLITE3 PkgConfig::LIBCRYPTO PkgConfig::LIBARCHIVE)

# The render thread for GET .../frame.png: composed with the server in main().
add_library(usv_render_service render_service.cpp)
target_include_directories(usv_render_service PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(usv_render_service PUBLIC usv_render Threads::Threads PRIVATE usv_options)
