# tests of the datasets module
vsfix_add_test(datasets_format_test SOURCES format_test.cpp LIBS vsfix::datasets opencv_imgcodecs LABEL unit)
vsfix_add_test(datasets_validate_test SOURCES validate_test.cpp LIBS vsfix::datasets opencv_imgcodecs LABEL unit)
# Reads ViSP's AprilTag benchmark (Debian's visp-images-data): real data made by others.
vsfix_add_test(datasets_visp_test SOURCES visp_apriltag_test.cpp LIBS vsfix::datasets opencv_imgcodecs
               LABEL realdata)
vsfix_add_test(datasets_prefetch_test SOURCES prefetch_test.cpp LIBS vsfix::datasets LABEL unit)
