pt_module_tests(solver pt_solver nlohmann_json::nlohmann_json GTest::gmock)
