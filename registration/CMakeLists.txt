# DLT, adaptive registration (LMS, Ceres), triangulation, hand-eye, ICP (PCL), B-spline fitting.
vsfix_add_module(registration
  SOURCES src/bspline_fit.cpp
  PUBLIC_DEPS vsfix::core vsfix::fixtures)
