# metrics/: distances to ground truth, coverage, series, the report.
# CGAL (it adds -frounding-math) is confined to metrics/cgal/, a library of its own with CGAL
# as a PRIVATE dependency, so no other translation unit is compiled with CGAL's flags.
add_library(semexp_metrics_cgal STATIC ${CMAKE_CURRENT_SOURCE_DIR}/cgal/mesh_distance_cgal.cpp)
target_include_directories(semexp_metrics_cgal PUBLIC ${PROJECT_SOURCE_DIR} ${PROJECT_BINARY_DIR})
target_compile_options(semexp_metrics_cgal PRIVATE ${SEMEXP_WARNINGS})
target_link_libraries(semexp_metrics_cgal PUBLIC semexp_pipeline Threads::Threads
                                          PRIVATE CGAL::CGAL)

semexp_module(NAME semexp_metrics
  DEPS semexp_log semexp_replay semexp_sim semexp_metrics_cgal
  PRIVATE_DEPS nlohmann_json::nlohmann_json
  EXCLUDE "/metrics/cgal/")
