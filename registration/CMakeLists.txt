# DLT, adaptive registration (LMS, Ceres), triangulation, ICP (PCL), B-spline fitting; rig
# calibration (intrinsics with OpenCV, hand-eye with ViSP and a Ceres refinement).
vsfix_add_module(registration
  SOURCES
    src/bspline_fit.cpp
    src/calibration.cpp
    src/calibration_file.cpp
    src/camera.cpp
    src/ceres_window_registration.cpp
    src/dlt.cpp
    src/drift_simulation.cpp
    src/icp.cpp
    src/lms_registration.cpp
    src/ceres_intrinsics_registration.cpp
    src/triangulation.cpp
    src/visp_calibration.cpp
  PUBLIC_DEPS vsfix::core vsfix::fixtures
  PRIVATE_DEPS Ceres::ceres vsfix::thirdparty::pcl vsfix::thirdparty::visp opencv_core
               opencv_calib3d)
# ViSP 3.5's headers name constructors with template-ids, which C++20 forbids: the one file that
# includes them is compiled as C++17 and sees only std types of ours (visp_calibration.h).
set_source_files_properties(src/visp_calibration.cpp PROPERTIES COMPILE_OPTIONS "-std=c++17")
# GCC 12 reports a false -Warray-bounds inside PCL's TransformationEstimationSVD (an Eigen SSE load
# of a Vector3f head), instantiated in this file only.
set_source_files_properties(src/icp.cpp PROPERTIES COMPILE_OPTIONS -Wno-array-bounds)
