# All third-party packages of vsfix, found in one place. Debian 12 (bookworm) package names are in
# scripts/setup.sh. Targets defined here are the only way modules reach third-party code.

find_package(Threads REQUIRED)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs videoio calib3d ximgproc)
find_package(yaml-cpp REQUIRED)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(Ceres REQUIRED)

# ViSP's config exports its libraries as variables; wrap them in one imported target.
# visual_features + vs: servo/ (vpServo on point features); gui: the live display (vpDisplayX).
find_package(VISP REQUIRED COMPONENTS core vision detection visual_features vs gui)
if(NOT TARGET vsfix_thirdparty_visp)
  add_library(vsfix_thirdparty_visp INTERFACE)
  target_include_directories(vsfix_thirdparty_visp SYSTEM INTERFACE ${VISP_INCLUDE_DIRS})
  target_link_libraries(vsfix_thirdparty_visp INTERFACE ${VISP_LIBRARIES})
  add_library(vsfix::thirdparty::visp ALIAS vsfix_thirdparty_visp)
endif()

# The AprilTag library (Debian libapriltag-dev ships a CMake config exporting apriltag::apriltag).
find_package(apriltag REQUIRED)

# Debian 12: PCL's config pulls VTK (and through it MPI) unless VTK is disabled; vsfix needs no PCL
# visualisation.
set(CMAKE_DISABLE_FIND_PACKAGE_VTK TRUE)
find_package(PCL 1.12 REQUIRED COMPONENTS common io kdtree search registration)
if(NOT TARGET vsfix_thirdparty_pcl)
  add_library(vsfix_thirdparty_pcl INTERFACE)
  target_include_directories(vsfix_thirdparty_pcl SYSTEM INTERFACE ${PCL_INCLUDE_DIRS})
  target_link_libraries(vsfix_thirdparty_pcl INTERFACE ${PCL_LIBRARIES})
  target_compile_definitions(vsfix_thirdparty_pcl INTERFACE ${PCL_DEFINITIONS})
  add_library(vsfix::thirdparty::pcl ALIAS vsfix_thirdparty_pcl)
endif()

# OpenCascade (Debian libocct-*-dev) for cad/: STEP through XDE, B-rep faces, primitives and
# booleans for the project's own task board. Its headers (no folder prefix, *.hxx) stay in cad/src.
# Debian's config checks each module's link targets as it is included, and XDE links the
# visualisation toolkits (TKService, TKV3d; libocct-visualization-dev), so the modules are listed
# in dependency order.
find_package(OpenCASCADE REQUIRED COMPONENTS FoundationClasses ModelingData ModelingAlgorithms
             Visualization ApplicationFramework DataExchange)
if(NOT TARGET vsfix_thirdparty_occt)
  add_library(vsfix_thirdparty_occt INTERFACE)
  target_include_directories(vsfix_thirdparty_occt SYSTEM INTERFACE ${OpenCASCADE_INCLUDE_DIR})
  target_link_libraries(vsfix_thirdparty_occt INTERFACE TKernel TKMath TKG3d TKBRep TKGeomBase
                        TKGeomAlgo TKTopAlgo TKPrim TKBO TKLCAF TKCAF TKXCAF TKXSBase TKSTEP
                        TKXDESTEP)
  # OCC_CATCH_SIGNALS turns a fault inside OpenCascade into a Standard_Failure only when this is
  # defined; Debian's CMake config defines it for RelWithDebInfo alone, so it is set here for all.
  target_compile_definitions(vsfix_thirdparty_occt INTERFACE OCC_CONVERT_SIGNALS)
  add_library(vsfix::thirdparty::occt ALIAS vsfix_thirdparty_occt)
endif()

# Eclipse Cyclone DDS (Debian cyclonedds-dev, C API; idlc from cyclonedds-tools) for transport/:
# graph edges carried between processes. Its CMake config brings idlc_generate().
find_package(CycloneDDS REQUIRED)
if(NOT TARGET vsfix_thirdparty_dds)
  add_library(vsfix_thirdparty_dds INTERFACE)
  target_link_libraries(vsfix_thirdparty_dds INTERFACE CycloneDDS::ddsc)
  add_library(vsfix::thirdparty::dds ALIAS vsfix_thirdparty_dds)
endif()

if(VSFIX_BUILD_TESTS)
  find_package(GTest REQUIRED)
endif()
if(VSFIX_BUILD_BENCH)
  find_package(benchmark REQUIRED)
endif()
