file(GLOB PELLETCAL_BENCH_SOURCES CONFIGURE_DEPENDS *.cpp)
if(NOT TARGET pelletcal_core)
  return()
endif()
foreach(src ${PELLETCAL_BENCH_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE pelletcal_core pelletcal_warnings)
endforeach()
# dem_bench uses the public API only (core::TpaScene); the scaling benchmark builds its
# lattice block with the engine's own classes.
target_include_directories(dem_scaling_bench PRIVATE ${PROJECT_SOURCE_DIR}/core/src)
