pt_module_tests(imu pt_imu pt_synth)
