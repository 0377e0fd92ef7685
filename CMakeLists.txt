cmake_minimum_required(VERSION 3.16)
project(symray VERSION 0.1.0 LANGUAGES C)

set(CMAKE_C_STANDARD 11)
set(CMAKE_C_STANDARD_REQUIRED ON)
set(CMAKE_C_EXTENSIONS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()
# Never -ffast-math: it removes the NaN checks that end a bad ray. -O3, not
# -O2: the per-pixel pass is held up by its instruction count, and -O3
# unrolls its many three-component loops (15 % fewer instructions, 12 %
# less time on the 1080p pass, the same bytes: build/bench_pass).
set(CMAKE_C_FLAGS_RELEASE "-O3")
option(SYMRAY_NATIVE "Tune for this CPU (-march=native)" OFF)
add_compile_options(-Wall -Wextra -Wshadow -Wno-unused-parameter)
# Nothing reads errno after a math call, and with it set the compiler must
# keep a branch to libm beside every sqrt (no sqrtpd over a batch). Every
# result stays the IEEE one, NaNs included.
add_compile_options(-fno-math-errno)
if(SYMRAY_NATIVE)
  add_compile_options(-march=native)
endif()
# Hardening builds (issue 7; scripts/hardening.sh, docs/reliability.md).
# SYMRAY_SANITIZE: ASan + UBSan on every target (gcc or clang); UB aborts.
# float-cast-overflow is UB (C11 6.3.1.4) that gcc's "undefined" leaves out.
# SYMRAY_FUZZ: clang only; the libFuzzer targets in tests/fuzz, with every
# library instrumented for coverage and ASan + UBSan.
option(SYMRAY_SANITIZE "Build every target with -fsanitize=address,undefined" OFF)
option(SYMRAY_FUZZ "Build the libFuzzer targets (clang only)" OFF)
if(SYMRAY_SANITIZE OR SYMRAY_FUZZ)
  add_compile_options(-fsanitize=address,undefined,float-cast-overflow -fno-omit-frame-pointer
                      -fno-sanitize-recover=undefined,float-cast-overflow -g)
  add_link_options(-fsanitize=address,undefined,float-cast-overflow)
endif()
if(SYMRAY_FUZZ)
  if(NOT CMAKE_C_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "SYMRAY_FUZZ needs clang (libFuzzer): cmake -DCMAKE_C_COMPILER=clang -DSYMRAY_FUZZ=ON")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()

find_package(OpenMP REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(JANSSON REQUIRED IMPORTED_TARGET jansson)
pkg_check_modules(PNG REQUIRED IMPORTED_TARGET libpng)
pkg_check_modules(WEBPMUX REQUIRED IMPORTED_TARGET libwebpmux libwebp)
find_package(ZLIB REQUIRED) # png_io.c bounds a PNG's image data before libpng inflates it
pkg_check_modules(MHD REQUIRED IMPORTED_TARGET libmicrohttpd)
find_package(Threads REQUIRED)

# Internal utilities of the core and the server (an intrusive LRU list):
# linked PRIVATE, so their headers are no part of any public one.
add_library(symray_util STATIC src/util/lru.c)
target_include_directories(symray_util PUBLIC src/util)

# libsymray: the physics core. Links no jansson, libpng or microhttpd.
add_library(symray_core STATIC
  src/core/error.c
  src/core/methods.c
  src/core/hamilton.c
  src/core/split.c
  src/core/rk4.c
  src/core/gl4.c
  src/core/dopri5.c
  src/core/exact.c
  src/core/tracer.c
  src/core/scene.c
  src/core/camera.c
  src/core/observer.c
  src/core/stars.c
  src/core/sky.c
  src/core/table_build.c
  src/core/table_disk.c
  src/core/table_lookup.c
  src/core/table_cache.c
  src/core/render.c
  src/core/estimate.c
  src/core/colour.c
  src/core/disk.c
  src/core/film.c)
# Each library's public header is the only one its include directory holds;
# its other headers are private, so a layer that reaches past another's
# contract fails to compile.
target_include_directories(symray_core PUBLIC src/core/include PRIVATE src/core)
target_link_libraries(symray_core PUBLIC OpenMP::OpenMP_C Threads::Threads m)
target_link_libraries(symray_core PRIVATE symray_util)

# The format layer: scene JSON, PNG, the star catalogue.
add_library(symray_io STATIC
  src/io/params.c
  src/io/scene_json.c
  src/io/png_io.c
  src/io/bsc.c
  src/io/trace_json.c
  src/io/integrators_json.c
  src/io/webp_io.c
  src/io/request.c)
target_include_directories(symray_io PUBLIC src/io/include PRIVATE src/io)
target_link_libraries(symray_io PUBLIC symray_core PkgConfig::JANSSON PkgConfig::PNG PkgConfig::WEBPMUX ZLIB::ZLIB)

# The render service: the only code that includes microhttpd.h.
add_library(symray_server STATIC
  src/server/config.c
  src/server/auth.c
  src/server/problem.c
  src/server/util.c
  src/server/cpus.c
  src/server/metrics.c
  src/server/cache.c
  src/server/skies.c
  src/server/admit.c
  src/server/memory.c
  src/server/render.c
  src/server/trace.c
  src/server/jobs.c
  src/server/static_files.c
  src/server/openapi.c
  src/server/http.c
  src/server/head.c
  src/server/gate.c
  src/server/routes.c
  src/server/handlers.c
  src/server/daemon.c)
target_include_directories(symray_server PUBLIC src/server/include PRIVATE src/server)
target_compile_definitions(symray_server PRIVATE SYMRAY_WEB_DIR="${PROJECT_SOURCE_DIR}/web")
target_link_libraries(symray_server PUBLIC symray_io PkgConfig::MHD Threads::Threads)
target_link_libraries(symray_server PRIVATE symray_util)

# The option table (src/cli/options.h): the CLI's commands and the reports
# (symray_bench) parse their options with it.
add_library(symray_cli_options STATIC src/cli/options.c)
target_include_directories(symray_cli_options PUBLIC src/cli)
target_link_libraries(symray_cli_options PUBLIC symray_core)

add_executable(symray src/cli/main.c src/cli/scene_input.c)
target_link_libraries(symray PRIVATE symray_io symray_server symray_bench symray_cli_options)
install(TARGETS symray RUNTIME DESTINATION bin)
install(DIRECTORY web/ DESTINATION share/symray/web)

add_executable(bench_methods bench/bench_methods.c)
target_link_libraries(bench_methods PRIVATE symray_bench)

# Whole frames: mode table against mode direct (issue 3); not a test.
add_executable(bench_render bench/bench_render.c)
target_link_libraries(bench_render PRIVATE symray_io)

# A thin-disk frame in mode table against the same camera's sky (issue 13); not a test.
add_executable(bench_disk bench/bench_disk.c)
target_link_libraries(bench_disk PRIVATE symray_io symray_bench)
add_executable(bench_pass bench/bench_pass.c)
target_link_libraries(bench_pass PRIVATE symray_bench)
add_executable(bench_growth bench/bench_growth.c)
target_link_libraries(bench_growth PRIVATE symray_bench)
add_executable(bench_png bench/bench_png.c)
target_link_libraries(bench_png PRIVATE symray_io symray_bench)
add_executable(bench_motion bench/bench_motion.c)
target_link_libraries(bench_motion PRIVATE symray_io symray_bench)
# The disk camera's per-pixel answers and frame cost, for bench/gyoto_disk.sh (issue 13); not a test.
add_executable(bench_film bench/bench_film.c)
target_link_libraries(bench_film PRIVATE symray_io symray_bench)
add_executable(disk_maps bench/disk_maps.c)
target_link_libraries(disk_maps PRIVATE symray_io symray_bench)
# The ray camera's exact sky points, and its direct-mode cost and sky error, for bench/gyoto_ray.sh
# (issue 16); not a test.
add_executable(ray_maps bench/ray_maps.c)
target_link_libraries(ray_maps PRIVATE symray_io symray_bench)

# The reports (issue 5): one function per report in symray_bench, run as
# `symray bench precision|paper`, and by bench_precision and bench_paper, the
# same reports as executables of their own (the reports' READMEs name them).
add_library(symray_bench STATIC bench/common.c bench/precision.c bench/paper.c bench/paper_figs.c)
target_include_directories(symray_bench PUBLIC bench)
# the reports print the flags they were built with (bench_build)
string(TOUPPER "${CMAKE_BUILD_TYPE}" SYMRAY_BUILD_TYPE_UPPER)
separate_arguments(SYMRAY_BUILD_FLAGS UNIX_COMMAND "${CMAKE_C_FLAGS} ${CMAKE_C_FLAGS_${SYMRAY_BUILD_TYPE_UPPER}}")
if(SYMRAY_NATIVE)
  list(APPEND SYMRAY_BUILD_FLAGS -march=native)
endif()
list(JOIN SYMRAY_BUILD_FLAGS " " SYMRAY_BUILD_FLAGS)
set(SYMRAY_BUILD_FLAGS "${CMAKE_BUILD_TYPE}: ${SYMRAY_BUILD_FLAGS}")
target_compile_definitions(symray_bench PRIVATE "SYMRAY_BUILD_FLAGS=\"${SYMRAY_BUILD_FLAGS}\"")
# The one exception to the layers: the paper's Fig. 2/3 drive the registry's
# steppers past escape and capture (bench/paper.c), which needs integrator.h.
target_include_directories(symray_bench PRIVATE src/core)
# symray_io: the PNG writer for the paper's image figures.
target_link_libraries(symray_bench PUBLIC symray_core symray_io symray_cli_options)
add_executable(bench_precision bench/bench_precision.c)
target_link_libraries(bench_precision PRIVATE symray_bench)
add_executable(bench_paper bench/bench_paper.c)
target_link_libraries(bench_paper PRIVATE symray_bench)

enable_testing()
add_subdirectory(tests)
