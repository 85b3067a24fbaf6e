# config: the `ldvcal calibrate --config FILE.yaml` configuration (docs/configuration.md).
ldvcal_add_module(config SOURCES calibrate_config.cpp
  PUBLIC_DEPS ldvcal::estimation
  PRIVATE_DEPS yaml-cpp)
