add_executable(dlsm main.cpp)
target_link_libraries(dlsm PRIVATE dlsm::dlsm CLI11::CLI11 dlsm_warnings)
