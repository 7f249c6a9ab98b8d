cmake_minimum_required(VERSION 3.22)
project(amfce VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(AMFCE_BUILD_TESTS "Build the test suite" ON)
option(AMFCE_BUILD_BENCH "Build the benchmarks" ON)
option(AMFCE_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(AMFCE_FUZZ "Build the libFuzzer target (clang)" OFF)
option(AMFCE_WITH_MUJOCO "Build the MuJoCo engine, export-mjcf and render" ON)
option(AMFCE_BUILD_PYTHON "Build the Python module (pybind11; docs/python.md)" ON)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(yaml-cpp REQUIRED)
find_package(CLI11 CONFIG REQUIRED)

add_compile_options(-Wall -Wextra -Wpedantic)
if(AMFCE_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()
if(AMFCE_FUZZ)
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()

# Layers, each a library depending only on the ones before it:
# core -> model -> sensing -> control -> sim -> io -> viz -> apps (sensing and control both
# need only model; sim links both).
# Each is installed and exported as amfce::<layer> (see "Install" below).
include(GNUInstallDirs)
set(amfce_exported)
function(amfce_layer name)
  # A layer's units may sit in subfolders (sim/segments/, sim/fault_kinds/: one file per type).
  file(GLOB_RECURSE srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/amfce/${name}/*.cpp)
  add_library(amfce_${name} STATIC ${srcs})
  target_include_directories(amfce_${name} PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/src>
                                                  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
  target_link_libraries(amfce_${name} PUBLIC ${ARGN})
  target_compile_features(amfce_${name} PUBLIC cxx_std_20)
  set_target_properties(amfce_${name} PROPERTIES LINKER_LANGUAGE CXX EXPORT_NAME ${name} POSITION_INDEPENDENT_CODE ON)
  add_library(amfce::${name} ALIAS amfce_${name})
  set(amfce_exported ${amfce_exported} amfce_${name} PARENT_SCOPE)
endfunction()

# The MuJoCo engine sits beside the native plant (it needs only core and model); the io layer,
# which builds engines by name, is the first to depend on it.
amfce_layer(core Eigen3::Eigen)
amfce_layer(model amfce_core)
set(amfce_engines)
if(AMFCE_WITH_MUJOCO)
  # Debian's mujocoConfig.cmake names an include directory of libqhull-dev that MuJoCo's public
  # headers never use; the library and its headers are found directly instead.
  find_path(MUJOCO_INCLUDE_DIR mujoco/mujoco.h REQUIRED)
  find_library(MUJOCO_LIBRARY mujoco REQUIRED)
  # Installed, the package links MuJoCo by name from the system's library path and finds its
  # headers again (cmake/amfceConfig.cmake.in), so no path of this machine is baked into it.
  amfce_layer(mujoco amfce_model $<BUILD_INTERFACE:${MUJOCO_LIBRARY}> $<INSTALL_INTERFACE:mujoco>)
  target_include_directories(amfce_mujoco PUBLIC $<BUILD_INTERFACE:${MUJOCO_INCLUDE_DIR}>)
  target_compile_definitions(amfce_mujoco PUBLIC AMFCE_WITH_MUJOCO=1)
  set(amfce_engines amfce_mujoco)
endif()
amfce_layer(sensing amfce_model)
amfce_layer(control amfce_model)
amfce_layer(sim amfce_control amfce_sensing)
amfce_layer(io amfce_sim ${amfce_engines} yaml-cpp)
# `amfce --version`, metrics.json's "amfce" object and the header of a run's config.yaml: the
# project version and the commit the build was configured from (`git describe`; "unknown"
# outside a git checkout). Only io/provenance.cpp is compiled with them.
execute_process(COMMAND git describe --always --dirty --abbrev=12 WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}
                OUTPUT_VARIABLE AMFCE_GIT_COMMIT OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET RESULT_VARIABLE git_rc)
if(NOT git_rc EQUAL 0 OR AMFCE_GIT_COMMIT STREQUAL "")
  set(AMFCE_GIT_COMMIT "unknown")
endif()
set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/src/amfce/io/provenance.cpp PROPERTIES COMPILE_DEFINITIONS
  "AMFCE_VERSION=\"${PROJECT_VERSION}\";AMFCE_COMMIT=\"${AMFCE_GIT_COMMIT}\";AMFCE_BUILD_TYPE=\"${CMAKE_BUILD_TYPE}\"")
# Offscreen rendering (amfce render): MuJoCo's renderer in an EGL context. libEGL is opened at
# run time, so only its headers are needed here and the binary starts without it.
set(amfce_viz)
if(AMFCE_WITH_MUJOCO)
  find_package(PNG REQUIRED)
  find_path(EGL_INCLUDE_DIR EGL/egl.h REQUIRED)
  amfce_layer(viz amfce_io PNG::PNG ${CMAKE_DL_LIBS})
  target_include_directories(amfce_viz PRIVATE ${EGL_INCLUDE_DIR})
  # The replay page (amfce view): its template, script and style with three.js and dygraphs
  # (Debian's libjs-three and libjs-dygraphs) bundled into one file at build time, linked into
  # the library (viz/replay_bundle.cpp). docs/replay.md.
  find_file(AMFCE_THREE_JS three.min.js PATHS /usr/share/javascript/three NO_DEFAULT_PATH REQUIRED)
  find_file(AMFCE_ORBIT_JS OrbitControls.js PATHS /usr/share/javascript/three/examples/js/controls NO_DEFAULT_PATH REQUIRED)
  find_file(AMFCE_DYGRAPH_JS dygraph.min.js PATHS /usr/share/javascript/dygraphs NO_DEFAULT_PATH REQUIRED)
  find_file(AMFCE_DYGRAPH_CSS dygraph.min.css PATHS /usr/share/javascript/dygraphs NO_DEFAULT_PATH REQUIRED)
  set(replay_src ${CMAKE_CURRENT_SOURCE_DIR}/src/amfce/viz/replay)
  set(replay_bundle ${CMAKE_CURRENT_BINARY_DIR}/generated/replay.html)
  add_custom_command(OUTPUT ${replay_bundle}
    COMMAND ${CMAKE_COMMAND} -DTEMPLATE=${replay_src}/replay.html -DAPP_JS=${replay_src}/replay.js
            -DAPP_CSS=${replay_src}/replay.css -DTHREE_JS=${AMFCE_THREE_JS} -DORBIT_JS=${AMFCE_ORBIT_JS}
            -DDYGRAPH_JS=${AMFCE_DYGRAPH_JS} -DDYGRAPH_CSS=${AMFCE_DYGRAPH_CSS} -DOUT=${replay_bundle}
            -P ${CMAKE_CURRENT_SOURCE_DIR}/cmake/bundle_replay.cmake
    DEPENDS ${replay_src}/replay.html ${replay_src}/replay.js ${replay_src}/replay.css ${AMFCE_THREE_JS}
            ${AMFCE_ORBIT_JS} ${AMFCE_DYGRAPH_JS} ${AMFCE_DYGRAPH_CSS} ${CMAKE_CURRENT_SOURCE_DIR}/cmake/bundle_replay.cmake
    COMMENT "Bundling the replay page")
  add_custom_target(amfce_replay_bundle DEPENDS ${replay_bundle})
  add_dependencies(amfce_viz amfce_replay_bundle)
  set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/src/amfce/viz/replay_bundle.cpp PROPERTIES
    COMPILE_DEFINITIONS "AMFCE_REPLAY_BUNDLE=\"${replay_bundle}\"" OBJECT_DEPENDS ${replay_bundle})
  set(amfce_viz amfce_viz)
endif()

# The command line is a library (amfce::cli, amfce/cli.hpp) so that a program of the user's,
# with its own controllers registered, is the same command line; the amfce program is its main.
file(GLOB app_srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/apps/*.cpp)
list(REMOVE_ITEM app_srcs ${CMAKE_CURRENT_SOURCE_DIR}/apps/main.cpp)
add_library(amfce_cli STATIC ${app_srcs})
target_include_directories(amfce_cli PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/apps/include>
                                            $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(amfce_cli PUBLIC amfce_io ${amfce_viz} PRIVATE CLI11::CLI11)
set_target_properties(amfce_cli PROPERTIES EXPORT_NAME cli POSITION_INDEPENDENT_CODE ON)
add_library(amfce::cli ALIAS amfce_cli)
add_executable(amfce ${CMAKE_CURRENT_SOURCE_DIR}/apps/main.cpp)
target_link_libraries(amfce PRIVATE amfce_cli)

# The Python module: build/python/amfce (PYTHONPATH=build/python), installed under the prefix's
# lib/pythonX.Y/site-packages. Debian's interpreter, which has numpy, unless told otherwise.
if(AMFCE_BUILD_PYTHON)
  set(Python_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "The Python interpreter the module is built for")
  set(PYBIND11_FINDPYTHON ON)
  find_package(pybind11 CONFIG REQUIRED)
  # NO_EXTRAS: no link-time optimisation (the libraries are not built for it) and no stripping.
  pybind11_add_module(amfce_python MODULE NO_EXTRAS ${CMAKE_CURRENT_SOURCE_DIR}/python/core.cpp)
  target_link_libraries(amfce_python PRIVATE amfce_io)
  set(amfce_py_dir ${CMAKE_CURRENT_BINARY_DIR}/python/amfce)
  set_target_properties(amfce_python PROPERTIES OUTPUT_NAME _core LIBRARY_OUTPUT_DIRECTORY ${amfce_py_dir})
  file(GLOB amfce_py_srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/python/amfce/*.py)
  set(amfce_py_copies)
  foreach(f ${amfce_py_srcs})
    get_filename_component(n ${f} NAME)
    add_custom_command(OUTPUT ${amfce_py_dir}/${n} COMMAND ${CMAKE_COMMAND} -E copy ${f} ${amfce_py_dir}/${n} DEPENDS ${f})
    list(APPEND amfce_py_copies ${amfce_py_dir}/${n})
  endforeach()
  add_custom_target(amfce_python_files ALL DEPENDS ${amfce_py_copies})
  add_dependencies(amfce_python amfce_python_files)
  set(AMFCE_PYTHON_INSTALL_DIR ${CMAKE_INSTALL_LIBDIR}/python${Python_VERSION_MAJOR}.${Python_VERSION_MINOR}/site-packages
      CACHE STRING "Where cmake --install puts the amfce package, relative to the prefix")
  install(TARGETS amfce_python LIBRARY DESTINATION ${AMFCE_PYTHON_INSTALL_DIR}/amfce)
  install(FILES ${amfce_py_srcs} DESTINATION ${AMFCE_PYTHON_INSTALL_DIR}/amfce)
endif()

# Everything a downstream project links: amfce::amfce (the library layers with the renderer),
# amfce::cli (the command line as a function).
add_library(amfce_all INTERFACE)
target_link_libraries(amfce_all INTERFACE amfce_io ${amfce_viz})
set_target_properties(amfce_all PROPERTIES EXPORT_NAME amfce)
add_library(amfce::amfce ALIAS amfce_all)

# Install: `cmake --install build --prefix P` puts the program in P/bin, the headers in
# P/include/amfce, the static libraries in P/lib and the CMake package in P/lib/cmake/amfce,
# so that a project does find_package(amfce REQUIRED) and links amfce::amfce (docs/api.md).
include(CMakePackageConfigHelpers)
install(TARGETS amfce RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(TARGETS ${amfce_exported} amfce_cli amfce_all EXPORT amfceTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/src/amfce ${CMAKE_CURRENT_SOURCE_DIR}/apps/include/amfce
        DESTINATION ${CMAKE_INSTALL_INCLUDEDIR} FILES_MATCHING PATTERN "*.hpp")
set(amfce_cmake_dir ${CMAKE_INSTALL_LIBDIR}/cmake/amfce)
install(EXPORT amfceTargets NAMESPACE amfce:: DESTINATION ${amfce_cmake_dir})
configure_package_config_file(${CMAKE_CURRENT_SOURCE_DIR}/cmake/amfceConfig.cmake.in
                              ${CMAKE_CURRENT_BINARY_DIR}/amfceConfig.cmake INSTALL_DESTINATION ${amfce_cmake_dir})
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/amfceConfigVersion.cmake COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/amfceConfig.cmake ${CMAKE_CURRENT_BINARY_DIR}/amfceConfigVersion.cmake
        DESTINATION ${amfce_cmake_dir})

if(AMFCE_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  file(GLOB test_srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/tests/*.cpp)
  add_executable(amfce_tests ${test_srcs})
  target_link_libraries(amfce_tests PRIVATE amfce_io ${amfce_viz} GTest::gtest GTest::gtest_main)
  target_compile_definitions(amfce_tests PRIVATE
    AMFCE_BINARY="$<TARGET_FILE:amfce>"
    AMFCE_SOURCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}")
  add_dependencies(amfce_tests amfce)
  # The installed package as a user meets it: install into a fresh prefix, build the example
  # controller of examples/custom_controller against it with find_package(amfce), run it.
  set(example_flags "")
  set(example_python "")  # the installed Python package is imported too (not under the sanitizers: Python.pytest is)
  if(AMFCE_BUILD_PYTHON AND NOT AMFCE_SANITIZE)
    set(example_python ${Python_EXECUTABLE})
  endif()
  if(AMFCE_SANITIZE)
    set(example_flags "-fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer")
  endif()
  add_test(NAME Install.CustomControllerExampleBuildsAndCuts
           COMMAND ${CMAKE_COMMAND} -DBUILD_DIR=${CMAKE_CURRENT_BINARY_DIR} -DSOURCE_DIR=${CMAKE_CURRENT_SOURCE_DIR}
                   -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/install-test -DCXX=${CMAKE_CXX_COMPILER}
                   -DCXX_FLAGS=${example_flags} -DBUILD_TYPE=${CMAKE_BUILD_TYPE}
                   -DPYTHON=${example_python} -DPYTHON_DIR=${AMFCE_PYTHON_INSTALL_DIR}
                   -P ${CMAKE_CURRENT_SOURCE_DIR}/cmake/test_install_example.cmake)
  if(AMFCE_BUILD_PYTHON)
    # The Python suite with the real interpreter, against the module of this build.
    add_test(NAME Python.pytest
             COMMAND ${Python_EXECUTABLE} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/python/tests)
    set(py_env "PYTHONPATH=${CMAKE_CURRENT_BINARY_DIR}/python;AMFCE_BINARY=$<TARGET_FILE:amfce>;PYTHONDONTWRITEBYTECODE=1")
    if(AMFCE_SANITIZE)
      # The interpreter is not instrumented: the sanitizer runtime is preloaded for the module,
      # with libstdc++ (or ASan's __cxa_throw interceptor finds no real one and aborts at the first
      # exception); leak checking is off (it would report the interpreter's own allocations), and
      # the quarantine of freed memory is 1 MB (the default 256 MB reads as growth in the test that
      # 10,000 environment steps keep the memory bounded).
      execute_process(COMMAND ${CMAKE_CXX_COMPILER} -print-file-name=libasan.so OUTPUT_VARIABLE asan_lib
                      OUTPUT_STRIP_TRAILING_WHITESPACE)
      execute_process(COMMAND ${CMAKE_CXX_COMPILER} -print-file-name=libstdc++.so OUTPUT_VARIABLE stdcxx_lib
                      OUTPUT_STRIP_TRAILING_WHITESPACE)
      list(APPEND py_env "LD_PRELOAD=${asan_lib} ${stdcxx_lib}"
                         "ASAN_OPTIONS=detect_leaks=0:abort_on_error=1:quarantine_size_mb=1")
    endif()
    set_tests_properties(Python.pytest PROPERTIES ENVIRONMENT "${py_env}")
  endif()
  if(AMFCE_WITH_MUJOCO)
    # The replay page in a real headless browser (Debian's chromium; skipped, and shown so, without it).
    add_test(NAME Replay.BrowserLoadsPageAndSliderMovesVehicle
             COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/tests/replay_browser_test.py $<TARGET_FILE:amfce>)
    set_tests_properties(Replay.BrowserLoadsPageAndSliderMovesVehicle PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 600)
  endif()
  # A campaign through a real one-node Slurm (scripts/slurm_local.sh); skipped where Slurm cannot
  # start (not root). Serial: it owns the machine's two cores and Slurm's ports while it runs. About
  # 20 s in a Release build, 3 minutes under the sanitizers on 2 busy cores: the timeout leaves room.
  add_test(NAME Slurm.JobArrayCampaignKilledResumedMerged
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tests/slurm_campaign_test.sh $<TARGET_FILE:amfce>
                   ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/slurm-campaign-test)
  set_tests_properties(Slurm.JobArrayCampaignKilledResumedMerged PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 900 RUN_SERIAL TRUE)
  include(GoogleTest)
  if(AMFCE_SANITIZE)
    # The one-hour hover soak takes minutes under the sanitizers: ctest runs 600 s of it there
    # (docs/reliability.md). The Release suite flies the full hour.
    gtest_discover_tests(amfce_tests DISCOVERY_TIMEOUT 60 PROPERTIES ENVIRONMENT "AMFCE_SOAK_SECONDS=600")
  else()
    gtest_discover_tests(amfce_tests DISCOVERY_TIMEOUT 60)
  endif()
endif()

if(AMFCE_BUILD_BENCH)
  find_package(benchmark REQUIRED)
  file(GLOB bench_srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench/*.cpp)
  if(bench_srcs)
    add_executable(amfce_bench ${bench_srcs})
    target_link_libraries(amfce_bench PRIVATE amfce_io benchmark::benchmark benchmark::benchmark_main)
  endif()
endif()

if(AMFCE_FUZZ)
  add_executable(amfce_fuzz ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/fuzz_loaders.cpp)
  target_link_libraries(amfce_fuzz PRIVATE amfce_io)
  target_link_options(amfce_fuzz PRIVATE -fsanitize=fuzzer)
endif()
