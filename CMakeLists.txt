# palmorient firmware: the portable core (firmware/), the host board
# (boards/host -> build/palmorient-host), the Unity unit tests
# (tests/firmware/test_*/, run by ctest) and, with clang, the libFuzzer
# targets (tests/firmware/fuzz/, -DPALM_FUZZ=ON). tools/test-firmware.sh
# drives all of it.
cmake_minimum_required(VERSION 3.16)
project(palmorient C)

set(CMAKE_C_STANDARD 99)
set(CMAKE_C_STANDARD_REQUIRED ON)
set(CMAKE_C_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE RelWithDebInfo)
endif()

option(PALM_SANITIZE "build the unit tests and the host board with ASan and UBSan" OFF)
option(PALM_FUZZ "build the libFuzzer targets (needs clang)" OFF)

set(PALM_WARNINGS -Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wstrict-prototypes -Werror)

file(GLOB PALM_CORE_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/firmware/*.c)
set(PALM_SAN_FLAGS)
if(PALM_SANITIZE)
  set(PALM_SAN_FLAGS -fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer)
endif()

add_library(palm_core STATIC ${PALM_CORE_SOURCES})
target_include_directories(palm_core PUBLIC ${CMAKE_SOURCE_DIR}/firmware)
target_compile_options(palm_core PRIVATE ${PALM_WARNINGS} ${PALM_SAN_FLAGS})
target_link_options(palm_core PUBLIC ${PALM_SAN_FLAGS})

# ---- the host board --------------------------------------------------------
add_executable(palmorient-host ${CMAKE_SOURCE_DIR}/boards/host/main.c)
target_link_libraries(palmorient-host PRIVATE palm_core)
target_compile_options(palmorient-host PRIVATE -Wall -Wextra ${PALM_SAN_FLAGS})
set_target_properties(palmorient-host PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})

# ---- Unity: a real one if there is one, else the stand-in ---------------------
set(PALM_UNITY_SOURCES)
set(PALM_UNITY_INCLUDE)
set(PALM_UNITY_LIBS)
if(DEFINED ENV{UNITY_ROOT} AND EXISTS "$ENV{UNITY_ROOT}/src/unity.c")
  set(PALM_UNITY_SOURCES "$ENV{UNITY_ROOT}/src/unity.c")
  set(PALM_UNITY_INCLUDE "$ENV{UNITY_ROOT}/src")
  message(STATUS "Unity: $ENV{UNITY_ROOT} (UNITY_ROOT)")
else()
  find_path(PALM_SYS_UNITY_INCLUDE unity.h PATH_SUFFIXES unity)
  find_library(PALM_SYS_UNITY_LIB unity)
  if(PALM_SYS_UNITY_INCLUDE AND PALM_SYS_UNITY_LIB)
    set(PALM_UNITY_INCLUDE ${PALM_SYS_UNITY_INCLUDE})
    set(PALM_UNITY_LIBS ${PALM_SYS_UNITY_LIB})
    message(STATUS "Unity: system install ${PALM_SYS_UNITY_LIB}")
  else()
    set(PALM_UNITY_SOURCES ${CMAKE_SOURCE_DIR}/tests/firmware/unity_stub/unity.c)
    set(PALM_UNITY_INCLUDE ${CMAKE_SOURCE_DIR}/tests/firmware/unity_stub)
    message(STATUS "Unity: not found (no UNITY_ROOT, no system install): using the stand-in tests/firmware/unity_stub")
  endif()
endif()

set(PALM_TEST_SUPPORT ${CMAKE_SOURCE_DIR}/tests/firmware/fake_hal.c ${CMAKE_SOURCE_DIR}/tests/firmware/test_support.c)

enable_testing()
file(GLOB PALM_TEST_DIRS LIST_DIRECTORIES true ${CMAKE_SOURCE_DIR}/tests/firmware/test_*)
foreach(dir ${PALM_TEST_DIRS})
  if(IS_DIRECTORY ${dir})
    get_filename_component(name ${dir} NAME)
    file(GLOB srcs CONFIGURE_DEPENDS ${dir}/*.c)
    add_executable(${name} ${srcs} ${PALM_TEST_SUPPORT} ${PALM_UNITY_SOURCES})
    target_include_directories(${name} PRIVATE ${PALM_UNITY_INCLUDE} ${CMAKE_SOURCE_DIR}/tests/firmware)
    target_compile_definitions(${name} PRIVATE PALM_VECTORS_DIR="${CMAKE_SOURCE_DIR}/tests/vectors"
                                               PALM_DOCS_DIR="${CMAKE_SOURCE_DIR}/docs")
    target_compile_options(${name} PRIVATE -Wall -Wextra ${PALM_SAN_FLAGS})
    target_link_libraries(${name} PRIVATE palm_core ${PALM_UNITY_LIBS} m)
    add_test(NAME ${name} COMMAND ${name} WORKING_DIRECTORY ${CMAKE_SOURCE_DIR})
    if(name STREQUAL "test_vectors")
      # without vectors Unity ignores both tests with the reason; ctest shows that as skipped, not passed
      set_tests_properties(${name} PROPERTIES SKIP_REGULAR_EXPRESSION "[0-9]+ Tests 0 Failures [1-9][0-9]* Ignored")
    endif()
  endif()
endforeach()

# ---- the core must build for the ATmega328P (16-bit int) ----------------------
find_program(PALM_AVR_GCC avr-gcc)
if(PALM_AVR_GCC)
  add_test(NAME core_builds_for_avr
           COMMAND ${PALM_AVR_GCC} -mmcu=atmega328p -std=c99 -Os -Wall -Wextra -Wconversion -Werror
                   -fsyntax-only ${PALM_CORE_SOURCES})
else()
  message(STATUS "avr-gcc not found: the core_builds_for_avr test is left out")
endif()

# ---- libFuzzer targets ---------------------------------------------------------
if(PALM_FUZZ)
  if(NOT CMAKE_C_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "PALM_FUZZ needs clang (CC=clang)")
  endif()
  set(PALM_FUZZ_FLAGS -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer -g)
  foreach(target plan console frame)
    add_executable(fuzz_${target} ${CMAKE_SOURCE_DIR}/tests/firmware/fuzz/fuzz_${target}.c
                   ${CMAKE_SOURCE_DIR}/tests/firmware/fake_hal.c ${PALM_CORE_SOURCES})
    target_include_directories(fuzz_${target} PRIVATE ${CMAKE_SOURCE_DIR}/firmware ${CMAKE_SOURCE_DIR}/tests/firmware)
    target_compile_options(fuzz_${target} PRIVATE ${PALM_FUZZ_FLAGS})
    target_link_options(fuzz_${target} PRIVATE ${PALM_FUZZ_FLAGS})
  endforeach()
endif()

# The Arduino Uno board and its simavr harness (tools/simavr/CMakeLists.txt;
# needs avr-gcc, and libsimavr for the harness). Not in the clang fuzz build.
if(NOT PALM_FUZZ)
  add_subdirectory(tools/simavr)
endif()
