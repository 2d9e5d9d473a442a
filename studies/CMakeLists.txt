# The studies (DESIGN.md section 1): one folder per study with its scenario, graph assembly,
# protocol, metrics and report; the statistics, trial runner and plotting shared by them. Where
# sim, perception, registration, servo, fixtures and datasets meet; the command line, tests and
# benchmarks link it.
vsfix_add_module(studies
  SOURCES
    src/apriltag/eval.cpp
    src/parallel_trials.cpp
    src/plotting.cpp
    src/statistics.cpp
    src/visp_window.cpp
    src/cubesat/arbitration.cpp
    src/cubesat/display.cpp
    src/micron/display.cpp
    src/cubesat/graph.cpp
    src/cubesat/scenario.cpp
    src/cubesat/nodes.cpp
    src/cubesat/protocol.cpp
    src/cubesat/replay.cpp
    src/cubesat/split.cpp
    src/hydraulic/study.cpp
    src/hydraulic/recording.cpp
    src/micron/graph.cpp
    src/micron/protocol.cpp
    src/micron/replay.cpp
    src/micron/vision.cpp
    src/registration/drift_study.cpp
    src/taskboard/board.cpp
    src/taskboard/board_vision.cpp
    src/taskboard/passivity.cpp
    src/taskboard/study.cpp
    src/taskboard/trial.cpp
    src/taskboard/split.cpp
    src/taskboard/recording.cpp
  PUBLIC_DEPS vsfix::core vsfix::datasets vsfix::fixtures vsfix::perception vsfix::registration
              vsfix::servo vsfix::sim vsfix::cad vsfix::transport
  PRIVATE_DEPS opencv_imgproc opencv_calib3d opencv_imgcodecs apriltag::apriltag
               vsfix::thirdparty::visp)
# ViSP 3.5's headers name constructors with template-ids (vpArray2D<Type>()), which C++20 forbids:
# the live display's window (the one studies file that includes them) is compiled as C++17.
set_source_files_properties(src/visp_window.cpp PROPERTIES COMPILE_OPTIONS "-std=c++17")
target_compile_definitions(vsfix_studies PRIVATE
                           VSFIX_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                           VSFIX_SCENARIOS_DIR="${PROJECT_SOURCE_DIR}/scenarios")
