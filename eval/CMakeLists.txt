# pt_eval: scoring a solve against a synthetic shot's truth (pupiltrack eval).
pt_module_library(pt_eval PUBLIC pt_core pt_lie pt_solver PRIVATE nlohmann_json::nlohmann_json)
