# tests of the studies module
vsfix_add_test(studies_cubesat_graph_test SOURCES cubesat_graph_test.cpp LIBS vsfix::studies
               LABEL integration)
# Also replays a recording through the command (`vsfix replay` of a micron dataset).
vsfix_add_test(studies_micron_vision_test SOURCES micron_vision_test.cpp
               LIBS vsfix::studies vsfix_apps_commands LABEL integration)
vsfix_add_test(studies_micron_graph_test SOURCES micron_graph_test.cpp LIBS vsfix::studies
               LABEL integration)
vsfix_add_test(studies_statistics_test SOURCES statistics_test.cpp LIBS vsfix::studies LABEL unit)
vsfix_add_test(studies_plotting_test SOURCES plotting_test.cpp LIBS vsfix::studies LABEL unit)
vsfix_add_test(studies_paper_claims_test SOURCES paper_claims_test.cpp LIBS vsfix::studies
               LABEL integration)
target_compile_definitions(studies_paper_claims_test PRIVATE
                           VSFIX_SCENARIOS_DIR="${PROJECT_SOURCE_DIR}/scenarios")
vsfix_add_test(studies_cubesat_faults_test SOURCES cubesat_faults_test.cpp LIBS vsfix::studies
               LABEL integration)
vsfix_add_test(studies_cubesat_replay_test SOURCES cubesat_replay_test.cpp LIBS vsfix::studies
               LABEL integration)
vsfix_add_test(studies_cubesat_lens_test SOURCES cubesat_lens_test.cpp LIBS vsfix::studies
               LABEL accuracy)
vsfix_add_test(studies_parallel_trials_test SOURCES parallel_trials_test.cpp LIBS vsfix::studies LABEL unit)
vsfix_add_test(studies_hydraulic_study_test SOURCES hydraulic_study_test.cpp LIBS vsfix::studies
               LABEL integration)
vsfix_add_test(studies_passivity_study_test SOURCES passivity_study_test.cpp LIBS vsfix::studies
               LABEL unit)
vsfix_add_test(studies_board_vision_test SOURCES board_vision_test.cpp LIBS vsfix::studies
               LABEL accuracy)
vsfix_add_test(studies_taskboard_study_test SOURCES taskboard_study_test.cpp LIBS vsfix::studies
               LABEL integration)
vsfix_add_test(studies_taskboard_walls_test SOURCES taskboard_walls_test.cpp LIBS vsfix::studies
               LABEL unit)
vsfix_add_test(studies_registration_study_test SOURCES registration_study_test.cpp
               LIBS vsfix::studies LABEL accuracy)
vsfix_add_test(studies_cubesat_arbitration_test SOURCES cubesat_arbitration_test.cpp
               LIBS vsfix::studies LABEL accuracy)
vsfix_add_test(studies_apriltag_lens_test SOURCES apriltag_lens_test.cpp LIBS vsfix::studies
               LABEL accuracy)
vsfix_add_test(studies_cubesat_camera_source_test SOURCES cubesat_camera_source_test.cpp
               LIBS vsfix::studies LABEL integration)
# Starts an Xvfb of its own when DISPLAY is unset.
vsfix_add_test(studies_cubesat_display_test SOURCES cubesat_display_test.cpp
               LIBS vsfix::studies opencv_imgcodecs LABEL integration)
vsfix_add_test(studies_cubesat_calibration_test SOURCES cubesat_calibration_test.cpp
               LIBS vsfix::studies LABEL unit)
# The fixture node itself (studies' internal nodes.h).
vsfix_add_test(studies_cubesat_fixture_node_test SOURCES cubesat_fixture_node_test.cpp
               LIBS vsfix::studies LABEL unit)
target_include_directories(studies_cubesat_fixture_node_test PRIVATE
                           ${PROJECT_SOURCE_DIR}/studies/src)
# Starts an Xvfb of its own when DISPLAY is unset.
vsfix_add_test(studies_micron_display_test SOURCES micron_display_test.cpp LIBS vsfix::studies
               LABEL integration)
vsfix_add_test(studies_micron_calibration_file_test SOURCES micron_calibration_file_test.cpp
               LIBS vsfix::studies LABEL integration)
