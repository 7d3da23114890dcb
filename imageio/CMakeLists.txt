# pt_imageio: PNG (8/16-bit, via OpenCV imgcodecs) and 32-bit float EXR (OpenEXR) I/O.
pt_module_library(pt_imageio PUBLIC pt_core PRIVATE OpenCV::core OpenCV::imgcodecs OpenEXR::OpenEXR)
