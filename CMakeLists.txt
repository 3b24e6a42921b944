cmake_minimum_required(VERSION 3.25)
project(shearcell VERSION 0.2.0 LANGUAGES CXX C)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)

option(SHEARCELL_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(SHEARCELL_NATIVE "Tune for the build machine (-march=native)" OFF)
option(SHEARCELL_BUILD_BENCH "Build the Google Benchmark micro-benchmarks" ON)
option(SHEARCELL_FUZZ "Build the libFuzzer targets in fuzz/ (clang only; everything gets ASan + UBSan)" OFF)

# Bit-for-bit reproducibility: no fast-math, no FMA contraction that could differ between builds.
add_compile_options(-Wall -Wextra -ffp-contract=off)
if(SHEARCELL_NATIVE)
  add_compile_options(-march=native)
endif()
if(SHEARCELL_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()
if(SHEARCELL_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "SHEARCELL_FUZZ needs clang: configure with CC=clang CXX=clang++ (scripts/fuzz.sh does)")
  endif()
  # Coverage instrumentation for libFuzzer everywhere; only the fuzz targets link its main.
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer
                      -fno-sanitize-recover=undefined -g)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(Boost 1.74 REQUIRED COMPONENTS program_options)
find_package(HDF5 REQUIRED COMPONENTS C HL)
find_package(GSL REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(FFTW3 REQUIRED IMPORTED_TARGET fftw3)
find_package(GTest REQUIRED)

# The layers (docs/architecture.md), each a library that links only those below it; the
# includes follow the same order (tests: scripts/check-layers.sh).
#   physics   core/, physics/               the rules: contact law, flight, walls, profiles (Eigen; JSON: nlohmann)
#   io        checkpoints/                  run file and checkpoints (HDF5)
#   cli       cli/                          the command line both programs share (Boost)
#   engine    engine/{scene,init,scheduler,simulation,observers}   configuration and event loop (Boost)
#   app       engine/app/                   what the commands do: run, resume, verify, repair, info
#   analysis  analysis/                     the offline analyses: physics and io, not the engine
file(GLOB PHYSICS_SOURCES CONFIGURE_DEPENDS core/*.cpp physics/*.cpp)
add_library(shearcell_physics STATIC ${PHYSICS_SOURCES})
target_include_directories(shearcell_physics PUBLIC ${CMAKE_SOURCE_DIR})
target_compile_definitions(shearcell_physics PUBLIC SHEARCELL_VERSION="${PROJECT_VERSION}")
target_link_libraries(shearcell_physics PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json)

file(GLOB IO_SOURCES CONFIGURE_DEPENDS checkpoints/*.cpp)
add_library(shearcell_io STATIC ${IO_SOURCES})
target_include_directories(shearcell_io PUBLIC ${HDF5_INCLUDE_DIRS})
target_link_libraries(shearcell_io PUBLIC shearcell_physics ${HDF5_C_LIBRARIES} ${HDF5_C_HL_LIBRARIES})

# The command-line layer both programs share (Boost.Program_options).
add_library(shearcell_cli STATIC cli/cli.cpp)
target_link_libraries(shearcell_cli PUBLIC shearcell_physics Boost::program_options)

file(GLOB ENGINE_SOURCES CONFIGURE_DEPENDS engine/scene/*.cpp engine/init/*.cpp engine/scheduler/*.cpp
     engine/simulation/*.cpp engine/observers/*.cpp)
add_library(shearcell_engine STATIC ${ENGINE_SOURCES})
target_link_libraries(shearcell_engine PUBLIC shearcell_physics shearcell_io Boost::program_options)

file(GLOB APP_SOURCES CONFIGURE_DEPENDS engine/app/*.cpp)
add_library(shearcell_app STATIC ${APP_SOURCES})
target_link_libraries(shearcell_app PUBLIC shearcell_engine shearcell_io shearcell_cli)

add_executable(shearcell engine/main/shearcell_main.cpp)
target_link_libraries(shearcell PRIVATE shearcell_app)

file(GLOB_RECURSE ANALYSIS_SOURCES CONFIGURE_DEPENDS analysis/*.cpp)
list(FILTER ANALYSIS_SOURCES EXCLUDE REGEX ".*/analysis/main/.*")
add_library(shearcell_analysis STATIC ${ANALYSIS_SOURCES})
target_link_libraries(shearcell_analysis PUBLIC shearcell_physics shearcell_io shearcell_cli GSL::gsl PkgConfig::FFTW3)
add_executable(shearcell-analyze analysis/main/shearcell_analyze_main.cpp)
target_link_libraries(shearcell-analyze PRIVATE shearcell_analysis)

enable_testing()
include(GoogleTest)
function(shearcell_test source)
  get_filename_component(name ${source} NAME_WE)
  add_executable(${name} ${source})
  target_link_libraries(${name} PRIVATE shearcell_app shearcell_analysis GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE SHEARCELL_BIN_DIR="${CMAKE_RUNTIME_OUTPUT_DIRECTORY}"
                                             SHEARCELL_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
  # Tests whose file name ends in _slow are long physics runs: label "slow", not in the default set.
  if(name MATCHES "_slow$")
    gtest_discover_tests(${name} PROPERTIES LABELS slow ENVIRONMENT SHEARCELL_NO_FSYNC=1 DISCOVERY_TIMEOUT 60)
  else()
    gtest_discover_tests(${name} PROPERTIES LABELS default ENVIRONMENT SHEARCELL_NO_FSYNC=1 DISCOVERY_TIMEOUT 60)
  endif()
endfunction()
# tests/test_particle_export.cpp reads the XDMF export with the Xdmf3 library (the one ParaView's
# Xdmf3 readers use; Debian's libxdmf-dev, 2 MB) through this checker; without it that test skips.
find_path(XDMF3_INCLUDE_DIR XdmfReader.hpp)
find_path(XDMF3_LIBXML2_DIR libxml/xmlexports.h PATH_SUFFIXES libxml2)
find_library(XDMF3_LIBRARY Xdmf PATHS /usr/lib/x86_64-linux-gnu/xdmf/serial NO_DEFAULT_PATH)
find_library(XDMF3_CORE_LIBRARY XdmfCore PATHS /usr/lib/x86_64-linux-gnu/xdmf/serial NO_DEFAULT_PATH)
if(XDMF3_INCLUDE_DIR AND XDMF3_LIBXML2_DIR AND XDMF3_LIBRARY AND XDMF3_CORE_LIBRARY)
  add_executable(xdmf3_check tests/support/xdmf3_check.cpp)
  target_include_directories(xdmf3_check SYSTEM PRIVATE ${XDMF3_INCLUDE_DIR} ${XDMF3_LIBXML2_DIR} ${HDF5_INCLUDE_DIRS})
  target_link_libraries(xdmf3_check PRIVATE ${XDMF3_LIBRARY} ${XDMF3_CORE_LIBRARY})
  get_filename_component(XDMF3_LIBRARY_DIR ${XDMF3_LIBRARY} DIRECTORY)
  set_target_properties(xdmf3_check PROPERTIES BUILD_RPATH ${XDMF3_LIBRARY_DIR})
endif()
file(GLOB_RECURSE TEST_SOURCES CONFIGURE_DEPENDS tests/test_*.cpp)
foreach(src ${TEST_SOURCES})
  shearcell_test(${src})
endforeach()

# --- benchmarks
if(SHEARCELL_BUILD_BENCH)
  find_package(benchmark QUIET)
  if(benchmark_FOUND)
    file(GLOB BENCH_SOURCES CONFIGURE_DEPENDS bench/bench_*.cpp)
    foreach(src ${BENCH_SOURCES})
      get_filename_component(name ${src} NAME_WE)
      add_executable(${name} ${src})
      target_link_libraries(${name} PRIVATE shearcell_app shearcell_analysis benchmark::benchmark)
    endforeach()
  endif()
endif()

# --- the event loop's rate on a saved state (docs/performance.md, "How to measure")
add_executable(loop_rate bench/loop_rate.cpp)
target_link_libraries(loop_rate PRIVATE shearcell_app)

# --- long-run soak driver (reliability; not a test: scripts/soak.sh runs it)
add_executable(soak bench/soak.cpp)
target_link_libraries(soak PRIVATE shearcell_app)

# --- fuzz targets (SHEARCELL_FUZZ; scripts/fuzz.sh builds and runs them)
if(SHEARCELL_FUZZ)
  foreach(name fuzz_config fuzz_run_file fuzz_run_append fuzz_checkpoint)
    add_executable(${name} fuzz/${name}.cpp)
    target_link_libraries(${name} PRIVATE shearcell_app)
    target_link_options(${name} PRIVATE -fsanitize=fuzzer)
    target_compile_definitions(${name} PRIVATE SHEARCELL_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
  endforeach()
endif()
