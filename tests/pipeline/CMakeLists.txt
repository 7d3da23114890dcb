# The solve job as a library (pipeline/track_and_solve.h) on a small rendered
# synthetic shot (pt_synth in-process).
pt_module_tests(pipeline pt_pipeline pt_synth nlohmann_json::nlohmann_json)
