# Layers (ARCHITECTURE.md): core <- laws <- model <- kernels <- solver <- io <- run <- apps, with the joint
# geometry (dlsm_joints) and the analytic references (dlsm_analysis) as libraries of their own on core.
file(GLOB DLSM_CORE_SOURCES CONFIGURE_DEPENDS dlsm/core/*.cpp)
add_library(dlsm_core STATIC ${DLSM_CORE_SOURCES})
target_include_directories(dlsm_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(dlsm_core PUBLIC Eigen3::Eigen fmt::fmt OpenMP::OpenMP_CXX PRIVATE dlsm_warnings)
if(DLSM_MPI)
  target_link_libraries(dlsm_core PRIVATE MPI::MPI_C)
  set_source_files_properties(dlsm/core/ranks.cpp PROPERTIES COMPILE_DEFINITIONS DLSM_MPI)
endif()

add_subdirectory(dlsm/joints)
add_subdirectory(dlsm/analysis)

file(GLOB DLSM_LIB_SOURCES CONFIGURE_DEPENDS
  dlsm/lattice/*.cpp dlsm/model/*.cpp dlsm/kernels/*.cpp dlsm/solver/*.cpp dlsm/io/*.cpp dlsm/run/*.cpp)
add_library(dlsm_lib ${DLSM_LIB_SOURCES})
add_library(dlsm::dlsm ALIAS dlsm_lib)
set_target_properties(dlsm_lib PROPERTIES OUTPUT_NAME dlsm)
target_include_directories(dlsm_lib PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(dlsm_lib
  PUBLIC dlsm_core dlsm_joints dlsm_analysis tomlplusplus::tomlplusplus nlohmann_json::nlohmann_json hwy::hwy
  PRIVATE nanoflann::nanoflann hdf5::hdf5 dlsm_warnings)
# Parallel HDF5 (checkpoints written by every rank, io/checkpoint.cpp): its hdf5.h includes mpi.h.
if(DLSM_HDF5_PARALLEL)
  target_link_libraries(dlsm_lib PRIVATE MPI::MPI_C)
  target_compile_definitions(dlsm_lib PRIVATE OMPI_SKIP_MPICXX=1 MPICH_SKIP_MPICXX=1)
  set_source_files_properties(dlsm/io/checkpoint.cpp PROPERTIES COMPILE_DEFINITIONS DLSM_HDF5_PARALLEL)
endif()
