# The Python module `a1slam` (pybind11), built into build/python/ so that
# PYTHONPATH=build/python imports it, and installed into the interpreter's dist-packages
# under the install prefix.
# Debian's interpreter, whose numpy and pytest are the Debian packages, unless told otherwise
# (another python3 earlier on PATH would lack them).
if(NOT DEFINED Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python3_EXECUTABLE /usr/bin/python3)
endif()
find_package(Python3 COMPONENTS Interpreter Development.Module)
set(PYBIND11_FINDPYTHON ON)
find_package(pybind11 CONFIG QUIET)
if(NOT Python3_FOUND OR NOT pybind11_FOUND)
  message(STATUS "a1slam Python module: not built (needs python3-dev and python3-pybind11)")
  return()
endif()
# NO_EXTRAS: no link-time optimisation (the core is built without it; it only slows the link).
pybind11_add_module(a1slam_python MODULE NO_EXTRAS a1slam_module.cpp)
target_link_libraries(a1slam_python PRIVATE a1slam_io fmt::fmt a1slam_warnings)
set_target_properties(a1slam_python PROPERTIES OUTPUT_NAME a1slam
  LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/python)
set(A1SLAM_PYTHON_INSTALL_DIR
  "lib/python${Python3_VERSION_MAJOR}.${Python3_VERSION_MINOR}/dist-packages" CACHE STRING
  "Where cmake --install puts the Python module, under the install prefix")
install(TARGETS a1slam_python LIBRARY DESTINATION ${A1SLAM_PYTHON_INSTALL_DIR})
set(A1SLAM_HAVE_PYTHON ON PARENT_SCOPE)
set(A1SLAM_PYTHON_EXECUTABLE ${Python3_EXECUTABLE} PARENT_SCOPE)
message(STATUS "a1slam Python module: build/python (Python ${Python3_VERSION})")
