semexp_test(NAME test_viewer_export
  LIBS semexp_viewer_export assimp::assimp semexp::octomap semexp::opencv
       nlohmann_json::nlohmann_json)
