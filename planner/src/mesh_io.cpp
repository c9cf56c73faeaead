#include <assimp/Importer.hpp>
#include <assimp/postprocess.h>
#include <assimp/scene.h>

#include <fstream>

#include "tandem/planner/assembly.h"
#include "tandem/planner/error.h"

namespace tandem::planner {

TriMesh read_mesh_file(const std::filesystem::path& file, double metres_per_unit) {
  {
    std::ifstream probe(file, std::ios::binary);
    if (!probe) throw InputError(file.string() + ": cannot open the file for reading");
    if (probe.peek() == std::ifstream::traits_type::eof())
      throw InputError(file.string() + ": the file is empty (0 bytes), expected a mesh");
  }
  Assimp::Importer importer;
  // Without JoinIdenticalVertices the OBJ importer un-indexes every face; PreTransformVertices applies the node
  // transforms of glTF/3MF scenes so every part stays in its assembled pose.
  const aiScene* scene = importer.ReadFile(
      file.string(), aiProcess_JoinIdenticalVertices | aiProcess_Triangulate | aiProcess_PreTransformVertices);
  if (!scene) throw InputError(file.string() + ": unreadable or truncated mesh file (" + importer.GetErrorString() + ")");
  TriMesh mesh;
  for (unsigned m = 0; m < scene->mNumMeshes; ++m) {
    const aiMesh* am = scene->mMeshes[m];
    const int base = static_cast<int>(mesh.vertices.size());
    for (unsigned v = 0; v < am->mNumVertices; ++v) {
      const aiVector3D& p = am->mVertices[v];
      mesh.vertices.emplace_back(Eigen::Vector3d(p.x, p.y, p.z) * metres_per_unit);
    }
    for (unsigned f = 0; f < am->mNumFaces; ++f) {
      const aiFace& face = am->mFaces[f];
      if (face.mNumIndices != 3) continue;  // points and lines carry no surface
      mesh.faces.push_back({base + static_cast<int>(face.mIndices[0]), base + static_cast<int>(face.mIndices[1]),
                            base + static_cast<int>(face.mIndices[2])});
    }
  }
  return mesh;
}

}  // namespace tandem::planner
