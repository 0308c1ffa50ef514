# viewer-export/: meshes, OctoMap files, paths and the offline viewer page.
semexp_module(NAME semexp_viewer_export
  DEPS semexp_log semexp_replay semexp_sim
  PRIVATE_DEPS assimp::assimp semexp::octomap nlohmann_json::nlohmann_json
  EXCLUDE "/web/")

# The viewer page template with three.js inlined, generated at build time from web/ by node.
# three comes from the npm registry: `npm ci --prefix viewer-export/web` (package-lock.json
# pins it); the build step fails with that command in its message when node_modules is missing.
set(SEMEXP_VIEWER_WEB ${CMAKE_CURRENT_SOURCE_DIR}/web)
set(SEMEXP_VIEWER_TEMPLATE_CPP ${CMAKE_CURRENT_BINARY_DIR}/generated/viewer_page_template.cpp)
find_program(SEMEXP_NODE_EXECUTABLE NAMES node nodejs)
# Only files in the repository: a missing node_modules must reach bundle.mjs, which says how to
# install it, rather than make's "no rule to make target". A new three comes with a new lock.
set(web_deps ${SEMEXP_VIEWER_WEB}/bundle.mjs ${SEMEXP_VIEWER_WEB}/viewer.html
             ${SEMEXP_VIEWER_WEB}/viewer.js ${SEMEXP_VIEWER_WEB}/package-lock.json)
if(SEMEXP_NODE_EXECUTABLE)
  set(bundle_command ${SEMEXP_NODE_EXECUTABLE} ${SEMEXP_VIEWER_WEB}/bundle.mjs ${SEMEXP_VIEWER_WEB}
                     ${SEMEXP_VIEWER_TEMPLATE_CPP})
else()
  set(bundle_command ${CMAKE_COMMAND} -E echo
      "viewer-export: node (Node.js 18 or newer) is needed to bundle three.js into the viewer page"
      COMMAND ${CMAKE_COMMAND} -E false)
endif()
add_custom_command(OUTPUT ${SEMEXP_VIEWER_TEMPLATE_CPP}
  COMMAND ${bundle_command}
  DEPENDS ${web_deps}
  COMMENT "Bundling three.js into the viewer page template"
  VERBATIM)
target_sources(semexp_viewer_export PRIVATE ${SEMEXP_VIEWER_TEMPLATE_CPP})
