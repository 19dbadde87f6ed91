# A small outside project that uses an installed pelletcal: find_package(pelletcal) and the
# fit library (tests/cli/install_test.cpp builds and runs it against `cmake --install`).
cmake_minimum_required(VERSION 3.20)
project(pelletcal_consumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
find_package(pelletcal 0.2 REQUIRED)
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE pelletcal::fit)
