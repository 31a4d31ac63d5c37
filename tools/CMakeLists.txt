# Shared tool plumbing (options, atomic output, flat image input and output), then one
# executable per folder holding a main.cpp. deeprender also links the renderer and is skipped
# when the renderer is not built (DEEP_BUILD_RENDERER), exrdeepview when cpp-httplib is missing. A tool whose code is more than its
# main.cpp (deepfarm) keeps that code and its unit tests in its folder's own CMakeLists.txt.
include(GNUInstallDirs)

# The only tool code that links OpenImageIO (PNG/TIFF/JPEG output, non-EXR flat input): a module
# the tools dlopen on first use, so that EXR-only runs never load OpenImageIO's ~250 libraries.
# It sits beside the executables in the build tree and in <libdir>/libdeep when installed.
file(GLOB DEEPTOOLS_OIIO_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/common/oiio/*.cpp)
add_library(deeptools_oiio MODULE ${DEEPTOOLS_OIIO_SOURCES})
target_link_libraries(deeptools_oiio PRIVATE OpenImageIO::OpenImageIO)
target_compile_options(deeptools_oiio PRIVATE -Wall -Wextra)
set_target_properties(deeptools_oiio PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${CMAKE_RUNTIME_OUTPUT_DIRECTORY}
  CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)
install(TARGETS deeptools_oiio LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}/libdeep)
if(IS_ABSOLUTE "${CMAKE_INSTALL_LIBDIR}")
  set(DEEPTOOLS_OIIO_RELDIR "${CMAKE_INSTALL_LIBDIR}/libdeep")
else()
  file(RELATIVE_PATH DEEPTOOLS_OIIO_RELDIR /prefix/bin /prefix/${CMAKE_INSTALL_LIBDIR}/libdeep)
endif()

file(GLOB DEEPTOOLS_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/common/*.cpp)
add_library(deeptools STATIC ${DEEPTOOLS_SOURCES})
target_include_directories(deeptools PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/common)
target_link_libraries(deeptools PUBLIC deep::deep CLI11::CLI11 nlohmann_json::nlohmann_json
  TBB::tbb ${CMAKE_DL_LIBS})
target_compile_definitions(deeptools PRIVATE
  DEEPTOOLS_OIIO_MODULE_NAME="$<TARGET_FILE_NAME:deeptools_oiio>"
  DEEPTOOLS_OIIO_INSTALL_RELDIR="${DEEPTOOLS_OIIO_RELDIR}")
target_compile_options(deeptools PRIVATE -Wall -Wextra)
add_dependencies(deeptools deeptools_oiio) # every tool that can write a PNG needs it built

# exrdeepview needs cpp-httplib (Debian's libcpp-httplib-dev) and zlib; without them it is skipped.
find_package(PkgConfig QUIET)
if(PKG_CONFIG_FOUND)
  pkg_check_modules(HTTPLIB QUIET IMPORTED_TARGET cpp-httplib)
endif()
find_package(ZLIB QUIET)
find_package(Threads REQUIRED)

file(GLOB TOOL_MAINS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*/main.cpp)
foreach(main ${TOOL_MAINS})
  get_filename_component(dir ${main} DIRECTORY)
  get_filename_component(tool ${dir} NAME)
  if(tool STREQUAL "deeprender" AND NOT TARGET deeprender_core)
    continue()
  endif()
  if(tool STREQUAL "exrdeepview" AND NOT (HTTPLIB_FOUND AND ZLIB_FOUND))
    message(STATUS "exrdeepview skipped: cpp-httplib or zlib not found")
    continue()
  endif()
  add_executable(${tool} ${main})
  target_link_libraries(${tool} PRIVATE deeptools)
  if(tool STREQUAL "deeprender")
    target_link_libraries(${tool} PRIVATE deeprender_core)
  endif()
  target_compile_options(${tool} PRIVATE -Wall -Wextra)
  install(TARGETS ${tool} RUNTIME DESTINATION bin)
  if(EXISTS ${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()
