# pt_synth: synthetic shot generator (the inverse of the readers, with known truth).
pt_module_library(pt_synth PUBLIC pt_core pt_lie PRIVATE nlohmann_json::nlohmann_json pt_imageio)
