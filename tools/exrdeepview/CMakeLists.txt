# exrdeepview: the server (cpp-httplib, Debian's libcpp-httplib-dev) and its page. The tools'
# CMakeLists skips this folder when cpp-httplib is not found.
target_sources(exrdeepview PRIVATE png_encode.cpp server.cpp subpixel_curve.cpp views.cpp)
target_link_libraries(exrdeepview PRIVATE PkgConfig::HTTPLIB ZLIB::ZLIB Threads::Threads)
target_compile_definitions(exrdeepview PRIVATE
  EXRDEEPVIEW_SOURCE_PAGE_DIR="${CMAKE_CURRENT_SOURCE_DIR}/inspector")
install(DIRECTORY inspector/ DESTINATION ${CMAKE_INSTALL_DATADIR}/libdeep/inspector)
