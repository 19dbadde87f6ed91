# pelletcal_base: the small utilities every module shares, each exactly once.
#   pelletcal/base/random.h  SplitMix64 and xoshiro256** (fixed sequences on every platform)
#   pelletcal/base/units.h   the unit table: accepted units per physical dimension, factor to SI
#   pelletcal/base/format.h  number text: shortest round trip and N significant digits
# No dependencies beyond the standard library.
add_library(pelletcal_base src/units.cpp src/format.cpp)
add_library(pelletcal::base ALIAS pelletcal_base)
target_include_directories(pelletcal_base PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(pelletcal_base PRIVATE $<BUILD_INTERFACE:pelletcal_warnings>)
