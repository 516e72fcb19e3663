# The Python module `dlsm` (python/dlsm/__init__.py over the compiled dlsm._dlsm), importable from the build
# tree (PYTHONPATH=build/<preset>/python) and installed into Python's site-packages.
pybind11_add_module(_dlsm MODULE module.cpp)
target_link_libraries(_dlsm PRIVATE dlsm::dlsm dlsm_warnings)
set_target_properties(_dlsm PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/python/dlsm)
# The pure-Python part next to it, so the build tree is a package.
configure_file(${CMAKE_CURRENT_SOURCE_DIR}/dlsm/__init__.py ${CMAKE_BINARY_DIR}/python/dlsm/__init__.py COPYONLY)

if(NOT DEFINED DLSM_PYTHON_INSTALL_DIR)
  execute_process(COMMAND ${Python_EXECUTABLE} -c "import sysconfig; print(sysconfig.get_path('platlib', vars={'platbase': '${CMAKE_INSTALL_PREFIX}', 'base': '${CMAKE_INSTALL_PREFIX}'}))"
                  OUTPUT_VARIABLE DLSM_PYTHON_INSTALL_DIR OUTPUT_STRIP_TRAILING_WHITESPACE)
endif()
install(TARGETS _dlsm LIBRARY DESTINATION ${DLSM_PYTHON_INSTALL_DIR}/dlsm)
install(FILES dlsm/__init__.py DESTINATION ${DLSM_PYTHON_INSTALL_DIR}/dlsm)
