# Unit tests: one executable per module, labelled, each with a timeout.
function(symray_unit name)
  add_executable(${name} unit/${name}.c)
  target_link_libraries(${name} PRIVATE symray_io ZLIB::ZLIB)
  # white-box tests: the private headers of the core and the io layer too
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/src/core ${PROJECT_SOURCE_DIR}/src/io)
  add_test(NAME ${name} COMMAND ${name})
  set_tests_properties(${name} PROPERTIES LABELS unit TIMEOUT 300)
endfunction()

foreach(t test_exact test_steppers test_methods test_tracer test_camera test_sky test_png test_scene test_cli_request test_table test_hardcases test_diagnostics test_crop test_disk test_disk_rays test_motion test_stars)
  symray_unit(${t})
endforeach()

# Films: the test decodes the WebP it made (libwebpdemux).
pkg_check_modules(WEBPDEMUX REQUIRED IMPORTED_TARGET libwebpdemux)
symray_unit(test_film)
target_link_libraries(test_film PRIVATE PkgConfig::WEBPDEMUX)

# The daemon's own pieces without a socket: problems, routes and settings
# (test_server); the gate's request-head reader, trusted proxies and log
# escaping (test_gate).
foreach(t test_server test_gate)
  add_executable(${t} unit/${t}.c)
  target_link_libraries(${t} PRIVATE symray_server)
  target_include_directories(${t} PRIVATE ${PROJECT_SOURCE_DIR}/src/server)
  add_test(NAME ${t} COMMAND ${t})
  set_tests_properties(${t} PROPERTIES LABELS unit TIMEOUT 60)
endforeach()

# The internal LRU list (src/util), which the table and PNG caches share.
symray_unit(test_lru)
target_link_libraries(test_lru PRIVATE symray_util)

# The command-line tool as a user runs it: exit codes, outputs, stdin.
add_test(NAME cli COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli_test.sh $<TARGET_FILE:symray>)
set_tests_properties(cli PROPERTIES LABELS unit TIMEOUT 300)

# Mode table's command line: trace --mode, render --output, the ladder.
add_test(NAME cli_table COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/cli_table_test.sh $<TARGET_FILE:symray>)
set_tests_properties(cli_table PROPERTIES LABELS unit TIMEOUT 300)

# The reports in their quick form (about a minute and a half): the files
# they promise, no NaN. Not labelled unit: the sanitizer builds skip it.
add_test(NAME reports COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/reports_test.sh $<TARGET_FILE:symray>)
set_tests_properties(reports PROPERTIES LABELS reports TIMEOUT 600)

# Fuzz targets (tests/fuzz): every build replays the committed corpus and the
# past crashes through replay_main.c (LABELS fuzz-replay), so gcc and the
# ASan build check them too; SYMRAY_FUZZ (clang) also builds the libFuzzer
# executables fuzz_scene, fuzz_query, fuzz_png, fuzz_trace and fuzz_http that
# scripts/hardening.sh runs. fuzz_http is the HTTP layer's own parsing, so it
# links the server library. Unfixed findings wait in fuzz/crashes-open/,
# which is not replayed.
foreach(target scene query png trace http)
  if(target STREQUAL "http")
    set(lib symray_server)
    set(private ${PROJECT_SOURCE_DIR}/src/io ${PROJECT_SOURCE_DIR}/src/server)
  else()
    set(lib symray_io)
    set(private ${PROJECT_SOURCE_DIR}/src/io)
  endif()
  add_executable(replay_${target} fuzz/fuzz_${target}.c fuzz/replay_main.c)
  target_link_libraries(replay_${target} PRIVATE ${lib})
  target_include_directories(replay_${target} PRIVATE ${private})
  add_test(NAME fuzz_replay_${target}
           COMMAND replay_${target} ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/corpus/${target}
                   ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/crashes/${target})
  set_tests_properties(fuzz_replay_${target} PROPERTIES LABELS fuzz-replay TIMEOUT 120)
  if(SYMRAY_FUZZ)
    add_executable(fuzz_${target} fuzz/fuzz_${target}.c)
    target_link_libraries(fuzz_${target} PRIVATE ${lib})
    target_include_directories(fuzz_${target} PRIVATE ${private})
    target_link_options(fuzz_${target} PRIVATE -fsanitize=fuzzer)
  endif()
endforeach()

# The render service against a live daemon (node's built-in test runner, no
# npm packages). SYMRAY_SERVE_CMD is the command the tests start.
find_program(NODE_EXECUTABLE node)
if(NODE_EXECUTABLE)
  add_test(NAME api COMMAND ${NODE_EXECUTABLE} --test --test-reporter=spec ${CMAKE_CURRENT_SOURCE_DIR}/api/)
  set_tests_properties(api PROPERTIES LABELS api TIMEOUT 600
    ENVIRONMENT "SYMRAY=$<TARGET_FILE:symray>;SYMRAY_SERVE_CMD=$<TARGET_FILE:symray> serve")
else()
  message(WARNING "node not found: the api test (tests/api) is not registered")
endif()

# The web page (web/) in a real browser: tests/web drives Debian's chromium
# with playwright-core against a live daemon. It needs `apt-get install -y
# chromium` and `npm ci` in tests/web; without either it prints "SKIP: ..."
# and ctest counts it as skipped.
find_program(NODE_EXECUTABLE node)
set(SYMRAY_WEB_SERVE $<TARGET_FILE:symray>) # ui.test.mjs runs `symray serve`
# web: ui.test.mjs (loading, rendering, errors, presets, looking, tracing,
# uploads); web_author: author.test.mjs (the page as an outreach author uses
# it: the disk, embeds, words, keyboard, slow work, phones).
foreach(web_test web:ui web_author:author)
  string(REPLACE ":" ";" web_pair ${web_test})
  list(GET web_pair 0 web_name)
  list(GET web_pair 1 web_file)
  if(NODE_EXECUTABLE)
    add_test(NAME ${web_name} COMMAND ${NODE_EXECUTABLE} --test ${CMAKE_CURRENT_SOURCE_DIR}/web/${web_file}.test.mjs)
  else()
    add_test(NAME ${web_name} COMMAND ${CMAKE_COMMAND} -E echo "SKIP: node not found")
  endif()
  set_tests_properties(${web_name} PROPERTIES LABELS web TIMEOUT 300 SKIP_REGULAR_EXPRESSION "SKIP: "
    ENVIRONMENT "SYMRAY_SERVE=${SYMRAY_WEB_SERVE};SCREENSHOTS=${CMAKE_BINARY_DIR}/web-screenshots")
endforeach()

# The page's view maths (web/view.mjs) under node, no browser: yaw, pitch and
# roll against camera.forward/up, pixel directions, and the canonical query
# against a live daemon's Content-Location.
if(NODE_EXECUTABLE)
  add_test(NAME web_view COMMAND ${NODE_EXECUTABLE} --test ${CMAKE_CURRENT_SOURCE_DIR}/web/view.test.mjs)
  set_tests_properties(web_view PROPERTIES LABELS web TIMEOUT 120
    ENVIRONMENT "SYMRAY_SERVE_CMD=$<TARGET_FILE:symray> serve")
endif()

# deploy/nginx.conf with Debian's nginx in front of two `symray serve`
# replicas: tiles (crop) through the shared cache, HIT on repeat, failover.
# Installs nginx with apt-get if missing; if it cannot, prints "SKIP: ..."
# and ctest counts it as skipped.
add_test(NAME nginx COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/nginx/nginx_test.sh $<TARGET_FILE:symray>)
set_tests_properties(nginx PROPERTIES LABELS nginx TIMEOUT 120 SKIP_REGULAR_EXPRESSION "SKIP: ")
