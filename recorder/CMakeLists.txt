# recorder/: the streaming API, the simulated flight, dataset importers. It writes through
# replay/log_codec.hpp, the one definition of the log's schedule layout that replay reads back.
semexp_module(NAME semexp_recorder
  DEPS semexp_log semexp_pipeline semexp_sim semexp_replay
  PRIVATE_DEPS semexp::opencv nlohmann_json::nlohmann_json yaml-cpp)
