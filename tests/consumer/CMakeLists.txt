# A downstream project using the installed ShapeAtlas package (run by the `package_consumer` test).
cmake_minimum_required(VERSION 3.20)
project(atlas_consumer LANGUAGES CXX)
find_package(ShapeAtlas 0.2 REQUIRED)
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE ShapeAtlas::ShapeAtlas)
