vsfix_add_test(sim_micron_test SOURCES micron_test.cpp LIBS vsfix::sim LABEL unit)
vsfix_add_test(sim_impedance_arm_test SOURCES impedance_arm_test.cpp LIBS vsfix::sim LABEL unit)
vsfix_add_test(sim_cubesat_loop_test SOURCES cubesat_loop_test.cpp LIBS vsfix::sim LABEL unit)
vsfix_add_test(sim_cubesat_scene_test SOURCES cubesat_scene_test.cpp LIBS vsfix::sim opencv_calib3d
               LABEL unit)
vsfix_add_test(sim_teleop_operator_test SOURCES teleop_operator_test.cpp LIBS vsfix::sim LABEL unit)
vsfix_add_test(sim_hydraulic_arm_test SOURCES hydraulic_arm_test.cpp LIBS vsfix::sim LABEL unit)
vsfix_add_test(sim_leader_follower_test SOURCES leader_follower_test.cpp LIBS vsfix::sim LABEL unit)
vsfix_add_test(sim_task_board_test SOURCES task_board_test.cpp LIBS vsfix::sim LABEL unit)
vsfix_add_test(sim_stereo_microscope_test SOURCES stereo_microscope_test.cpp LIBS vsfix::sim
               LABEL unit)
