# The Python module `libdeep`: a package folder (python/libdeep/: __init__.py, stubs) around the
# compiled extension libdeep._libdeep (python/src/), a thin layer over the public C++ API. The
# build leaves the package in build/python/ (PYTHONPATH=build/python python3 -c "import libdeep");
# `cmake --install` puts it in <prefix>/${DEEP_PYTHON_INSTALL_DIR}.
set(DEEP_PYTHON_INSTALL_DIR
    "lib/python${Python3_VERSION_MAJOR}.${Python3_VERSION_MINOR}/site-packages"
    CACHE PATH "Where cmake --install puts the libdeep package, relative to the prefix")
set(DEEP_PYTHON_PACKAGE_DIR ${CMAKE_BINARY_DIR}/python/libdeep)

file(GLOB DEEP_PYTHON_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp
     ${CMAKE_CURRENT_SOURCE_DIR}/src/*.h)
# NO_EXTRAS: no link-time optimisation (the work is in libdeep, built without it).
pybind11_add_module(libdeep_python NO_EXTRAS ${DEEP_PYTHON_SOURCES})
target_link_libraries(libdeep_python PRIVATE deep::deep Python3::NumPy)
target_compile_options(libdeep_python PRIVATE -Wall -Wextra -Wshadow)
set_target_properties(libdeep_python PROPERTIES OUTPUT_NAME _libdeep
  LIBRARY_OUTPUT_DIRECTORY ${DEEP_PYTHON_PACKAGE_DIR})

# The pure-Python files of the package, copied beside the extension (again when they change).
file(GLOB DEEP_PYTHON_FILES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/libdeep/*)
foreach(file ${DEEP_PYTHON_FILES})
  get_filename_component(name ${file} NAME)
  configure_file(${file} ${DEEP_PYTHON_PACKAGE_DIR}/${name} COPYONLY)
endforeach()

install(TARGETS libdeep_python LIBRARY DESTINATION ${DEEP_PYTHON_INSTALL_DIR}/libdeep)
install(FILES ${DEEP_PYTHON_FILES} DESTINATION ${DEEP_PYTHON_INSTALL_DIR}/libdeep)

# pytest files, one CTest test each (python.<file>), run by Debian's interpreter against the
# package in the build tree.
if(DEEP_BUILD_TESTS)
  execute_process(COMMAND ${Python3_EXECUTABLE} -c "import pytest" RESULT_VARIABLE no_pytest
                  OUTPUT_QUIET ERROR_QUIET)
  if(no_pytest)
    message(STATUS "Python tests not registered: ${Python3_EXECUTABLE} has no pytest (python3-pytest)")
  else()
    set(env PYTHONPATH=${CMAKE_BINARY_DIR}/python PYTHONDONTWRITEBYTECODE=1
        DEEP_SHARED_DATA=${DEEP_SHARED_DATA} DEEP_SOURCE_DIR=${PROJECT_SOURCE_DIR}
        DEEP_CMAKE=${CMAKE_COMMAND} DEEP_PYTHON_BUILD_DIR=${CMAKE_CURRENT_BINARY_DIR}
        DEEP_PYTHON_INSTALL_DIR=${DEEP_PYTHON_INSTALL_DIR})
    if(DEEP_BUILD_TOOLS)
      list(APPEND env DEEP_BIN_DIR=${CMAKE_RUNTIME_OUTPUT_DIRECTORY})
    endif()
    file(GLOB DEEP_PYTHON_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/tests/test_*.py)
    foreach(test ${DEEP_PYTHON_TESTS})
      get_filename_component(name ${test} NAME_WE)
      string(REGEX REPLACE "^test_" "" name ${name})
      add_test(NAME python.${name}
               COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider ${test}
               WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/tests)
      set_tests_properties(python.${name} PROPERTIES ENVIRONMENT "${env}" TIMEOUT 600)
    endforeach()
  endif()
endif()
