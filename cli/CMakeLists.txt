# The pupiltrack executable. Each cli/cmd_*.cc registers one subcommand; they are
# compiled straight into the executable so their static registration is kept.
file(GLOB PT_CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
add_executable(pupiltrack ${PT_CLI_SOURCES})
set_target_properties(pupiltrack PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
target_include_directories(pupiltrack PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(pupiltrack PRIVATE CLI11::CLI11 nlohmann_json::nlohmann_json pt_core)
# Modules add themselves when they exist.
foreach(lib pt_lie pt_imu pt_lensmodel pt_imageio pt_synth pt_tracker pt_solver pt_eval pt_exports
            pt_pipeline)
  if(TARGET ${lib})
    target_link_libraries(pupiltrack PRIVATE ${lib})
  endif()
endforeach()
