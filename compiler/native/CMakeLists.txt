# The native trial engine of plancc.sim (docs/simulation.md, "The native
# trial engine"): the Python module plancc.sim._engine, C++17 over
# Chipmunk2D's C API, Eigen and nlohmann-json, bound with pybind11.
#
# Built by the package's own build: `pip install -e .` (scikit-build-core,
# pyproject.toml) runs this file; tools/setup.sh installs the Debian
# packages it needs (libchipmunk-dev libeigen3-dev nlohmann-json3-dev
# pybind11-dev). When one of them is missing the engine is not built, with a
# warning, and plancc runs its trials on pymunk (plancc.sim.engine says so in
# one line).
#
# Chipmunk: Debian's libchipmunk (default), or, with
# -DPLANCC_CHIPMUNK_SOURCE=DIR, a Chipmunk source tree (DIR/src/*.c,
# DIR/include) compiled here with -DNDEBUG: how the speed of Debian's build,
# which keeps Chipmunk's debug checks, was measured (docs/simulation.md).
cmake_minimum_required(VERSION 3.18)
project(plancc_native LANGUAGES C CXX)

set(PLANCC_ENGINE_VERSION 1)   # part of the calibration cache key: raise it when a trial changes
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()
set(PLANCC_CHIPMUNK_SOURCE "" CACHE PATH "build Chipmunk from this source tree instead of Debian's libchipmunk")
set(PLANCC_CHIPMUNK_FLAGS "-O2" CACHE STRING "compiler options of a Chipmunk built from PLANCC_CHIPMUNK_SOURCE")

function(plancc_skip why)
  message(WARNING "plancc: the native trial engine is not built: ${why}; "
                  "plancc will run its trials on pymunk (tools/setup.sh installs what it needs)")
endfunction()

find_package(Python 3.11 COMPONENTS Interpreter Development.Module)
find_package(pybind11 2.10 CONFIG QUIET)
find_package(Eigen3 3.3 NO_MODULE QUIET)
find_package(nlohmann_json 3.2 QUIET)
if(NOT Python_FOUND)
  plancc_skip("no Python development files")
  return()
endif()
if(NOT pybind11_FOUND)
  plancc_skip("pybind11 not found (Debian: pybind11-dev; PyPI: pybind11)")
  return()
endif()
if(NOT Eigen3_FOUND)
  plancc_skip("Eigen 3 not found (Debian: libeigen3-dev)")
  return()
endif()
if(NOT nlohmann_json_FOUND)
  plancc_skip("nlohmann-json not found (Debian: nlohmann-json3-dev)")
  return()
endif()

if(PLANCC_CHIPMUNK_SOURCE)
  file(GLOB CHIPMUNK_SOURCES ${PLANCC_CHIPMUNK_SOURCE}/src/*.c)
  list(FILTER CHIPMUNK_SOURCES EXCLUDE REGEX "cpHastySpace\\.c$")
  if(NOT CHIPMUNK_SOURCES)
    message(FATAL_ERROR "PLANCC_CHIPMUNK_SOURCE=${PLANCC_CHIPMUNK_SOURCE}: no src/*.c there")
  endif()
  add_library(plancc_chipmunk STATIC ${CHIPMUNK_SOURCES})
  target_include_directories(plancc_chipmunk PUBLIC ${PLANCC_CHIPMUNK_SOURCE}/include)
  target_compile_definitions(plancc_chipmunk PRIVATE NDEBUG)
  target_compile_options(plancc_chipmunk PRIVATE -std=gnu99 ${PLANCC_CHIPMUNK_FLAGS} -w)
  target_link_libraries(plancc_chipmunk PUBLIC m)
  set(CHIPMUNK_TARGET plancc_chipmunk)
  set(CHIPMUNK_BUILD "source ${PLANCC_CHIPMUNK_SOURCE}, ${PLANCC_CHIPMUNK_FLAGS} -DNDEBUG")
else()
  find_path(CHIPMUNK_INCLUDE_DIR chipmunk/chipmunk.h)
  # Debian's -dev package has the static library only, without -fPIC; the
  # shared one (libchipmunk7) is what a Python module can link
  find_library(CHIPMUNK_LIBRARY NAMES libchipmunk.so libchipmunk.so.7 chipmunk)
  if(NOT CHIPMUNK_INCLUDE_DIR OR NOT CHIPMUNK_LIBRARY)
    plancc_skip("Chipmunk2D not found (Debian: libchipmunk-dev)")
    return()
  endif()
  add_library(plancc_chipmunk INTERFACE)
  target_include_directories(plancc_chipmunk INTERFACE ${CHIPMUNK_INCLUDE_DIR})
  target_link_libraries(plancc_chipmunk INTERFACE ${CHIPMUNK_LIBRARY} m)
  set(CHIPMUNK_TARGET plancc_chipmunk)
  target_compile_definitions(plancc_chipmunk INTERFACE PLANCC_CATCH_CHIPMUNK_CHECKS)
  set(CHIPMUNK_BUILD "system ${CHIPMUNK_LIBRARY}")
endif()

pybind11_add_module(_engine MODULE
  src/module.cpp src/batch.cpp src/trial.cpp src/world.cpp src/placement.cpp src/classify.cpp
  src/messages.cpp)
target_link_libraries(_engine PRIVATE ${CHIPMUNK_TARGET} Eigen3::Eigen nlohmann_json::nlohmann_json)
target_compile_definitions(_engine PRIVATE
  PLANCC_ENGINE_VERSION=${PLANCC_ENGINE_VERSION}
  PLANCC_CHIPMUNK_BUILD="${CHIPMUNK_BUILD}")
target_compile_options(_engine PRIVATE -Wall -Wextra -Wpedantic -Wshadow)
install(TARGETS _engine LIBRARY DESTINATION plancc/sim)
message(STATUS "plancc: native trial engine: Chipmunk ${CHIPMUNK_BUILD}")
