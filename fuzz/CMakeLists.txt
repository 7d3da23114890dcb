# libFuzzer harnesses, one per reader of a shot folder (docs in README.md,
# "Fuzzing and sanitizers").
#
# -DPUPILTRACK_FUZZ=ON (clang only; the top-level CMakeLists.txt then
# instruments every library with -fsanitize=fuzzer-no-link,address,undefined):
# fuzz_<reader> executables, each registered with ctest as "fuzz/<reader>": a
# replay of its corpus (fuzz/corpus/<reader>/, every file once) and then
# PUPILTRACK_FUZZ_SECONDS of fuzzing from it (new inputs go to a scratch
# folder in the build tree, never into the repository's corpus).
# scripts/fuzz.sh builds and runs them for longer.
#
# -DPUPILTRACK_FUZZ_REPLAY=ON (any compiler, no libFuzzer): the same harnesses
# linked with replay_main.cc as fuzz_replay_<reader>, ctest "fuzz/<reader>_replay":
# every corpus file once (scripts/sanitize.sh turns this on under ASan + UBSan).
set(PUPILTRACK_FUZZ_SECONDS 10 CACHE STRING "seconds of fuzzing per harness in ctest")

# The solver's shot reader (LoadSolverInput: tracks.csv as the solve reads
# it), compiled here from its source: the fuzz build needs no Ceres code.
add_library(pt_fuzz_solver_readers STATIC ${PROJECT_SOURCE_DIR}/solver/shot_input.cc)
target_include_directories(pt_fuzz_solver_readers PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(pt_fuzz_solver_readers PUBLIC pt_core pt_lie pt_imu pt_lensmodel)

set(PT_FUZZ_TARGETS)
set(PT_FUZZ_REPLAY_TARGETS)
function(pt_fuzz_target reader)
  cmake_parse_arguments(ARG "" "" "LIBS" ${ARGN})
  if(PUPILTRACK_FUZZ_REPLAY)
    set(rtarget fuzz_replay_${reader})
    add_executable(${rtarget} ${reader}_fuzz.cc replay_main.cc)
    target_include_directories(${rtarget} PRIVATE ${PROJECT_SOURCE_DIR})
    target_link_libraries(${rtarget} PRIVATE ${ARG_LIBS})
    target_compile_definitions(${rtarget} PRIVATE PT_FUZZ_DIR="${CMAKE_CURRENT_SOURCE_DIR}")
    add_test(NAME fuzz/${reader}_replay COMMAND ${rtarget} ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${reader})
    set_tests_properties(fuzz/${reader}_replay PROPERTIES TIMEOUT 300)
    set(PT_FUZZ_REPLAY_TARGETS ${PT_FUZZ_REPLAY_TARGETS} ${rtarget} PARENT_SCOPE)
  endif()
  if(NOT PUPILTRACK_FUZZ)
    return()
  endif()
  set(target fuzz_${reader})
  add_executable(${target} ${reader}_fuzz.cc)
  target_include_directories(${target} PRIVATE ${PROJECT_SOURCE_DIR})
  target_link_libraries(${target} PRIVATE ${ARG_LIBS})
  target_compile_definitions(${target} PRIVATE PT_FUZZ_DIR="${CMAKE_CURRENT_SOURCE_DIR}")
  target_link_options(${target} PRIVATE -fsanitize=fuzzer,address,undefined)
  set(scratch ${CMAKE_BINARY_DIR}/fuzz_scratch/${reader})
  add_test(NAME fuzz/${reader}
           COMMAND ${CMAKE_COMMAND} -E env
                   ASAN_OPTIONS=halt_on_error=1:detect_leaks=1
                   UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
                   ${CMAKE_CURRENT_SOURCE_DIR}/run_one.sh $<TARGET_FILE:${target}>
                   ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${reader} ${scratch}
                   ${PUPILTRACK_FUZZ_SECONDS})
  set_tests_properties(fuzz/${reader} PROPERTIES TIMEOUT 600)
  set(PT_FUZZ_TARGETS ${PT_FUZZ_TARGETS} ${target} PARENT_SCOPE)
endfunction()

pt_fuzz_target(kdi LIBS pt_imu)
pt_fuzz_target(k61 LIBS pt_imu)
pt_fuzz_target(lens_distortion LIBS pt_lensmodel)
pt_fuzz_target(lens_shading LIBS pt_lensmodel)
pt_fuzz_target(shot_json LIBS pt_core)
pt_fuzz_target(frames_csv LIBS pt_lensmodel)
pt_fuzz_target(tracks_csv LIBS pt_fuzz_solver_readers)
pt_fuzz_target(camera_csv LIBS pt_core)
pt_fuzz_target(imu_csv LIBS pt_imu)
pt_fuzz_target(image LIBS pt_imageio)
if(PUPILTRACK_FUZZ)
  add_custom_target(fuzz_all DEPENDS ${PT_FUZZ_TARGETS})
endif()
if(PUPILTRACK_FUZZ_REPLAY)
  add_custom_target(fuzz_replay_all DEPENDS ${PT_FUZZ_REPLAY_TARGETS})
endif()
