file(GLOB PELLETCAL_CORE_SOURCES CONFIGURE_DEPENDS src/*.cpp)
if(NOT PELLETCAL_CORE_SOURCES)
  message(STATUS "pelletcal_core: no sources yet, target skipped")
  return()
endif()
add_library(pelletcal_core ${PELLETCAL_CORE_SOURCES})
add_library(pelletcal::core ALIAS pelletcal_core)
# errno is never read: without it GCC emits the vector square-root instructions (simd.h, Sqrt).
target_compile_options(pelletcal_core PRIVATE -fno-math-errno)
# The engine at -O3 in the optimised builds (after the configuration's -O2, so it wins): 2 % on the
# 800-sphere pellet, the same bits (no reassociation without -ffast-math; docs/dem.md Performance).
target_compile_options(pelletcal_core PRIVATE $<$<CONFIG:RelWithDebInfo,Release>:-O3>)
target_include_directories(pelletcal_core PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}> PRIVATE src)
target_link_libraries(pelletcal_core PUBLIC Eigen3::Eigen PRIVATE pelletcal_base Threads::Threads OpenMP::OpenMP_CXX $<BUILD_INTERFACE:pelletcal_warnings>)
