# Shared tool plumbing (options, atomic output, flat image output), then one executable per
# folder holding a main.cpp.
file(GLOB DEEPTOOLS_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/common/*.cpp)
add_library(deeptools STATIC ${DEEPTOOLS_SOURCES})
target_include_directories(deeptools PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/common)
target_link_libraries(deeptools PUBLIC deep::deep CLI11::CLI11 OpenImageIO::OpenImageIO
  nlohmann_json::nlohmann_json TBB::tbb)
target_compile_options(deeptools PRIVATE -Wall -Wextra)

file(GLOB TOOL_MAINS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*/main.cpp)
foreach(main ${TOOL_MAINS})
  get_filename_component(dir ${main} DIRECTORY)
  get_filename_component(tool ${dir} NAME)
  add_executable(${tool} ${main})
  target_link_libraries(${tool} PRIVATE deeptools)
  target_compile_options(${tool} PRIVATE -Wall -Wextra)
  install(TARGETS ${tool} RUNTIME DESTINATION bin)
endforeach()
