# pipeline/: pure computation (mapping and planning). No file I/O, no clocks.
semexp_module(NAME semexp_pipeline
  DEPS Eigen3::Eigen
  PRIVATE_DEPS semexp::ompl yaml-cpp)
