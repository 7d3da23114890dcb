# pt_pipeline: the solve job end to end (track -> solve -> second pass ->
# re-solve -> exports) as a library; `pupiltrack solve` and the tests call it;
# and `pupiltrack demo`'s job (generate, solve, score: demo.h).
pt_module_library(pt_pipeline PUBLIC pt_core pt_tracker pt_solver pt_exports pt_eval pt_synth)
