# OpenCV is a test-only dependency here (the distortion oracle).
pt_module_tests(lensmodel pt_lensmodel OpenCV::core OpenCV::calib3d nlohmann_json::nlohmann_json)
