include(GoogleTest)

# Test tiers, one executable each, every test carrying its tier's CTest LABEL:
#   unit          tests/<layer>/ mirrors src/dlsm/<layer>/: one part at a time (laws, lattice, joints, ...)
#   verification  tests/verification/: closed forms, energy, invariance (threads, restart)
#   example       tests/examples/: CLI runs of the bundled cases, the paper's examples reduced
#   slow          tests/slow/: the longest example runs (minutes)
#   mpi           tests/mpi/: runs under mpirun (built with DLSM_MPI)
# `ctest --preset ci` runs every tier; `ctest -L unit` (or -LE slow) picks some.
function(dlsm_test_tier name label)
  file(GLOB sources CONFIGURE_DEPENDS ${ARGN})
  add_executable(${name} ${sources})
  # hdf5: the restart tests edit checkpoints.
  target_link_libraries(${name} PRIVATE dlsm::dlsm GTest::gtest_main dlsm_warnings hdf5::hdf5)
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  if(DLSM_HDF5_PARALLEL)  # its hdf5.h includes mpi.h
    target_link_libraries(${name} PRIVATE MPI::MPI_C)
    target_compile_definitions(${name} PRIVATE OMPI_SKIP_MPICXX=1 MPICH_SKIP_MPICXX=1)
  endif()
  target_compile_definitions(${name} PRIVATE DLSM_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                                             DLSM_BINARY="$<TARGET_FILE:dlsm>")
  add_dependencies(${name} dlsm)
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS ${label} TIMEOUT 900)
endfunction()

set(d ${CMAKE_CURRENT_SOURCE_DIR})
dlsm_test_tier(dlsm_unit_tests unit ${d}/core/*.cpp ${d}/laws/*.cpp ${d}/lattice/*.cpp ${d}/joints/*.cpp
               ${d}/analysis/*.cpp ${d}/model/*.cpp ${d}/kernels/*.cpp ${d}/solver/*.cpp ${d}/io/*.cpp
               ${d}/run/*.cpp)
dlsm_test_tier(dlsm_verification_tests verification ${d}/verification/*.cpp)
dlsm_test_tier(dlsm_example_tests example ${d}/examples/*.cpp)
dlsm_test_tier(dlsm_slow_tests slow ${d}/slow/*.cpp)
# MPI (label mpi): the tests start mpirun themselves (as root, oversubscribed on CI's two cores).
if(DLSM_MPI)
  dlsm_test_tier(dlsm_mpi_tests mpi ${d}/mpi/*.cpp)
  target_compile_definitions(dlsm_mpi_tests PRIVATE DLSM_MPIEXEC="${MPIEXEC_EXECUTABLE}")
endif()

# The Python module's tests (tests/python/, pytest): label python plus their tier.
if(DLSM_PYTHON)
  function(dlsm_python_test name label file)
    add_test(NAME ${name} COMMAND ${Python_EXECUTABLE} -m pytest -q -p no:cacheprovider ${file}
             WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
    set_tests_properties(${name} PROPERTIES LABELS "python;${label}" TIMEOUT 900 ENVIRONMENT
      "PYTHONPATH=${CMAKE_BINARY_DIR}/python;PYTHONDONTWRITEBYTECODE=1;DLSM_SOURCE_DIR=${PROJECT_SOURCE_DIR};DLSM_BINARY=$<TARGET_FILE:dlsm>;DLSM_UNIT_TESTS=$<TARGET_FILE:dlsm_unit_tests>;DLSM_PYTHON_DIR=${CMAKE_BINARY_DIR}/python;MPLBACKEND=Agg")
  endfunction()
  dlsm_python_test(Python.Case unit ${d}/python/test_case.py)
  dlsm_python_test(Python.Run unit ${d}/python/test_run.py)
  dlsm_python_test(Python.Examples example ${d}/python/test_examples.py)
endif()
