vsfix_add_test(apps_cubesat_graph_test SOURCES cubesat_graph_test.cpp
               LIBS vsfix_cubesat_scenario LABEL integration)
vsfix_add_test(apps_micron_vision_test SOURCES micron_vision_test.cpp LIBS vsfix_apps_micron
               LABEL integration)
vsfix_add_test(apps_study_report_test SOURCES study_report_test.cpp LIBS vsfix_study_report
               LABEL unit)
vsfix_add_test(apps_plotting_test SOURCES plotting_test.cpp LIBS vsfix_apps_plotting
               LABEL unit)
