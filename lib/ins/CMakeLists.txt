# ins: strapdown mechanization (and, in further calls, alignment and dead reckoning).
ldvcal_add_module(ins SOURCES mechanization.cpp PUBLIC_DEPS ldvcal::geodesy ldvcal::sensors)
# Initial alignment and LDV/gyro dead reckoning (the calibration's companions).
ldvcal_add_module(ins SOURCES alignment.cpp dead_reckoning.cpp PUBLIC_DEPS ldvcal::io)
# Stops found in the data (zero-velocity detection from IMU, LDV and DGPS).
ldvcal_add_module(ins SOURCES stop_detection.cpp PUBLIC_DEPS ldvcal::io)
