#pragma once
// An OctoMap tree type carrying semexp's per-voxel fields, registered with OctoMap as
// "SemexpOcTree" so octomap::AbstractOcTree::read() returns one. Node data on disk: the float
// log-odds, then red, green, blue (uint8) and min_distance (float, metres, +inf = never
// observed). Include only where OctoMap is linked (semexp::octomap). Not thread safe.

#include <octomap/OcTreeNode.h>
#include <octomap/OccupancyOcTreeBase.h>

#include <cmath>
#include <cstdint>
#include <iosfwd>
#include <memory>

#include "common/result.hpp"
#include "viewer-export/types.hpp"

namespace semexp::viewer_export {

class SemexpOcTreeNode : public octomap::OcTreeNode {
 public:
  SemexpOcTreeNode() = default;
  SemexpOcTreeNode(const SemexpOcTreeNode& rhs) = default;
  SemexpOcTreeNode& operator=(const SemexpOcTreeNode& rhs) = default;

  bool operator==(const SemexpOcTreeNode& rhs) const {
    return rhs.value == value && rhs.colour == colour && rhs.min_distance == min_distance;
  }
  void copyData(const SemexpOcTreeNode& from) {
    octomap::OcTreeNode::copyData(from);
    colour = from.colour;
    min_distance = from.min_distance;
  }

  std::istream& readData(std::istream& s);
  std::ostream& writeData(std::ostream& s) const;

  Rgb8 colour{255, 255, 255};
  float min_distance = INFINITY;
};

class SemexpOcTree : public octomap::OccupancyOcTreeBase<SemexpOcTreeNode> {
 public:
  explicit SemexpOcTree(double resolution);
  SemexpOcTree* create() const override { return new SemexpOcTree(resolution); }
  std::string getTreeType() const override { return "SemexpOcTree"; }

  // Children differing in colour or distance are not merged.
  bool isNodeCollapsible(const SemexpOcTreeNode* node) const override;

 private:
  struct Registrar {
    Registrar();
  };
  static Registrar registrar_;
};

// The map as a SemexpOcTree (inner nodes: maximum log-odds, mean colour, minimum distance of
// their children).
Result<std::unique_ptr<SemexpOcTree>> build_semexp_octree(const OccupancyMap& map);

}  // namespace semexp::viewer_export
