vsfix_add_test(servo_visp_servo_fixture_test SOURCES visp_servo_fixture_test.cpp LIBS vsfix::servo
  LABEL unit)
