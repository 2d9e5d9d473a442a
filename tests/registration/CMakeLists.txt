# tests of the registration module
vsfix_add_test(registration_dlt_test SOURCES dlt_test.cpp LIBS vsfix::registration LABEL unit)
vsfix_add_test(registration_camera_test SOURCES camera_test.cpp LIBS vsfix::registration LABEL unit)
vsfix_add_test(registration_triangulation_test SOURCES triangulation_test.cpp
               LIBS vsfix::registration LABEL unit)
vsfix_add_test(registration_adaptive_test SOURCES adaptive_test.cpp
               LIBS vsfix::registration LABEL unit)
vsfix_add_test(registration_icp_test SOURCES icp_test.cpp LIBS vsfix::registration LABEL unit)
vsfix_add_test(registration_icp_bunny_test SOURCES icp_bunny_test.cpp
               LIBS vsfix::registration LABEL realdata)
vsfix_add_test(registration_bspline_fit_test SOURCES bspline_fit_test.cpp
               LIBS vsfix::registration LABEL unit)
vsfix_add_test(registration_bspline_fit_realdata_test SOURCES bspline_fit_realdata_test.cpp
               LIBS vsfix::registration LABEL realdata)
vsfix_add_test(registration_calibration_test SOURCES calibration_test.cpp
               LIBS vsfix::registration LABEL unit)
vsfix_add_test(registration_calibration_realdata_test SOURCES calibration_realdata_test.cpp
               LIBS vsfix::registration vsfix::perception opencv_imgcodecs LABEL realdata)
vsfix_add_test(registration_calibration_file_test SOURCES calibration_file_test.cpp
               LIBS vsfix::registration LABEL unit)
