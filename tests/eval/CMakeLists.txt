pt_module_tests(eval pt_eval pt_synth nlohmann_json::nlohmann_json)
