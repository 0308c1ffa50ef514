# sim/: scenes, the simulated RGB-D camera, the detector model, the MAV.
semexp_module(NAME semexp_sim
  DEPS Eigen3::Eigen
  PRIVATE_DEPS embree assimp::assimp nlohmann_json::nlohmann_json semexp::opencv)
