# libFuzzer harnesses (issue 10): configured by scripts/check.sh (clang, -DVSFIX_BUILD_FUZZERS=ON
# with the sanitizers); each harness gets a seed corpus in corpus/<name>/ and runs for a bounded
# time there. fuzz/README.md says how to run one and how to keep a reproducer.
function(vsfix_add_fuzzer name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS})
  target_compile_options(${name} PRIVATE -Wall -Wextra)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
endfunction()

vsfix_add_fuzzer(fuzz_fixture_file SOURCES fixture_file_fuzz.cpp LIBS vsfix::fixtures)
vsfix_add_fuzzer(fuzz_scenario SOURCES scenario_fuzz.cpp LIBS vsfix::studies)
target_compile_definitions(fuzz_scenario PRIVATE
                           VSFIX_SCENARIOS_DIR="${PROJECT_SOURCE_DIR}/scenarios")
vsfix_add_fuzzer(fuzz_dataset SOURCES dataset_fuzz.cpp LIBS vsfix::datasets opencv_core)
vsfix_add_fuzzer(fuzz_image SOURCES image_fuzz.cpp LIBS vsfix::datasets opencv_core)
vsfix_add_fuzzer(fuzz_step SOURCES step_fuzz.cpp LIBS vsfix::cad)
