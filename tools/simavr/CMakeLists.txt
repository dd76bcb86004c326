# The Arduino Uno board (boards/uno) built with the Debian AVR toolchain,
# and the simavr harness (tools/simavr/uno_sim.c) that runs it. Included
# from the top-level CMakeLists.txt with add_subdirectory(tools/simavr).
#
# Targets (all in ${CMAKE_BINARY_DIR}):
#   palmorient-uno.elf / .hex       the board firmware (avr-gcc -Os, -flto and size flags below)
#   palmorient-uno-probe.elf        the same with probe pins (PB0 around fw_tick,
#                                   PB3 in the PWM-update interrupt) for the bench
#   uno_sim                         the libsimavr harness (pty + edge log)
# Tests (ctest):
#   uno_budget                      flash <= 28 KB, static RAM <= 1.2 KB, stack bound
#                                   (tools/simavr/uno_budget.sh; reports numbers and budgets)
# The pytest end-to-end test is tests/e2e/test_uno_simavr.py.

if(CMAKE_SOURCE_DIR STREQUAL CMAKE_CURRENT_SOURCE_DIR)
  # built on its own (tests/e2e/uno_support.py does when the top level lacks it)
  cmake_minimum_required(VERSION 3.16)
  project(palmorient_uno C)
  enable_testing()
endif()
get_filename_component(PALM_ROOT ${CMAKE_CURRENT_SOURCE_DIR}/../.. ABSOLUTE)
find_program(PALM_AVR_GCC_UNO avr-gcc)
find_program(PALM_AVR_OBJCOPY avr-objcopy)
find_program(PALM_AVR_SIZE avr-size)
find_package(PkgConfig QUIET)
if(PKG_CONFIG_FOUND)
  pkg_check_modules(SIMAVR QUIET simavr)
endif()

if(NOT PALM_AVR_GCC_UNO OR NOT PALM_AVR_OBJCOPY)
  message(STATUS "avr-gcc/avr-objcopy not found: the Uno board (boards/uno) is left out")
  return()
endif()

file(GLOB PALM_UNO_CORE CONFIGURE_DEPENDS ${PALM_ROOT}/firmware/*.c)
file(GLOB PALM_UNO_BOARD CONFIGURE_DEPENDS ${PALM_ROOT}/boards/uno/*.c)
# For size (docs/boards/uno.md, "Budgets"): -flto, -mcall-prologues, -mrelax,
# -mstrict-X, -fno-move-loop-invariants, -fno-gcse, and -fno-tree-dominator-opts
# -fno-early-inlining -fno-tree-copy-prop (154 bytes together, the tick 1 cycle
# slower; -fno-inline-small-functions would save ~10 bytes more, but inlines
# less on the tick path);
# platformio.ini's env:uno and env:nanoatmega328 carry the same build_flags.
set(PALM_UNO_FLAGS -mmcu=atmega328p -DF_CPU=16000000UL -std=c99 -Os -g -Wall -Wextra -Wconversion -Werror
    -ffunction-sections -fdata-sections -flto -mcall-prologues -mrelax -mstrict-X -fno-move-loop-invariants -fno-gcse
    -fno-tree-dominator-opts -fno-early-inlining -fno-tree-copy-prop
    -fstack-usage -I${PALM_ROOT}/firmware)

foreach(variant uno uno-probe)
  set(extra)
  if(variant STREQUAL "uno-probe")
    set(extra -DUNO_PROBE)
  endif()
  set(elf ${CMAKE_BINARY_DIR}/palmorient-${variant}.elf)
  set(objdir ${CMAKE_BINARY_DIR}/palmorient-${variant}.obj)
  # With -flto the stack usage (-fstack-usage) of the final code is written
  # by the link-time compilation, into TMPDIR: the object directory, emptied
  # first so that uno_budget.sh reads only this build's .su files.
  add_custom_command(
    OUTPUT ${elf}
    COMMAND ${CMAKE_COMMAND} -E remove_directory ${objdir}
    COMMAND ${CMAKE_COMMAND} -E make_directory ${objdir}
    COMMAND ${CMAKE_COMMAND} -E env TMPDIR=${objdir}
            ${CMAKE_COMMAND} -E chdir ${objdir} ${PALM_AVR_GCC_UNO} ${PALM_UNO_FLAGS} ${extra}
            -Wl,--gc-sections -Wl,-Map=${CMAKE_BINARY_DIR}/palmorient-${variant}.map
            ${PALM_UNO_BOARD} ${PALM_UNO_CORE} -o ${elf}
    DEPENDS ${PALM_UNO_BOARD} ${PALM_UNO_CORE}
    COMMENT "avr-gcc: palmorient-${variant}.elf"
    VERBATIM)
  add_custom_target(palmorient-${variant} ALL DEPENDS ${elf})
endforeach()
add_custom_command(
  OUTPUT ${CMAKE_BINARY_DIR}/palmorient-uno.hex
  COMMAND ${PALM_AVR_OBJCOPY} -O ihex -R .eeprom ${CMAKE_BINARY_DIR}/palmorient-uno.elf ${CMAKE_BINARY_DIR}/palmorient-uno.hex
  DEPENDS ${CMAKE_BINARY_DIR}/palmorient-uno.elf
  VERBATIM)
add_custom_target(palmorient-uno-hex ALL DEPENDS ${CMAKE_BINARY_DIR}/palmorient-uno.hex)

if(SIMAVR_FOUND)
  add_executable(uno_sim ${CMAKE_CURRENT_SOURCE_DIR}/uno_sim.c)
  target_include_directories(uno_sim PRIVATE ${SIMAVR_INCLUDE_DIRS})
  target_link_libraries(uno_sim PRIVATE ${SIMAVR_LIBRARIES} elf)
  target_compile_options(uno_sim PRIVATE -Wall -Wextra)
  set_target_properties(uno_sim PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
else()
  message(STATUS "simavr (libsimavr-dev) not found: the uno_sim harness is left out")
endif()

option(PALM_UNO_BUDGET_TEST "register the uno_budget ctest (flash <= 28 KB, RAM <= 1.2 KB); it reports the numbers and fails when one is over" ON)
if(PALM_AVR_SIZE AND PALM_UNO_BUDGET_TEST)
  add_test(NAME uno_budget
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/uno_budget.sh ${CMAKE_BINARY_DIR}/palmorient-uno.elf
                   ${CMAKE_BINARY_DIR}/palmorient-uno.obj)
endif()
