vsfix_add_test(servo_visp_servo_fixture_test SOURCES visp_servo_fixture_test.cpp LIBS vsfix::servo
  LABEL unit)
vsfix_add_test(servo_robot_state_buffer_test SOURCES robot_state_buffer_test.cpp LIBS vsfix::servo
               LABEL unit)
