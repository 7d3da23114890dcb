pt_module_tests(solver pt_solver pt_synth pt_eval nlohmann_json::nlohmann_json GTest::gmock)
