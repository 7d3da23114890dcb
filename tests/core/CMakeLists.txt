pt_module_tests(core pt_core)
