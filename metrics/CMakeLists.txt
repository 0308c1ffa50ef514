# metrics/: distances to ground truth, coverage, campaigns, the report.
semexp_module(NAME semexp_metrics
  DEPS semexp_log semexp_replay semexp_sim
  PRIVATE_DEPS nlohmann_json::nlohmann_json)
