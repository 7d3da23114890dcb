# ctest cli/configure_quiet (issue 15: "the configure step quiet when nothing
# is wrong"): configures the source tree in a fresh scratch build folder, as
# `cmake -S . -B build` does, and fails when
#  - a message() of our own (a CMakeLists.txt or cmake/*.cmake of this tree)
#    prints at the default level (NOTICE or STATUS; warnings and errors are
#    for real problems and allowed), or
#  - any output line is not one of CMake's "-- ..." status lines (a warning,
#    or a package's multi-line complaint).
# Usage: cmake -DSOURCE_DIR=<tree> -DSCRATCH_DIR=<empty folder> -P configure_quiet.cmake
if(NOT SOURCE_DIR OR NOT SCRATCH_DIR)
  message(FATAL_ERROR "configure_quiet: pass -DSOURCE_DIR and -DSCRATCH_DIR")
endif()
file(REMOVE_RECURSE "${SCRATCH_DIR}")
file(MAKE_DIRECTORY "${SCRATCH_DIR}")
set(build "${SCRATCH_DIR}/build")
set(log "${SCRATCH_DIR}/own_messages.txt")
set(hook "${SCRATCH_DIR}/message_hook.cmake")
file(WRITE "${log}" "")
# Included before project() (CMAKE_PROJECT_INCLUDE_BEFORE): message() records
# each default-level message whose caller is a file of SOURCE_DIR, then prints
# it as before. Inside a function CMAKE_CURRENT_LIST_FILE is the caller's file,
# so a message of a package's config file or of CMake's own modules is theirs.
file(WRITE "${hook}" "
function(message)
  set(mode \"\${ARGV0}\")
  if(ARGC LESS 2 OR NOT mode MATCHES \"^(FATAL_ERROR|SEND_ERROR|WARNING|AUTHOR_WARNING|DEPRECATION|NOTICE|STATUS|VERBOSE|DEBUG|TRACE|CHECK_START|CHECK_PASS|CHECK_FAIL|CONFIGURE_LOG)$\")
    set(mode NOTICE)
  endif()
  string(FIND \"\${CMAKE_CURRENT_LIST_FILE}\" \"${SOURCE_DIR}/\" at)
  if(at EQUAL 0 AND mode MATCHES \"^(NOTICE|STATUS|CHECK_START|CHECK_PASS|CHECK_FAIL)$\")
    file(APPEND \"${log}\" \"\${CMAKE_CURRENT_LIST_FILE}: message(\${ARGV})\\n\")
  endif()
  if(ARGC EQUAL 1)
    _message(\"\${ARGV0}\")
  elseif(ARGC EQUAL 2)
    _message(\${ARGV0} \"\${ARGV1}\")
  else()
    _message(\${ARGV})
  endif()
endfunction()
")
execute_process(
  COMMAND "${CMAKE_COMMAND}" -S "${SOURCE_DIR}" -B "${build}"
          "-DCMAKE_PROJECT_INCLUDE_BEFORE=${hook}"
  OUTPUT_VARIABLE out ERROR_VARIABLE err RESULT_VARIABLE rc)
set(all "${out}${err}")
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "configure_quiet: the configure failed (${rc}):\n${all}")
endif()
file(READ "${log}" own)
if(NOT own STREQUAL "")
  message(FATAL_ERROR "configure_quiet: messages of our own at the default level:\n${own}"
                      "whole output:\n${all}")
endif()
string(REPLACE "\n" ";" lines "${all}")
set(odd "")
foreach(line IN LISTS lines)
  if(NOT line STREQUAL "" AND NOT line MATCHES "^-- ")
    string(APPEND odd "  ${line}\n")
  endif()
endforeach()
if(NOT odd STREQUAL "")
  message(FATAL_ERROR "configure_quiet: lines that are not CMake's \"-- \" status lines:\n"
                      "${odd}whole output:\n${all}")
endif()
file(REMOVE_RECURSE "${SCRATCH_DIR}")
message(STATUS "configure_quiet: only CMake's status lines")
