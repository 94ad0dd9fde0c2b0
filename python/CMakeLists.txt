# The `semfuse` Python module: _semfuse (pybind11) plus the pure-Python package around it,
# assembled in BUILD/python/semfuse so that `PYTHONPATH=BUILD/python` imports it from the build
# tree, and installed into the interpreter's dist-packages under the prefix.
find_package(Python3 REQUIRED COMPONENTS Interpreter Development.Module NumPy)
set(PYBIND11_FINDPYTHON ON)
set(Python_EXECUTABLE ${Python3_EXECUTABLE})
find_package(pybind11 2.6 CONFIG REQUIRED)

pybind11_add_module(_semfuse MODULE src/module.cpp)
target_link_libraries(_semfuse PRIVATE semfuse_learned)
target_compile_definitions(_semfuse PRIVATE SEMFUSE_VERSION="${PROJECT_VERSION}")
set(package_dir ${CMAKE_BINARY_DIR}/python/semfuse)
set_target_properties(_semfuse PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${package_dir})
foreach(f __init__.py _semfuse.pyi py.typed)
  configure_file(semfuse/${f} ${package_dir}/${f} COPYONLY)
endforeach()

# Debian's layout: PREFIX/lib/python3/dist-packages.
set(SEMFUSE_PYTHON_INSTALL_DIR lib/python3/dist-packages CACHE STRING "Where `cmake --install` puts the Python package")
install(TARGETS _semfuse LIBRARY DESTINATION ${SEMFUSE_PYTHON_INSTALL_DIR}/semfuse COMPONENT python)
install(FILES semfuse/__init__.py semfuse/_semfuse.pyi semfuse/py.typed
        DESTINATION ${SEMFUSE_PYTHON_INSTALL_DIR}/semfuse COMPONENT python)
# Installed: PREFIX/lib/python3/dist-packages/semfuse/ finds the libraries in PREFIX/lib.
set_target_properties(_semfuse PROPERTIES INSTALL_RPATH "$ORIGIN/../../..")
