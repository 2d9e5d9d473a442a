include(GoogleTest)

# Real data made by others (../shared/datasets); tests that use it skip with a message when absent.
set(VSFIX_SHARED_DATASETS "${PROJECT_SOURCE_DIR}/../shared/datasets" CACHE PATH
    "Folder of the shared real-data sets (tests skip with a message when absent)")
set(VSFIX_VISP_IMAGES "/usr/share/visp-images-data/ViSP-images" CACHE PATH
    "ViSP images data (Debian package visp-images-data)")

# vsfix_add_test(NAME SOURCES ... LIBS ... LABEL unit|integration|accuracy|realdata)
function(vsfix_add_test name)
  cmake_parse_arguments(ARG "" "LABEL" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} vsfix_test_support GTest::gtest GTest::gtest_main)
  target_compile_options(${name} PRIVATE -Wall -Wextra)
  gtest_discover_tests(${name} PROPERTIES LABELS ${ARG_LABEL} DISCOVERY_TIMEOUT 60)
endfunction()

add_library(vsfix_test_support INTERFACE)
target_include_directories(vsfix_test_support INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/support)
target_compile_definitions(vsfix_test_support INTERFACE
  VSFIX_SHARED_DATASETS="${VSFIX_SHARED_DATASETS}"
  VSFIX_VISP_IMAGES="${VSFIX_VISP_IMAGES}"
  VSFIX_TEST_TMP="${CMAKE_CURRENT_BINARY_DIR}/tmp")
target_link_libraries(vsfix_test_support INTERFACE vsfix::core GTest::gtest)

add_subdirectory(core)
add_subdirectory(datasets)
add_subdirectory(fixtures)
