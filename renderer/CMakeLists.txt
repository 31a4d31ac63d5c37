# The toolkit's own renderer (Embree ray mode and micropolygon mode) emitting deep EXRs with
# subpixel masks: a static library (namespace render) over libdeep alone, and its tests. The
# command-line tool is tools/deeprender, so that tests, benchmarks and the tool link the same code.
find_package(embree 3 REQUIRED CONFIG)
find_package(glm REQUIRED CONFIG)
find_package(tinyobjloader REQUIRED CONFIG)
if(NOT TARGET OpenImageIO::OpenImageIO)
  find_package(OpenImageIO 2.4 REQUIRED CONFIG)
  include(${PROJECT_SOURCE_DIR}/cmake/FixImportedIncludes.cmake)
  deep_drop_missing_includes(OpenImageIO::OpenImageIO)
  deep_drop_missing_includes(OpenImageIO::OpenImageIO_Util)
endif()
if(NOT TARGET nlohmann_json::nlohmann_json)
  find_package(nlohmann_json 3 REQUIRED CONFIG)
endif()

file(GLOB RENDER_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
list(FILTER RENDER_SOURCES EXCLUDE REGEX "_test\\.cpp$")
add_library(deeprender_core STATIC ${RENDER_SOURCES})
target_include_directories(deeprender_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(deeprender_core PUBLIC deep::deep glm::glm TBB::tbb
  PRIVATE embree nlohmann_json::nlohmann_json tinyobjloader::tinyobjloader OpenImageIO::OpenImageIO)
target_compile_options(deeprender_core PRIVATE -Wall -Wextra)

if(DEEP_BUILD_TESTS)
  find_package(GTest REQUIRED)
  include(GoogleTest)
  file(GLOB RENDER_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*_test.cpp
       ${CMAKE_CURRENT_SOURCE_DIR}/test_support/*.cpp)
  add_executable(render_test ${RENDER_TESTS})
  target_include_directories(render_test PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/test_support)
  target_link_libraries(render_test PRIVATE deeprender_core embree GTest::gtest GTest::gtest_main)
  target_compile_definitions(render_test PRIVATE DEEP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  gtest_discover_tests(render_test TEST_PREFIX "render." DISCOVERY_TIMEOUT 60
                       PROPERTIES TIMEOUT 300)
endif()
