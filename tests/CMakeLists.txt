# The unit tests beside the library sources (libdeep/src/*_test.cpp) and the file-level tests
# here (tests/*_test.cpp) go into two gtest binaries: deep_oiio_test holds the files that
# cross-check against OpenImageIO's API (they include <OpenImageIO/...>), deep_test the rest, so
# that its ~350 test processes do not each pay OpenImageIO's ~0.5 s of dynamic loading. Tool tests
# run the tools as processes.
include(GoogleTest)
file(GLOB ALL_UNIT_TESTS CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/libdeep/src/*_test.cpp
     ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
set(UNIT_TESTS)
set(OIIO_TESTS)
foreach(source ${ALL_UNIT_TESTS})
  file(STRINGS ${source} oiio_includes REGEX "^#include <OpenImageIO/")
  if(oiio_includes)
    list(APPEND OIIO_TESTS ${source})
  else()
    list(APPEND UNIT_TESTS ${source})
  endif()
endforeach()
file(GLOB TEST_SUPPORT CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/support/*.cpp)
add_library(deep_test_support STATIC ${TEST_SUPPORT})
target_include_directories(deep_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/support
  ${PROJECT_SOURCE_DIR}/libdeep/src)
target_link_libraries(deep_test_support PUBLIC deep::deep deeptools GTest::gtest
  nlohmann_json::nlohmann_json TBB::tbb)
target_compile_definitions(deep_test_support PUBLIC
  DEEP_SHARED_DATA="${DEEP_SHARED_DATA}"
  DEEP_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  DEEP_BIN_DIR="${CMAKE_RUNTIME_OUTPUT_DIRECTORY}")
add_executable(deep_test ${UNIT_TESTS})
target_link_libraries(deep_test PRIVATE deep_test_support GTest::gtest_main)
gtest_discover_tests(deep_test DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)
add_executable(deep_oiio_test ${OIIO_TESTS})
target_link_libraries(deep_oiio_test PRIVATE deep_test_support GTest::gtest_main
  OpenImageIO::OpenImageIO)
gtest_discover_tests(deep_oiio_test DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)

# Every tool as a process: tests/tools/test_<tool>.sh BIN_DIR SHARED_DATA SCRATCH
file(GLOB TOOL_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/tools/test_*.sh)
foreach(script ${TOOL_TESTS})
  get_filename_component(name ${script} NAME_WE)
  file(STRINGS ${script} renders REGEX "deeprender|deepfarm") # scripts that run the renderer
  if(renders AND NOT TARGET deeprender) # need it built (DEEP_BUILD_RENDERER)
    continue()
  endif()
  add_test(NAME tool.${name} COMMAND bash ${script} ${CMAKE_RUNTIME_OUTPUT_DIRECTORY}
           ${DEEP_SHARED_DATA} ${CMAKE_CURRENT_BINARY_DIR}/scratch/${name})
  set_tests_properties(tool.${name} PROPERTIES TIMEOUT 600 SKIP_RETURN_CODE 77) # 77: skipped
endforeach()

# An outside project finds the installed package and links deep::deep.
add_test(NAME package.consumer COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/consumer/run.sh
         ${CMAKE_BINARY_DIR} ${CMAKE_CURRENT_BINARY_DIR}/scratch/consumer)
set_tests_properties(package.consumer PROPERTIES TIMEOUT 600)

# Dependencies point one way (tools and bindings -> renderer -> libdeep), and the library builds
# alone with only OpenEXR, Imath and oneTBB.
find_program(DEEP_PYTHON3 NAMES python3 REQUIRED)
add_test(NAME layering.includes
         COMMAND ${DEEP_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/layering/check_includes.py ${PROJECT_SOURCE_DIR})
add_test(NAME layering.includes_self_test
         COMMAND ${DEEP_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/layering/check_includes.py --self-test)
add_test(NAME layering.library_alone
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/layering/library_alone.sh ${PROJECT_SOURCE_DIR}
                 ${CMAKE_CURRENT_BINARY_DIR}/scratch/library_alone)
set_tests_properties(layering.library_alone PROPERTIES TIMEOUT 900)

# Every relative link in the tracked Markdown resolves (docs/ guides, docs/results/ generated pages).
add_test(NAME docs.links
         COMMAND ${DEEP_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/docs/check_links.py ${PROJECT_SOURCE_DIR})
add_test(NAME docs.links_self_test
         COMMAND ${DEEP_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/docs/check_links.py --self-test)

# The trade report marks the Pareto front (bench/trades_report.py on a small raw input).
add_test(NAME bench.trades_report COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/bench/test_trades_report.sh)
set_tests_properties(bench.trades_report PROPERTIES SKIP_RETURN_CODE 77)

# The defocus report gives each fog input its own table and "times the noise" sentence
# (bench/defocus_report.py on a small raw input with the labels fog and fog_cuts).
add_test(NAME bench.defocus_report
         COMMAND ${DEEP_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/bench/defocus_report_test.py)
