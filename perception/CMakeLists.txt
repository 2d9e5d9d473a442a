# Images in, measurements out (OpenCV, AprilTag); triangulates and fits through registration.
vsfix_add_module(perception
  SOURCES
    src/apriltag_corners.cpp
    src/apriltag_detector.cpp
    src/apriltag_grid.cpp
    src/apriltag_pose.cpp
    src/apriltag_visp.cpp
    src/camera_source.cpp
    src/camera_source_node.cpp
    src/chessboard.cpp
    src/connector.cpp
    src/connector_tracker.cpp
    src/hsv.cpp
    src/stereo.cpp
    src/stereo_eval.cpp
    src/slide_target.cpp
    src/tip.cpp
    src/undistort.cpp
    src/vein.cpp
    src/vein_image.cpp
    src/visp_bridge.cpp
  PUBLIC_DEPS vsfix::core vsfix::fixtures vsfix::registration opencv_core
  PRIVATE_DEPS opencv_imgproc opencv_videoio opencv_calib3d opencv_ximgproc apriltag::apriltag
               vsfix::thirdparty::visp Ceres::ceres)
# ViSP 3.5's headers name constructors with template-ids (vpArray2D<Type>()), which C++20 forbids:
# the one file that includes them is compiled as C++17 and sees only std types of ours.
set_source_files_properties(src/visp_bridge.cpp PROPERTIES COMPILE_OPTIONS "-std=c++17")
