# recorder/: the streaming API, the simulated flight, dataset importers.
semexp_module(NAME semexp_recorder
  DEPS semexp_log semexp_pipeline semexp_sim
  PRIVATE_DEPS semexp::opencv nlohmann_json::nlohmann_json yaml-cpp)
