# viewer-export/: meshes, OctoMap files, paths and the offline viewer page.
semexp_module(NAME semexp_viewer_export
  DEPS semexp_log semexp_replay semexp_sim
  PRIVATE_DEPS assimp::assimp semexp::octomap nlohmann_json::nlohmann_json)
