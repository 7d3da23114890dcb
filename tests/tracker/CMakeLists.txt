# Tracker tests. accuracy: rendered synthetic shots (pt_synth) scored by ray
# casting and by eval's ScoreTracks.
pt_add_test(tracker geometry LIBS pt_tracker)
# The noise estimate and the noise-corrected appearance statistic.
pt_add_test(tracker noise_estimate LIBS pt_tracker)
pt_add_test(tracker sequence LIBS pt_tracker pt_synth pt_imageio)
pt_add_test(tracker accuracy LIBS pt_tracker pt_synth pt_eval)
# The full pipeline through the CLI (synth at test size in-process, then
# pupiltrack track, solve, eval).
pt_add_test(tracker pipeline LIBS pt_synth nlohmann_json::nlohmann_json)
add_dependencies(test_tracker_pipeline pupiltrack)
# The second pass after a first solve and per-frame masks (rendered handheld
# shot, first solve and re-solve through pt_solver).
pt_add_test(tracker second_pass LIBS pt_tracker pt_synth pt_solver pt_eval pt_imageio)
# Real frames (EuRoC V1_01 cam0, ../shared/reference) against stock OpenCV KLT
# run in the test on the same frames.
pt_add_test(tracker real_plates LIBS pt_tracker pt_synth pt_imageio OpenCV::core OpenCV::imgproc
            OpenCV::video OpenCV::imgcodecs)
