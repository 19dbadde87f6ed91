# The calibration campaign as a library: below the program, above core/doe/fit/optimize.
file(GLOB PELLETCAL_CALIBRATION_SOURCES CONFIGURE_DEPENDS src/*.cpp)
add_library(pelletcal_calibration ${PELLETCAL_CALIBRATION_SOURCES})
add_library(pelletcal::calibration ALIAS pelletcal_calibration)
target_include_directories(pelletcal_calibration PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(pelletcal_calibration
  PUBLIC pelletcal_core pelletcal_doe pelletcal_fit pelletcal_optimize pelletcal_base Eigen3::Eigen
  PRIVATE $<BUILD_INTERFACE:pelletcal_warnings>)
