# deepfarm's code apart from its command line: a static library that main.cpp links, and the unit
# tests beside its sources (*_test.cpp), registered with CTest as farm.*.
file(GLOB FARM_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
list(FILTER FARM_SOURCES EXCLUDE REGEX "(/main|_test)\\.cpp$")
add_library(deepfarm_core STATIC ${FARM_SOURCES})
target_include_directories(deepfarm_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(deepfarm_core PUBLIC deeptools PRIVATE nlohmann_json::nlohmann_json)
target_compile_options(deepfarm_core PRIVATE -Wall -Wextra)
target_link_libraries(deepfarm PRIVATE deepfarm_core)

if(DEEP_BUILD_TESTS)
  find_package(GTest REQUIRED)
  include(GoogleTest)
  file(GLOB FARM_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
  add_executable(farm_test ${FARM_TESTS})
  target_link_libraries(farm_test PRIVATE deepfarm_core GTest::gtest GTest::gtest_main)
  target_compile_options(farm_test PRIVATE -Wall -Wextra)
  gtest_discover_tests(farm_test TEST_PREFIX "farm." DISCOVERY_TIMEOUT 60
                       PROPERTIES TIMEOUT 300)
endif()
