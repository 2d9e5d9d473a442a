# Simulated robots, operators and cameras with ground truth.
vsfix_add_module(sim
  SOURCES src/micron.cpp src/micron_experiment.cpp src/impedance_arm.cpp src/teleop_operator.cpp
          src/cubesat_world.cpp src/cubesat_loop.cpp src/cubesat_scene.cpp src/lens.cpp
          src/stereo_microscope.cpp
          src/rubber_slide.cpp src/hydraulic_arm.cpp src/path_operator.cpp
          src/leader_follower.cpp src/task_board.cpp
  PUBLIC_DEPS vsfix::core vsfix::fixtures vsfix::servo opencv_core
  PRIVATE_DEPS opencv_imgproc)
