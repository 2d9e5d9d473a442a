# vsfix_add_bench(NAME SOURCES ... LIBS ...)
function(vsfix_add_bench name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} benchmark::benchmark)
  target_compile_options(${name} PRIVATE -Wall -Wextra)
endfunction()
vsfix_add_bench(bench_transform SOURCES transform_bench.cpp LIBS vsfix::core)
vsfix_add_bench(bench_graph SOURCES graph_bench.cpp LIBS vsfix::core)
vsfix_add_bench(bench_dataset SOURCES dataset_bench.cpp LIBS vsfix::datasets opencv_imgcodecs)
vsfix_add_bench(bench_fixtures SOURCES fixtures_bench.cpp LIBS vsfix::fixtures)
vsfix_add_bench(bench_registration SOURCES registration_bench.cpp LIBS vsfix::registration)
# Shared real data (../shared/datasets): the ICP benchmark skips with a message when absent.
set(VSFIX_BENCH_SHARED_DATASETS "${PROJECT_SOURCE_DIR}/../shared/datasets" CACHE PATH
    "Folder of the shared real-data sets for benchmarks")
target_compile_definitions(bench_registration PRIVATE
  VSFIX_SHARED_DATASETS="${VSFIX_BENCH_SHARED_DATASETS}")
vsfix_add_bench(bench_apriltag SOURCES apriltag_bench.cpp LIBS vsfix::perception vsfix::datasets opencv_imgcodecs)
vsfix_add_bench(bench_stereo SOURCES stereo_bench.cpp LIBS vsfix::perception opencv_imgcodecs opencv_calib3d)
