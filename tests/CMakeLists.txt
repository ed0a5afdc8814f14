include(GoogleTest)

# sim tests link only the sim library and GoogleTest: that proves sim is pure.
add_executable(sim_tests sim/blocks_test.cpp sim/simulation_test.cpp sim/params_test.cpp sim/channels_test.cpp sim/sweep_test.cpp sim/link_test.cpp sim/ship_test.cpp sim/snapshot_test.cpp
                         sim/comparison_test.cpp)
target_link_libraries(sim_tests PRIVATE usv_sim Eigen3::Eigen GTest::gtest_main usv_options)
gtest_discover_tests(sim_tests DISCOVERY_TIMEOUT 60 PROPERTIES LABELS unit)

add_executable(io_tests io/io_test.cpp io/lessons_test.cpp io/metric_table_test.cpp)
target_link_libraries(io_tests PRIVATE usv_io GTest::gtest_main usv_options)
target_compile_definitions(io_tests PRIVATE USV_LESSONS_DIR="${PROJECT_SOURCE_DIR}/lessons")
gtest_discover_tests(io_tests DISCOVERY_TIMEOUT 60 PROPERTIES LABELS unit)

add_executable(scene_tests scene/scene_builder_test.cpp)
target_link_libraries(scene_tests PRIVATE usv_scene GTest::gtest_main usv_options)
gtest_discover_tests(scene_tests DISCOVERY_TIMEOUT 60 PROPERTIES LABELS unit)

add_executable(cli_tests apps/cli_flags_test.cpp)
target_link_libraries(cli_tests PRIVATE usv_cli GTest::gtest_main usv_options)
gtest_discover_tests(cli_tests DISCOVERY_TIMEOUT 60 PROPERTIES LABELS unit)

# The CLI as a user runs it: exit codes, files written or not.
add_test(NAME cli.usv_sim COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/apps/cli_test.sh $<TARGET_FILE:usv-sim>)
add_test(NAME cli.usv_server_flags COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/apps/server_flags_test.sh $<TARGET_FILE:usv-server>)
# The paper's runs against the sums of what usv-sim wrote before the link existed.
add_test(NAME cli.paper_outputs COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/apps/paper_outputs_test.sh $<TARGET_FILE:usv-sim>)
# A full disk under the journal (a file-size limit, and a tmpfs as root).
add_test(NAME cli.journal_full_disk COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/apps/journal_full_test.sh $<TARGET_FILE:usv-server>)
set_tests_properties(cli.usv_sim cli.usv_server_flags cli.paper_outputs cli.journal_full_disk PROPERTIES LABELS unit)

add_executable(server_tests server/http_server_test.cpp server/http_message_test.cpp server/static_files_test.cpp server/session_manager_test.cpp server/comparison_test.cpp server/stream_writer_test.cpp server/stream_hub_test.cpp
                            server/experiment_test.cpp server/service_test.cpp server/units_test.cpp server/journal_test.cpp
                            server/class_test.cpp)
target_link_libraries(server_tests PRIVATE usv_server PkgConfig::HTTPLIB PkgConfig::SQLITE3 PkgConfig::LIBARCHIVE GTest::gtest_main usv_options)
# The experiment test replays what a session recorded with usv-sim itself.
target_compile_definitions(server_tests PRIVATE USV_SIM_BIN="$<TARGET_FILE:usv-sim>")
add_dependencies(server_tests usv-sim)
gtest_discover_tests(server_tests DISCOVERY_TIMEOUT 60 PROPERTIES LABELS server)

# The load program in a short bounded mode: it checks behaviour (every stream
# connects, sessions keep real time, SIGTERM exits cleanly); its timing figures
# are printed for the record, not asserted (docs/BENCHMARKS.md has the full run).
add_test(NAME load.short COMMAND usv-load --server $<TARGET_FILE:usv-server>
         --clients 20 --seconds 3 --churn 200 --probes 10 --sweep-runs 64 --check)
set_tests_properties(load.short PROPERTIES LABELS load TIMEOUT 120)
# The same with a class of followers of one session and two readers that
# never read (they must be dropped, and the followers keep real time).
add_test(NAME load.followers_short COMMAND usv-load --server $<TARGET_FILE:usv-server>
         --clients 50 --followers --seconds 4 --churn 200 --probes 10 --slow-readers 2 --frame-clients 0 --check)
set_tests_properties(load.followers_short PROPERTIES LABELS load TIMEOUT 120)
# kill -9 under load: 200 streams and changes running, the server killed at
# 5 s and started again on its journal. It checks that every stream resumes
# within 2 s with the next sample (none missing, none twice), that every
# change answered 200 is in the restored timelines and no refused one, and
# that five sessions' streamed rows equal a headless replay of their
# experiments bit for bit.
add_test(NAME load.restart COMMAND usv-load --server $<TARGET_FILE:usv-server>
         --clients 200 --seconds 12 --restart-at 5 --churn 0 --probes 20 --frame-clients 0 --check)
set_tests_properties(load.restart PROPERTIES LABELS load TIMEOUT 120)
# A class: 100 students join by code (each from an address of its own behind
# the trusted proxy) and stream their own runs, the teacher's view twice a
# second, a note and a pushed setting at 10 s: every join answered, every
# tile in the view, every student's stream carries the note.
add_test(NAME load.class_short COMMAND usv-load --server $<TARGET_FILE:usv-server>
         --class 100 --seconds 12 --churn 0 --probes 10 --frame-clients 0 --check)
set_tests_properties(load.class_short PROPERTIES LABELS load TIMEOUT 120)

# deploy/nginx.conf with two servers behind Debian's nginx, on loopback.
add_test(NAME deploy.nginx COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/deploy/nginx_test.sh $<TARGET_FILE:usv-server>
         ${PROJECT_SOURCE_DIR}/deploy/nginx.conf)
set_tests_properties(deploy.nginx PROPERTIES LABELS deploy TIMEOUT 180)

# render tests link only the render library and GoogleTest.
add_executable(picture_tests render/picture_test.cpp)
target_link_libraries(picture_tests PRIVATE usv_picture GTest::gtest_main usv_options)
gtest_discover_tests(picture_tests DISCOVERY_TIMEOUT 60 PROPERTIES LABELS unit)

add_executable(render_tests render/render_test.cpp)
target_link_libraries(render_tests PRIVATE usv_render GTest::gtest_main usv_options)
target_compile_definitions(render_tests PRIVATE USV_GOLDEN_DIR="${CMAKE_CURRENT_SOURCE_DIR}/golden")

# The render tests and the golden snapshots once for each backend the build
# has (render/CMakeLists.txt): both must match the same golden images.
foreach(backend ${USV_RENDER_BACKENDS})
  gtest_discover_tests(render_tests DISCOVERY_TIMEOUT 60 TEST_PREFIX "${backend}."
                       PROPERTIES LABELS render ENVIRONMENT "GALLIUM_DRIVER=llvmpipe;USV_RENDERER=${backend}")
  set(snap usv-snapshot --renderer ${backend})
  # Paper scenario 1 at t = 0, 5, 50 through the snapshot tool, as CI runs it.
  add_test(NAME ${backend}.snapshot.paper1_golden
           COMMAND ${snap} --scenario paper-1 --at 0,5,50 --size 256x256
                   --compare ${CMAKE_CURRENT_SOURCE_DIR}/golden/paper1 --tolerance 2
                   --out ${CMAKE_BINARY_DIR}/snapshot-failures-${backend})
  # The same run with a comparison (unquantized, c1 = 0.3) drawn as a ghost;
  # without the ghost the same frames must not match (the ghost is really drawn).
  add_test(NAME ${backend}.snapshot.paper1_ghost_golden
           COMMAND ${snap} --scenario paper-1 --at 0,2,8 --size 256x256 --ghost chi=0,c1=0.3
                   --compare ${CMAKE_CURRENT_SOURCE_DIR}/golden/paper1_ghost --tolerance 2
                   --out ${CMAKE_BINARY_DIR}/snapshot-failures-ghost-${backend})
  add_test(NAME ${backend}.snapshot.ghost_golden_needs_the_ghost
           COMMAND ${snap} --scenario paper-1 --at 0,2,8 --size 256x256
                   --compare ${CMAKE_CURRENT_SOURCE_DIR}/golden/paper1_ghost --tolerance 2
                   --out ${CMAKE_BINARY_DIR}/snapshot-no-ghost-${backend})
  set_tests_properties(${backend}.snapshot.ghost_golden_needs_the_ghost PROPERTIES WILL_FAIL TRUE)
  set_tests_properties(${backend}.snapshot.paper1_golden ${backend}.snapshot.paper1_ghost_golden
                       ${backend}.snapshot.ghost_golden_needs_the_ghost PROPERTIES
                       LABELS render ENVIRONMENT GALLIUM_DRIVER=llvmpipe)
  # Every lesson has golden frames at its key moments, replayed from its file.
  foreach(lesson_at "01-what-quantization-costs|20,40" "02-why-the-rudder-chatters|20,40" "03-observer-speed|15"
                    "04-a-disturbance|20,25")
    string(REPLACE "|" ";" parts "${lesson_at}")
    list(GET parts 0 lesson)
    list(GET parts 1 at)
    add_test(NAME ${backend}.snapshot.lesson_${lesson}
             COMMAND ${snap} --experiment ${PROJECT_SOURCE_DIR}/lessons/${lesson}.json --at ${at} --size 256x256
                     --compare ${CMAKE_CURRENT_SOURCE_DIR}/golden/lessons/${lesson} --tolerance 2
                     --out ${CMAKE_BINARY_DIR}/snapshot-failures-${lesson}-${backend})
    set_tests_properties(${backend}.snapshot.lesson_${lesson} PROPERTIES LABELS render ENVIRONMENT GALLIUM_DRIVER=llvmpipe)
  endforeach()
endforeach()
# A missing golden is a failure, not a pass; an unknown backend is refused.
add_test(NAME snapshot.missing_golden_fails
         COMMAND usv-snapshot --at 0 --size 64x64 --compare ${CMAKE_BINARY_DIR}/no-such-golden
                 --out ${CMAKE_BINARY_DIR}/snapshot-missing)
add_test(NAME snapshot.unknown_renderer_fails
         COMMAND usv-snapshot --renderer vulkan --at 0 --size 64x64 --out ${CMAKE_BINARY_DIR}/snapshot-unknown)
set_tests_properties(snapshot.missing_golden_fails snapshot.unknown_renderer_fails PROPERTIES WILL_FAIL TRUE)
set_tests_properties(snapshot.missing_golden_fails snapshot.unknown_renderer_fails PROPERTIES
                     LABELS render ENVIRONMENT GALLIUM_DRIVER=llvmpipe)

add_executable(render_service_tests server/render_service_test.cpp)
target_link_libraries(render_service_tests PRIVATE usv_render_service GTest::gtest_main usv_options)
# A server test: its threads run under ThreadSanitizer too.
gtest_discover_tests(render_service_tests DISCOVERY_TIMEOUT 60 PROPERTIES LABELS server
                     ENVIRONMENT GALLIUM_DRIVER=llvmpipe)

# The dashboard in real headless Chromium (playwright-core from web/node_modules,
# Debian's /usr/bin/chromium). ./scripts/test installs both first.
find_program(NODE_EXECUTABLE node)
if(NODE_EXECUTABLE AND EXISTS /usr/bin/chromium AND EXISTS ${PROJECT_SOURCE_DIR}/web/node_modules/playwright-core)
  add_test(NAME web.dashboard COMMAND ${NODE_EXECUTABLE} --test ${CMAKE_CURRENT_SOURCE_DIR}/web/)
  # COST: the longest test (some 160 s) starts first, beside the others,
  # instead of alone after them.
  set_tests_properties(web.dashboard PROPERTIES LABELS web TIMEOUT 300 COST 1000
    ENVIRONMENT "USV_SERVER=$<TARGET_FILE:usv-server>;USV_SNAPSHOT=$<TARGET_FILE:usv-snapshot>;USV_WEB=${PROJECT_SOURCE_DIR}/web;USV_ARTIFACTS=${PROJECT_SOURCE_DIR}/test-artifacts")
else()
  message(WARNING "web.dashboard test skipped: needs node, /usr/bin/chromium and web/node_modules (run ./scripts/test)")
endif()

# What the sanitizer runs of ./scripts/test need (the labels unit, server and
# render): the test programs and the tools their tests run, not the
# benchmarks or the load program. A test program added above goes here too.
add_custom_target(sanitizer_tests)
add_dependencies(sanitizer_tests sim_tests io_tests scene_tests cli_tests server_tests picture_tests render_tests
                 render_service_tests usv-sim usv-server usv-snapshot)
