add_executable(dlsm main.cpp)
target_link_libraries(dlsm PRIVATE dlsm::dlsm CLI11::CLI11 dlsm_warnings)
target_compile_definitions(dlsm PRIVATE DLSM_SCRIPTS_DIR="${PROJECT_SOURCE_DIR}/scripts")
