# CLI tests run the built executable; they depend on it being built first.
pt_module_tests(cli pt_core nlohmann_json::nlohmann_json pt_imageio pt_lensmodel)
file(GLOB cli_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cc)
foreach(t ${cli_tests})
  get_filename_component(n ${t} NAME_WE)
  string(REGEX REPLACE "_test$" "" n ${n})
  add_dependencies(test_cli_${n} pupiltrack)
endforeach()
