# A project of its own that builds against an installed amfce:
#   cmake -S examples/custom_controller -B build-example -DCMAKE_PREFIX_PATH=<amfce prefix>
#   cmake --build build-example && build-example/fly_cut
cmake_minimum_required(VERSION 3.22)
project(amfce_custom_controller LANGUAGES CXX)

find_package(amfce 0.1 REQUIRED)

# The registering file is compiled into each executable: a registration in a static library
# nobody references would not be linked (docs/api.md, "Your own controller").
add_executable(fly_cut fly_cut.cpp pd_controller.cpp)
target_link_libraries(fly_cut PRIVATE amfce::amfce)

# The command line with example_pd and the `pirouette` segment type (pirouette.cpp) registered.
add_executable(amfce_pd amfce_pd.cpp pd_controller.cpp pirouette.cpp)
target_link_libraries(amfce_pd PRIVATE amfce::cli)
