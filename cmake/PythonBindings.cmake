# Decides DEEP_BUILD_PYTHON, the `import libdeep` module in python/. On by default (in a top-level
# build) when Python 3 (interpreter, headers, NumPy) and pybind11 are found; off, with a status
# message, otherwise, and off by default in sanitizer builds (the module would need the sanitizer
# runtime preloaded into the interpreter). Debian's /usr/bin/python3 is preferred: a pyenv
# python3 first on PATH usually lacks NumPy and pybind11. Nothing is looked for when the option
# is given OFF.
if(DEFINED DEEP_BUILD_PYTHON AND NOT DEEP_BUILD_PYTHON)
  message(STATUS "Python module (DEEP_BUILD_PYTHON) off")
  return()
endif()
if(NOT DEFINED Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python3_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "Python 3 interpreter for the bindings")
endif()

set(_deep_python_default OFF)
set(_deep_python_why "")
if(NOT DEEP_TOP_LEVEL)
  set(_deep_python_why "not the top-level project")
elseif(DEEP_SANITIZE)
  set(_deep_python_why "a sanitizer build (DEEP_SANITIZE=${DEEP_SANITIZE})")
endif()
find_package(Python3 QUIET COMPONENTS Interpreter Development NumPy)
if(Python3_FOUND)
  find_package(pybind11 2.6 QUIET CONFIG)
endif()
if(NOT Python3_FOUND)
  set(_deep_python_missing "Python 3 with headers and NumPy not found (python3-dev, python3-numpy)")
elseif(NOT pybind11_FOUND)
  set(_deep_python_missing "pybind11 not found (pybind11-dev)")
elseif(NOT _deep_python_why)
  set(_deep_python_default ON)
endif()
if(_deep_python_missing AND NOT _deep_python_why)
  set(_deep_python_why "${_deep_python_missing}")
endif()

option(DEEP_BUILD_PYTHON "Build the Python module (import libdeep; pybind11, NumPy)" ${_deep_python_default})
if(DEEP_BUILD_PYTHON AND _deep_python_missing)
  message(FATAL_ERROR "DEEP_BUILD_PYTHON=ON but ${_deep_python_missing}")
elseif(DEEP_BUILD_PYTHON AND DEEP_SANITIZE)
  message(FATAL_ERROR "DEEP_BUILD_PYTHON=ON is not supported in a sanitizer build")
elseif(NOT DEEP_BUILD_PYTHON)
  message(STATUS "Python module (DEEP_BUILD_PYTHON) off: ${_deep_python_why}")
else()
  message(STATUS "Python module: ${Python3_EXECUTABLE} ${Python3_VERSION}, NumPy "
                 "${Python3_NumPy_VERSION}, pybind11 ${pybind11_VERSION}")
endif()
