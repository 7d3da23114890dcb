# pt_synth: synthetic shot generator (the inverse of the readers, with known truth).
pt_module_library(pt_synth PUBLIC pt_core pt_lie PRIVATE nlohmann_json::nlohmann_json pt_imageio)
# The replay scenario's default recording lives in the shared folder (replay.h DefaultReplayDir).
target_compile_definitions(pt_synth PRIVATE PT_SHARED_DIR="${PT_SHARED_DIR}")
