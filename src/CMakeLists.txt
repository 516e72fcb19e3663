# Joints (geometry, meshes, cutting) are a separate library so they can be built and tested alone.
add_subdirectory(dlsm/joints)

file(GLOB DLSM_LIB_SOURCES CONFIGURE_DEPENDS
  dlsm/core/*.cpp dlsm/lattice/*.cpp dlsm/model/*.cpp dlsm/physics/*.cpp dlsm/solver/*.cpp
  dlsm/io/*.cpp dlsm/run/*.cpp)
add_library(dlsm_lib ${DLSM_LIB_SOURCES})
add_library(dlsm::dlsm ALIAS dlsm_lib)
set_target_properties(dlsm_lib PROPERTIES OUTPUT_NAME dlsm)
target_include_directories(dlsm_lib PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(dlsm_lib
  PUBLIC dlsm_joints Eigen3::Eigen fmt::fmt OpenMP::OpenMP_CXX tomlplusplus::tomlplusplus
         nlohmann_json::nlohmann_json
  PRIVATE nanoflann::nanoflann hdf5::hdf5 dlsm_warnings)
