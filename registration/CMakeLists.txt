# DLT, adaptive registration (LMS, Ceres), triangulation, ICP (PCL), B-spline fitting; hand-eye
# arrives with its issue.
vsfix_add_module(registration
  SOURCES
    src/bspline_fit.cpp
    src/camera.cpp
    src/ceres_window_registration.cpp
    src/dlt.cpp
    src/drift_simulation.cpp
    src/icp.cpp
    src/lms_registration.cpp
    src/triangulation.cpp
  PUBLIC_DEPS vsfix::core vsfix::fixtures
  PRIVATE_DEPS Ceres::ceres vsfix::thirdparty::pcl)
# GCC 12 reports a false -Warray-bounds inside PCL's TransformationEstimationSVD (an Eigen SSE load
# of a Vector3f head), instantiated in this file only.
set_source_files_properties(src/icp.cpp PROPERTIES COMPILE_OPTIONS -Wno-array-bounds)
