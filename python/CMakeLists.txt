# The Python module `dlsm` (python/dlsm/__init__.py over the compiled dlsm._dlsm), importable from the build
# tree (PYTHONPATH=build/<preset>/python) and installed into Python's site-packages.
pybind11_add_module(_dlsm MODULE module.cpp)
target_link_libraries(_dlsm PRIVATE dlsm::dlsm dlsm_warnings)
set_target_properties(_dlsm PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/python/dlsm)
# The pure-Python part next to it, so the build tree is a package.
configure_file(${CMAKE_CURRENT_SOURCE_DIR}/dlsm/__init__.py ${CMAKE_BINARY_DIR}/python/dlsm/__init__.py COPYONLY)

# Relative to the install prefix: Debian's Python looks in PREFIX/lib/python3.X/dist-packages for /usr/local.
set(DLSM_PYTHON_INSTALL_DIR "lib/python${Python_VERSION_MAJOR}.${Python_VERSION_MINOR}/dist-packages"
    CACHE STRING "Where `cmake --install` puts the Python package dlsm (relative: under CMAKE_INSTALL_PREFIX)")
install(TARGETS _dlsm LIBRARY DESTINATION ${DLSM_PYTHON_INSTALL_DIR}/dlsm)
install(FILES dlsm/__init__.py DESTINATION ${DLSM_PYTHON_INSTALL_DIR}/dlsm)
