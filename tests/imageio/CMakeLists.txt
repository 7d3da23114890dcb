pt_module_tests(imageio pt_imageio)
