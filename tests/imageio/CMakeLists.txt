# OpenCV imgcodecs and OpenEXR are test-only oracles here (files written or
# decoded independently of pt_imageio); they stay private to pt_imageio itself.
pt_module_tests(imageio pt_imageio OpenCV::core OpenCV::imgcodecs OpenEXR::OpenEXR)
