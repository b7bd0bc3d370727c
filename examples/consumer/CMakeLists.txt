# An example consumer of an installed gjp: generates its own projector for its
# scene at build time and checks it against gjp's built-in generic variant.
#   cmake -S examples/consumer -B consumer-build -DCMAKE_PREFIX_PATH=<gjp prefix>
cmake_minimum_required(VERSION 3.22)
project(gjp_consumer LANGUAGES C CXX)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)

find_package(gjp REQUIRED)
gjp_add_projector(consumer_projector SCENE ${CMAKE_CURRENT_SOURCE_DIR}/scene.json TARGETS host)

add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE consumer_projector)
target_compile_definitions(consumer PRIVATE CONSUMER_SCENE="${CMAKE_CURRENT_SOURCE_DIR}/scene.json")
