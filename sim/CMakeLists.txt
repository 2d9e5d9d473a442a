# Simulated robots, operators and cameras with ground truth.
vsfix_add_module(sim
  SOURCES src/micron.cpp src/micron_experiment.cpp src/stereo_microscope.cpp
  PUBLIC_DEPS vsfix::core vsfix::fixtures vsfix::servo opencv_core)
