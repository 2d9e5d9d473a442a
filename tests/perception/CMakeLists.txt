# tests of the perception module
vsfix_add_test(perception_apriltag_test SOURCES apriltag_test.cpp LIBS vsfix::perception LABEL unit)
vsfix_add_test(perception_apriltag_accuracy_test SOURCES apriltag_accuracy_test.cpp
  LIBS vsfix::perception vsfix::datasets opencv_imgcodecs LABEL realdata)
vsfix_add_test(perception_stereo_test SOURCES stereo_test.cpp
               LIBS vsfix::perception opencv_imgcodecs LABEL unit)
vsfix_add_test(perception_stereo_middlebury_test SOURCES stereo_middlebury_test.cpp
               LIBS vsfix::perception opencv_imgcodecs LABEL realdata)
vsfix_add_test(perception_connector_test SOURCES connector_test.cpp
               LIBS vsfix::perception vsfix::sim vsfix::studies LABEL accuracy)
vsfix_add_test(perception_vein_test SOURCES vein_test.cpp
               LIBS vsfix::perception vsfix::sim opencv_ximgproc LABEL accuracy)
vsfix_add_test(perception_slide_target_test SOURCES slide_target_test.cpp
               LIBS vsfix::perception vsfix::sim LABEL accuracy)
vsfix_add_test(perception_camera_source_test SOURCES camera_source_test.cpp
               LIBS vsfix::perception opencv_imgcodecs opencv_imgproc opencv_videoio LABEL unit)
# Also runs `vsfix calibrate intrinsics --target apriltag` on the views it draws.
vsfix_add_test(perception_apriltag_grid_test SOURCES apriltag_grid_test.cpp
               LIBS vsfix::perception vsfix::registration vsfix_apps_commands apriltag::apriltag
                    opencv_imgproc opencv_imgcodecs opencv_calib3d LABEL accuracy)
