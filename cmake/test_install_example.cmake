# ctest: installs this build into a fresh prefix, builds examples/custom_controller against it
# with find_package(amfce) as a project of its own, and runs what it built. Invoked as
#   cmake -DBUILD_DIR=... -DSOURCE_DIR=... -DWORK_DIR=... -DCXX=... -DCXX_FLAGS=... -DBUILD_TYPE=...
#         [-DPYTHON=interpreter -DPYTHON_DIR=the package's directory under the prefix] -P this file
# Fails (FATAL_ERROR, with the step's output) at the first step that does not do what it should.
cmake_minimum_required(VERSION 3.22)
set(prefix ${WORK_DIR}/prefix)
set(example_build ${WORK_DIR}/build)
file(REMOVE_RECURSE ${WORK_DIR})
file(MAKE_DIRECTORY ${WORK_DIR})

function(step name expect_rc)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc STREQUAL "${expect_rc}")
    message(FATAL_ERROR "${name}: exit ${rc}, expected ${expect_rc}\n--- stdout\n${out}\n--- stderr\n${err}")
  endif()
  set(step_out "${out}" PARENT_SCOPE)
  set(step_err "${err}" PARENT_SCOPE)
endfunction()

function(expect_in name text what)
  string(FIND "${text}" "${what}" at)
  if(at EQUAL -1)
    message(FATAL_ERROR "${name}: '${what}' not in:\n${text}")
  endif()
endfunction()

step("install" 0 ${CMAKE_COMMAND} --install ${BUILD_DIR} --prefix ${prefix})
foreach(f bin/amfce include/amfce/cli.hpp include/amfce/sim/simulation.hpp include/amfce/control/controller_registry.hpp
          lib/cmake/amfce/amfceConfig.cmake lib/cmake/amfce/amfceTargets.cmake)
  if(NOT EXISTS ${prefix}/${f})
    message(FATAL_ERROR "install: ${prefix}/${f} missing")
  endif()
endforeach()

# The example is configured with nothing of this build but the prefix.
step("configure the example" 0 ${CMAKE_COMMAND} -S ${SOURCE_DIR}/examples/custom_controller -B ${example_build}
     -DCMAKE_PREFIX_PATH=${prefix} -DCMAKE_BUILD_TYPE=${BUILD_TYPE} -DCMAKE_CXX_COMPILER=${CXX}
     "-DCMAKE_CXX_FLAGS=${CXX_FLAGS}" "-DCMAKE_EXE_LINKER_FLAGS=${CXX_FLAGS}")
step("build the example" 0 ${CMAKE_COMMAND} --build ${example_build})

# The library flow flies the cut with example_pd and prints metrics.json.
step("fly_cut" 0 ${example_build}/fly_cut)
expect_in("fly_cut" "${step_out}" "\"controller\": \"example_pd\"")
expect_in("fly_cut" "${step_out}" "\"status\": \"completed\"")
expect_in("fly_cut" "${step_out}" "\"completed\": true")
# Its own parameters take --set, with the CLI's validation.
step("fly_cut --set" 2 ${example_build}/fly_cut --set controller.example_pd.kp_pos=-1)
expect_in("fly_cut --set" "${step_err}" "controller.example_pd.kp_pos")

# The command line with the controller registered: listed, flown by name, refused when mistyped.
step("amfce_pd list" 0 ${example_build}/amfce_pd list)
expect_in("amfce_pd list" "${step_out}" "example_pd")
expect_in("amfce_pd list" "${step_out}" "pirouette  turn in place by `yaw_deg` in `duration` [yaw_deg, duration]")
step("amfce_pd run" 0 ${example_build}/amfce_pd run cut --controller example_pd --out ${WORK_DIR}/run --quiet)
file(READ ${WORK_DIR}/run/metrics.json metrics)
expect_in("amfce_pd run" "${metrics}" "\"controller\": \"example_pd\"")
expect_in("amfce_pd run" "${metrics}" "\"completed\": true")
file(READ ${WORK_DIR}/run/config.yaml config)
expect_in("amfce_pd run" "${config}" "example_pd:")
# A segment type of its own (pirouette.cpp): read from a scenario file with its rules, flown.
file(WRITE ${WORK_DIR}/bad_pirouette.yaml "mission:\n  - {type: pirouette, yaw_deg: 900}\n")
step("amfce_pd run pirouette.yaml" 0 ${example_build}/amfce_pd run ${SOURCE_DIR}/examples/custom_controller/pirouette.yaml
     --out ${WORK_DIR}/pirouette --quiet)
file(READ ${WORK_DIR}/pirouette/metrics.json metrics)
expect_in("amfce_pd run pirouette.yaml" "${metrics}" "\"status\": \"completed\"")
step("amfce_pd run pirouette.yaml, a bad key" 2 ${example_build}/amfce_pd run ${WORK_DIR}/bad_pirouette.yaml
     --out ${WORK_DIR}/bad_pirouette --quiet)
expect_in("amfce_pd run pirouette.yaml, a bad key" "${step_err}" "mission[0].yaw_deg")
step("amfce_pd run --controller example_dp" 2 ${example_build}/amfce_pd run cut --controller example_dp --out ${WORK_DIR}/bad)
if(EXISTS ${WORK_DIR}/bad)
  message(FATAL_ERROR "a refused run left ${WORK_DIR}/bad behind")
endif()
# The Python package from the prefix alone (when this build has it).
if(PYTHON AND PYTHON_DIR)
  set(ENV{PYTHONPATH} ${prefix}/${PYTHON_DIR})
  # (no semicolons in the program: CMake would split the argument at them)
  step("python from the prefix" 0 ${PYTHON} -c
       "import amfce, sys\nr = amfce.run('hover', controller='pid', log=False)\nsys.stdout.write(amfce.__file__ + ' ' + r.status)")
  expect_in("python from the prefix" "${step_out}" "${prefix}/${PYTHON_DIR}/amfce/__init__.py completed")
endif()
file(REMOVE_RECURSE ${WORK_DIR})
