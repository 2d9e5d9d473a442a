# tests of the perception module
vsfix_add_test(perception_stereo_test SOURCES stereo_test.cpp
               LIBS vsfix::perception opencv_imgcodecs LABEL unit)
vsfix_add_test(perception_stereo_middlebury_test SOURCES stereo_middlebury_test.cpp
               LIBS vsfix::perception opencv_imgcodecs LABEL realdata)
