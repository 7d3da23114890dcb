pt_module_tests(lie pt_lie GTest::gmock)
