# Benchmarks: one Google Benchmark executable per concern, plus small drivers they need.
#   bench_io         read/write throughput of libdeep's OpenEXR deep I/O against OpenEXR's own
#                    loop, OpenImageIO and the time to just decode (bench/run_io.sh runs it)
#   bench_io_memory  peak memory of one read by libdeep or a peer (not a Google Benchmark: one
#                    read a process)
if(NOT TARGET OpenImageIO::OpenImageIO)
  find_package(OpenImageIO 2.4 REQUIRED CONFIG)
  include(${PROJECT_SOURCE_DIR}/cmake/FixImportedIncludes.cmake)
  deep_drop_missing_includes(OpenImageIO::OpenImageIO)
  deep_drop_missing_includes(OpenImageIO::OpenImageIO_Util)
endif()
find_package(ZLIB REQUIRED)

add_executable(bench_io bench_io.cpp io_peers.cpp)
target_link_libraries(bench_io PRIVATE deep::deep benchmark::benchmark OpenEXR::OpenEXR
  OpenEXR::OpenEXRCore OpenImageIO::OpenImageIO TBB::tbb ZLIB::ZLIB)
target_compile_definitions(bench_io PRIVATE DEEP_SHARED_DATA="${DEEP_SHARED_DATA}")
target_compile_options(bench_io PRIVATE -Wall -Wextra)

add_executable(bench_io_memory io_memory.cpp io_peers.cpp)
target_link_libraries(bench_io_memory PRIVATE deep::deep OpenEXR::OpenEXR OpenEXR::OpenEXRCore
  OpenImageIO::OpenImageIO TBB::tbb ZLIB::ZLIB)
target_compile_options(bench_io_memory PRIVATE -Wall -Wextra)

# bench_flatten: flatten throughput beside OpenImageIO and OpenEXR, and the numeric/analytic
# trade (bench/run_flatten.sh runs it)
add_executable(bench_flatten bench_flatten.cpp flatten_inputs.cpp)
target_link_libraries(bench_flatten PRIVATE deep::deep benchmark::benchmark OpenEXR::OpenEXR
  OpenImageIO::OpenImageIO)
target_compile_definitions(bench_flatten PRIVATE DEEP_SHARED_DATA="${DEEP_SHARED_DATA}")
target_compile_options(bench_flatten PRIVATE -Wall -Wextra)
# bench_flatten_digest: bit digests of flatten() outputs, to check speed-ups change nothing
add_executable(bench_flatten_digest flatten_digest.cpp flatten_inputs.cpp)
target_link_libraries(bench_flatten_digest PRIVATE deep::deep OpenEXR::OpenEXR)
target_compile_definitions(bench_flatten_digest PRIVATE DEEP_SHARED_DATA="${DEEP_SHARED_DATA}")
target_compile_options(bench_flatten_digest PRIVATE -Wall -Wextra)
# bench_read_flatten: read + flatten of one file from C++, beside the same calls from Python
# (bench/python_overhead.py runs both)
add_executable(bench_read_flatten read_flatten_driver.cpp flatten_inputs.cpp)
target_link_libraries(bench_read_flatten PRIVATE deep::deep)
target_compile_options(bench_read_flatten PRIVATE -Wall -Wextra)
# bench_collapse: sample collapsing's size / speed / accuracy trade (bench/run_collapse.sh runs it)
add_executable(bench_collapse bench_collapse.cpp collapse_inputs.cpp)
target_link_libraries(bench_collapse PRIVATE deep::deep OpenEXR::OpenEXR)
target_compile_options(bench_collapse PRIVATE -Wall -Wextra)
# bench_collapse_scaling: the sample limit K in one pixel against its sample count (docs/collapse.md)
add_executable(bench_collapse_scaling collapse_scaling.cpp)
target_link_libraries(bench_collapse_scaling PRIVATE deep::deep)
target_compile_options(bench_collapse_scaling PRIVATE -Wall -Wextra)
# bench_overlap_pixel: one pixel of thousands of overlapping volume samples, flatten and holdout
add_executable(bench_overlap_pixel overlap_pixel.cpp flatten_inputs.cpp)
target_link_libraries(bench_overlap_pixel PRIVATE deep::deep)
target_compile_options(bench_overlap_pixel PRIVATE -Wall -Wextra)
# bench_scaling: flatten/merge/write/read time against samples per pixel and image size
add_executable(bench_scaling scaling.cpp flatten_inputs.cpp)
target_link_libraries(bench_scaling PRIVATE deep::deep TBB::tbb)
target_compile_options(bench_scaling PRIVATE -Wall -Wextra)
# bench_render: the renderer's rays/s and micropolygons/s beside Embree's own primary-ray bound
# on the same scenes (bench/run_render.sh runs it)
if(TARGET deeprender_core)
  add_executable(bench_render bench_render.cpp)
  target_link_libraries(bench_render PRIVATE deeprender_core benchmark::benchmark TBB::tbb)
  target_compile_definitions(bench_render PRIVATE DEEP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  target_compile_options(bench_render PRIVATE -Wall -Wextra)
  # bench_ao_compare: HBAO settings against ray-traced AO (bench/run_ao.sh runs it)
  add_executable(bench_ao_compare ao_compare.cpp)
  target_link_libraries(bench_ao_compare PRIVATE deeprender_core OpenImageIO::OpenImageIO)
  target_compile_options(bench_ao_compare PRIVATE -Wall -Wextra)
  # bench_volume: the volume integrator's methods, error against a converged reference and time
  # (bench/run_volume.sh runs it and writes docs/results/volumes.png, the plot of docs/volumes.md)
  if(NOT TARGET nlohmann_json::nlohmann_json)
    find_package(nlohmann_json 3 REQUIRED CONFIG)
  endif()
  add_executable(bench_volume bench_volume.cpp)
  target_link_libraries(bench_volume PRIVATE deeprender_core nlohmann_json::nlohmann_json
    OpenImageIO::OpenImageIO TBB::tbb)
  target_compile_definitions(bench_volume PRIVATE DEEP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  target_compile_options(bench_volume PRIVATE -Wall -Wextra)
endif()
# bench_transform: transform() time per million samples, one thread (quoted in docs/transform.md)
add_executable(bench_transform bench_transform.cpp)
target_link_libraries(bench_transform PRIVATE deep::deep benchmark::benchmark)
target_compile_definitions(bench_transform PRIVATE DEEP_SHARED_DATA="${DEEP_SHARED_DATA}")
target_compile_options(bench_transform PRIVATE -Wall -Wextra)
# bench_defocus: the deep defocus against the renderer's thin-lens render and a 2D depth-sliced
# defocus of the flattened image (bench/run_defocus.sh runs it)
if(TARGET deeprender_core AND TARGET deeptools)
  add_executable(bench_defocus bench_defocus.cpp defocus_baseline.cpp)
  target_link_libraries(bench_defocus PRIVATE deeprender_core deeptools TBB::tbb)
  target_compile_options(bench_defocus PRIVATE -Wall -Wextra)
endif()
# bench_work_limits: the per-pixel work limits' cost and what they save (docs/robustness.md)
add_executable(bench_work_limits work_limits.cpp flatten_inputs.cpp)
target_link_libraries(bench_work_limits PRIVATE deep::deep)
target_compile_options(bench_work_limits PRIVATE -Wall -Wextra)
# bench_stream: the generated production-size frames and OpenEXR's own flatten for
# bench/run_stream.sh (whole tools against their peers, time and peak memory)
add_executable(bench_stream stream_driver.cpp)
target_link_libraries(bench_stream PRIVATE deep::deep OpenEXR::OpenEXR)
target_compile_options(bench_stream PRIVATE -Wall -Wextra)
# bench_collapse_frame: a generated fog frame read and collapsed with the recommended preset, timed
add_executable(bench_collapse_frame collapse_frame.cpp)
target_link_libraries(bench_collapse_frame PRIVATE deep::deep)
target_compile_options(bench_collapse_frame PRIVATE -Wall -Wextra)
