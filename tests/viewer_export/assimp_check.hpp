#pragma once
// Re-import of exported files with assimp, the way users' tools (Blender, MeshLab's importers)
// would read them.

#include <assimp/postprocess.h>
#include <assimp/scene.h>

#include <assimp/Importer.hpp>
#include <string>

namespace semexp::viewer_export::test {

struct Imported {
  size_t vertices = 0;
  size_t triangles = 0;
  size_t lines = 0;  // two-index faces
  size_t meshes = 0;
  bool colours = false;  // every mesh has vertex colours
};

// Reads `path` with assimp; `flags` e.g. aiProcess_JoinIdenticalVertices for OBJ (whose
// importer gives every face corner its own vertex). ADD_FAILUREs when assimp refuses it.
inline Imported import_counts(Assimp::Importer& importer, const std::string& path,
                              unsigned flags = 0) {
  Imported out;
  const aiScene* scene = importer.ReadFile(path, flags);
  if (scene == nullptr) {
    ADD_FAILURE() << "assimp cannot read " << path << ": " << importer.GetErrorString();
    return out;
  }
  out.meshes = scene->mNumMeshes;
  out.colours = scene->mNumMeshes > 0;
  for (unsigned m = 0; m < scene->mNumMeshes; ++m) {
    const aiMesh* mesh = scene->mMeshes[m];
    out.vertices += mesh->mNumVertices;
    if (!mesh->HasVertexColors(0)) out.colours = false;
    for (unsigned f = 0; f < mesh->mNumFaces; ++f) {
      if (mesh->mFaces[f].mNumIndices == 3) ++out.triangles;
      if (mesh->mFaces[f].mNumIndices == 2) ++out.lines;
    }
  }
  return out;
}

}  // namespace semexp::viewer_export::test
