# The test builds one STEP file of its own (a ball) with OpenCascade, and reads the STEP
# reproducers of fuzz/regressions/step.
vsfix_add_test(cad_test SOURCES cad_test.cpp LIBS vsfix::cad vsfix::thirdparty::occt LABEL unit)
target_compile_definitions(cad_test PRIVATE VSFIX_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
