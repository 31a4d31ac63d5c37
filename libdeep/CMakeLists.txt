# The library: every src/*.cpp that is not a *_test.cpp.
file(GLOB DEEP_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
list(FILTER DEEP_SOURCES EXCLUDE REGEX "_test\\.cpp$")
file(GLOB DEEP_HEADERS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/include/deep/*.h)

# The version header is generated from project(VERSION), the one place the version is written.
set(DEEP_GENERATED_INCLUDE ${CMAKE_CURRENT_BINARY_DIR}/include)
configure_file(include/deep/version.h.in ${DEEP_GENERATED_INCLUDE}/deep/version.h @ONLY)
list(APPEND DEEP_HEADERS ${DEEP_GENERATED_INCLUDE}/deep/version.h)

add_library(deep ${DEEP_SOURCES} ${DEEP_HEADERS})
add_library(deep::deep ALIAS deep)
target_include_directories(deep PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<BUILD_INTERFACE:${DEEP_GENERATED_INCLUDE}>
  $<INSTALL_INTERFACE:include>)
target_link_libraries(deep PUBLIC OpenEXR::OpenEXR OpenEXR::OpenEXRCore Imath::Imath PRIVATE TBB::tbb Libdeflate::Libdeflate)
target_compile_options(deep PRIVATE -Wall -Wextra -Wshadow)
set_target_properties(deep PROPERTIES POSITION_INDEPENDENT_CODE ON EXPORT_NAME deep)

include(GNUInstallDirs)
include(CMakePackageConfigHelpers)
install(TARGETS deep EXPORT libdeepTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY include/deep DESTINATION ${CMAKE_INSTALL_INCLUDEDIR} FILES_MATCHING PATTERN "*.h")
install(FILES ${DEEP_GENERATED_INCLUDE}/deep/version.h DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/deep)
install(EXPORT libdeepTargets NAMESPACE deep:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/libdeep)
configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/libdeepConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/libdeepConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/libdeep)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/libdeepConfigVersion.cmake
  VERSION ${PROJECT_VERSION} COMPATIBILITY SameMajorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/libdeepConfig.cmake ${PROJECT_SOURCE_DIR}/cmake/FindLibdeflate.cmake
  ${CMAKE_CURRENT_BINARY_DIR}/libdeepConfigVersion.cmake
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/libdeep)
