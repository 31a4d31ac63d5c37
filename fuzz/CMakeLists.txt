# libFuzzer targets (clang only, not part of the default build or test command). Configure a
# separate build, e.g.
#   CC=clang CXX=clang++ cmake -S . -B build-fuzz -DDEEP_BUILD_FUZZERS=ON \
#     -DDEEP_SANITIZE=address,undefined -DDEEP_BUILD_TESTS=OFF -DDEEP_BUILD_TOOLS=OFF -DDEEP_BUILD_BENCH=OFF \
#     -DDEEP_BUILD_RENDERER=OFF -DDEEP_BUILD_SAMPLES=OFF
# or let scripts/run-fuzzers.sh SECONDS do it. libclang_rt.fuzzer comes with clang's runtime
# (Debian: libclang-rt-14-dev, see scripts/install-fuzz-deps.sh).
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "DEEP_BUILD_FUZZERS needs clang for libFuzzer (CC=clang CXX=clang++)")
endif()

# Coverage feedback from the library's own code; OpenEXR is the system build (uninstrumented).
target_compile_options(deep PRIVATE -fsanitize=fuzzer-no-link)

# The checks live in tests/support/fuzz_cases.cpp, shared with the gtest replaying tests/corpus/.
foreach(fuzzer fuzz_read_exr fuzz_flatten_merge)
  add_executable(${fuzzer} ${fuzzer}.cpp fuzz_support.cpp
    ${PROJECT_SOURCE_DIR}/tests/support/fuzz_cases.cpp)
  target_include_directories(${fuzzer} PRIVATE ${PROJECT_SOURCE_DIR}/tests/support)
  target_link_libraries(${fuzzer} PRIVATE deep::deep TBB::tbb)
  target_compile_options(${fuzzer} PRIVATE -fsanitize=fuzzer -Wall -Wextra)
  target_link_options(${fuzzer} PRIVATE -fsanitize=fuzzer)
endforeach()

set(DEEP_FUZZ_SECONDS 60 CACHE STRING "Seconds each fuzzer runs for the run-fuzzers target")
add_custom_target(run-fuzzers
  COMMAND ${CMAKE_COMMAND} -E env BUILD_DIR=${CMAKE_BINARY_DIR} DEEP_SHARED_DATA=${DEEP_SHARED_DATA}
          bash ${PROJECT_SOURCE_DIR}/scripts/run-fuzzers.sh ${DEEP_FUZZ_SECONDS}
  DEPENDS fuzz_read_exr fuzz_flatten_merge
  USES_TERMINAL
  COMMENT "Running each fuzzer for ${DEEP_FUZZ_SECONDS} s")
