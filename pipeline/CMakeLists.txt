# pt_pipeline: the solve job end to end (track -> solve -> second pass ->
# re-solve -> exports) as a library; `pupiltrack solve` and the tests call it.
pt_module_library(pt_pipeline PUBLIC pt_core pt_tracker pt_solver pt_exports)
