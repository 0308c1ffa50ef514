# sim/: scenes, the simulated RGB-D camera, the detector model, the MAV.
semexp_module(NAME semexp_sim
  DEPS Eigen3::Eigen
  PRIVATE_DEPS embree assimp::assimp nlohmann_json::nlohmann_json semexp::opencv)
# sqrt never sees a negative argument in the noise model; without errno the Box-Muller loop
# vectorises (results are unchanged: IEEE sqrt is exact either way).
target_compile_options(semexp_sim PRIVATE -fno-math-errno)
