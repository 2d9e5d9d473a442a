# DLT, adaptive registration (LMS, Ceres), triangulation, hand-eye, ICP (PCL), B-spline fitting.
vsfix_add_module(registration PUBLIC_DEPS vsfix::core vsfix::fixtures)
