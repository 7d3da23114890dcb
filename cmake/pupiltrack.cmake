# pt_add_test(MODULE NAME SOURCES... LIBS ...)
# Builds tests/MODULE/NAME_test.cc (and any extra SOURCES) into one GoogleTest
# executable and registers it with ctest as "MODULE/NAME", with the TIMEOUT
# PT_TEST_TIMEOUT (seconds; ctest's --timeout does not override a test's own
# TIMEOUT: scripts/sanitize.sh raises it for the ~10x slower sanitizer build).
set(PT_TEST_TIMEOUT 600 CACHE STRING "ctest TIMEOUT of each test (s)")
function(pt_add_test module name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBS" ${ARGN})
  set(target test_${module}_${name})
  add_executable(${target} ${name}_test.cc ${ARG_SOURCES})
  target_link_libraries(${target} PRIVATE ${ARG_LIBS} GTest::gtest GTest::gtest_main)
  target_compile_definitions(${target} PRIVATE
    PT_SHARED_DIR="${PT_SHARED_DIR}"
    PT_BINARY_DIR="${CMAKE_BINARY_DIR}"
    PT_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
  add_test(NAME ${module}/${name} COMMAND ${target})
  set_tests_properties(${module}/${name} PROPERTIES TIMEOUT ${PT_TEST_TIMEOUT})
endfunction()

# pt_find_opencv(MODULES...): imported targets OpenCV::<module> for Debian's
# per-module packages (libopencv-<module>-dev), headers in /usr/include/opencv4.
function(pt_find_opencv)
  find_path(PT_OPENCV_INCLUDE_DIR opencv2/core.hpp PATH_SUFFIXES opencv4 REQUIRED)
  foreach(m ${ARGN})
    find_library(PT_OPENCV_${m}_LIBRARY NAMES opencv_${m} REQUIRED)
    if(NOT TARGET OpenCV::${m})
      add_library(OpenCV::${m} UNKNOWN IMPORTED GLOBAL)
      set_target_properties(OpenCV::${m} PROPERTIES
        IMPORTED_LOCATION "${PT_OPENCV_${m}_LIBRARY}"
        INTERFACE_INCLUDE_DIRECTORIES "${PT_OPENCV_INCLUDE_DIR}")
    endif()
  endforeach()
  # Quiet when found (`cmake --log-level=VERBOSE` shows it); a missing module
  # stops the configure with find_library's error.
  message(VERBOSE "OpenCV modules: ${ARGN} (headers in ${PT_OPENCV_INCLUDE_DIR})")
endfunction()

# pt_module_library(TARGET PUBLIC_LIBS... [PRIVATE libs...]): a static library of
# every .cc in the current folder (globbed, so helpers never edit this file to add
# sources), include root = repository root.
function(pt_module_library target)
  cmake_parse_arguments(ARG "" "" "PUBLIC;PRIVATE" ${ARGN})
  file(GLOB srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
  if(srcs)
    add_library(${target} STATIC ${srcs})
    target_include_directories(${target} PUBLIC ${PROJECT_SOURCE_DIR})
    target_link_libraries(${target} PUBLIC ${ARG_PUBLIC} PRIVATE ${ARG_PRIVATE})
  else()  # headers only (so far)
    add_library(${target} INTERFACE)
    target_include_directories(${target} INTERFACE ${PROJECT_SOURCE_DIR})
    target_link_libraries(${target} INTERFACE ${ARG_PUBLIC} ${ARG_PRIVATE})
  endif()
endfunction()

# pt_module_tests(MODULE LIBS...): one ctest "MODULE/NAME" per NAME_test.cc here.
function(pt_module_tests module)
  file(GLOB tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cc)
  foreach(t ${tests})
    get_filename_component(n ${t} NAME_WE)
    string(REGEX REPLACE "_test$" "" n ${n})
    pt_add_test(${module} ${n} LIBS ${ARGN})
  endforeach()
endfunction()
