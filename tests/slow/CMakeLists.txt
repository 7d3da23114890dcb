# Slow statistical checks (-DPUPILTRACK_SLOW_TESTS=ON; not in the README's test
# command: they take longer than CI's share allows). Figures in the README
# ("Slow checks").
pt_module_tests(slow pt_solver pt_synth pt_eval nlohmann_json::nlohmann_json)
