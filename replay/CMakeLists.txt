# replay/: deterministic re-execution of a log, verification, map state at a time.
semexp_module(NAME semexp_replay
  DEPS semexp_log semexp_pipeline
  PRIVATE_DEPS nlohmann_json::nlohmann_json)
