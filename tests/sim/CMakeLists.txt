vsfix_add_test(sim_micron_test SOURCES micron_test.cpp LIBS vsfix::sim LABEL unit)
vsfix_add_test(sim_impedance_arm_test SOURCES impedance_arm_test.cpp LIBS vsfix::sim LABEL unit)
vsfix_add_test(sim_teleoperation_test SOURCES teleoperation_test.cpp LIBS vsfix::sim LABEL unit)
vsfix_add_test(sim_cubesat_loop_test SOURCES cubesat_loop_test.cpp LIBS vsfix::sim LABEL unit)
