include(GoogleTest)

# Real data made by others (../shared/datasets); tests that use it skip with a message when absent.
set(VSFIX_SHARED_DATASETS "${PROJECT_SOURCE_DIR}/../shared/datasets" CACHE PATH
    "Folder of the shared real-data sets (tests skip with a message when absent)")
set(VSFIX_VISP_IMAGES "/usr/share/visp-images-data/ViSP-images" CACHE PATH
    "ViSP images data (Debian package visp-images-data)")

# vsfix_add_test(NAME SOURCES ... LIBS ... LABEL unit|integration|accuracy|realdata); an executable
# whose tests read real data made by others (../shared/datasets, visp-images-data) is realdata.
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

add_subdirectory(cad)
add_subdirectory(core)
add_subdirectory(datasets)
add_subdirectory(fixtures)
add_subdirectory(registration)
add_subdirectory(sim)
add_subdirectory(servo)
add_subdirectory(studies)
add_subdirectory(transport)
add_subdirectory(perception)

# End-to-end command-line checks (exit codes, one-line errors, validate on corrupted real data).
add_test(NAME cli.end_to_end
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli/cli_test.sh $<TARGET_FILE:vsfix>
          ${CMAKE_CURRENT_BINARY_DIR}/tmp/cli ${VSFIX_VISP_IMAGES})
set_tests_properties(cli.end_to_end PROPERTIES LABELS integration)

# The vision / controller split: two processes over DDS on the loopback interface, the vision one
# killed and restarted (about 17 s of wall time: the trial runs in real time).
add_test(NAME cli.dds_split
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli/dds_split_test.sh $<TARGET_FILE:vsfix>
          ${CMAKE_CURRENT_BINARY_DIR}/tmp/dds_split)
set_tests_properties(cli.dds_split PROPERTIES LABELS integration TIMEOUT 120)
add_test(NAME cli.taskboard_split
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli/taskboard_split_test.sh $<TARGET_FILE:vsfix>
          ${CMAKE_CURRENT_BINARY_DIR}/tmp/taskboard_split)
set_tests_properties(cli.taskboard_split PROPERTIES LABELS integration TIMEOUT 180)

# The scenario key list in docs/ is the schema's own (vsfix keys STUDY --markdown).
add_test(NAME docs.scenario_keys
  COMMAND ${CMAKE_COMMAND} -DVSFIX=$<TARGET_FILE:vsfix> -DROOT=${PROJECT_SOURCE_DIR}
          -P ${CMAKE_CURRENT_SOURCE_DIR}/docs/check_scenario_keys.cmake)
set_tests_properties(docs.scenario_keys PROPERTIES LABELS unit)

# Module dependency directions of DESIGN.md section 1, checked on the sources.
add_test(NAME architecture.include_directions
  COMMAND ${CMAKE_COMMAND} -DROOT=${PROJECT_SOURCE_DIR}
          -P ${CMAKE_CURRENT_SOURCE_DIR}/architecture/check_includes.cmake)
set_tests_properties(architecture.include_directions PROPERTIES LABELS unit)

# No source runs a shell (system(), popen(), ...): child processes get argument vectors.
add_test(NAME architecture.no_shell
  COMMAND ${CMAKE_COMMAND} -DROOT=${PROJECT_SOURCE_DIR}
          -P ${CMAKE_CURRENT_SOURCE_DIR}/architecture/check_no_shell.cmake)
set_tests_properties(architecture.no_shell PROPERTIES LABELS unit)
