# pt_imu: Kdi / K61 decoding, timing, calibration, preintegration.
pt_module_library(pt_imu PUBLIC pt_core pt_lie)
