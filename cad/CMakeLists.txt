# CAD (STEP via OpenCascade) -> fixture proposals (DESIGN.md section 1: cad -> core, fixtures).
vsfix_add_module(cad
  SOURCES src/step_reader.cpp src/step_names.cpp src/task_board.cpp src/task_board_check.cpp src/proposals.cpp
  PUBLIC_DEPS vsfix::core vsfix::fixtures
  PRIVATE_DEPS vsfix::thirdparty::occt)
