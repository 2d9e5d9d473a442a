vsfix_add_test(apps_cubesat_graph_test SOURCES cubesat_graph_test.cpp
               LIBS vsfix_cubesat_scenario LABEL integration)
