add_executable(gjp gjp.cpp)
target_link_libraries(gjp PRIVATE gjp_runtime CLI11::CLI11)
