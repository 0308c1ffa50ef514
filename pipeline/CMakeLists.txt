# pipeline/: pure computation (mapping and planning). No file I/O, no clocks.
semexp_module(NAME semexp_pipeline
  DEPS Eigen3::Eigen
  PRIVATE_DEPS semexp::ompl yaml-cpp)
# The depth history's angle loop vectorises only when sqrt need not set errno and comparisons
# need not keep their trap order; neither changes a computed value.
set_source_files_properties(mapping/depth_history.cpp PROPERTIES
  COMPILE_OPTIONS "-fno-math-errno;-fno-trapping-math")
