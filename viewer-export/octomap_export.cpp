#include "viewer-export/octomap_export.hpp"

#include <octomap/ColorOcTree.h>
#include <octomap/OcTree.h>

#include <cmath>
#include <fstream>
#include <functional>
#include <string>

#include "viewer-export/semexp_octree.hpp"

namespace semexp::viewer_export {

// ---- SemexpOcTree ----

std::istream& SemexpOcTreeNode::readData(std::istream& s) {
  s.read(reinterpret_cast<char*>(&value), sizeof(value));
  s.read(reinterpret_cast<char*>(&colour.r), 1);
  s.read(reinterpret_cast<char*>(&colour.g), 1);
  s.read(reinterpret_cast<char*>(&colour.b), 1);
  s.read(reinterpret_cast<char*>(&min_distance), sizeof(min_distance));
  return s;
}

std::ostream& SemexpOcTreeNode::writeData(std::ostream& s) const {
  s.write(reinterpret_cast<const char*>(&value), sizeof(value));
  s.write(reinterpret_cast<const char*>(&colour.r), 1);
  s.write(reinterpret_cast<const char*>(&colour.g), 1);
  s.write(reinterpret_cast<const char*>(&colour.b), 1);
  s.write(reinterpret_cast<const char*>(&min_distance), sizeof(min_distance));
  return s;
}

SemexpOcTree::SemexpOcTree(double resolution)
    : octomap::OccupancyOcTreeBase<SemexpOcTreeNode>(resolution) {
  (void)&registrar_;  // keeps the registration linked in wherever the tree is used
}

bool SemexpOcTree::isNodeCollapsible(const SemexpOcTreeNode* node) const {
  if (!nodeChildExists(node, 0)) return false;
  const SemexpOcTreeNode* first = getNodeChild(node, 0);
  if (nodeHasChildren(first)) return false;
  for (unsigned i = 1; i < 8; ++i) {
    if (!nodeChildExists(node, i)) return false;
    const SemexpOcTreeNode* c = getNodeChild(node, i);
    if (nodeHasChildren(c) || !(*c == *first)) return false;
  }
  return true;
}

SemexpOcTree::Registrar::Registrar() {
  auto* prototype = new SemexpOcTree(0.1);
  prototype->clearKeyRays();
  octomap::AbstractOcTree::registerTreeType(prototype);  // OctoMap owns it from here
}

SemexpOcTree::Registrar SemexpOcTree::registrar_;

namespace {

constexpr int kTreeDepth = 16;
constexpr int kKeyOffset = 1 << 15;  // OctoMap's key of the cell at the origin

// A leaf resolved to OctoMap terms: finest-level key of its first cell and its depth.
struct LeafKey {
  octomap::OcTreeKey key;
  unsigned depth = 0;
};

Result<LeafKey> leaf_key(const OccupancyLeaf& leaf, float resolution, size_t index) {
  const std::string where = "occupancy map: leaf " + std::to_string(index);
  if (!leaf.centre.allFinite() || !std::isfinite(leaf.size) || !std::isfinite(leaf.log_odds)) {
    return error(ErrorCode::kBadInput, where + ": non-finite centre, size or log-odds");
  }
  const double ratio = double(leaf.size) / double(resolution);
  const int k = ratio >= 1.0 ? int(std::lround(std::log2(ratio))) : -1;
  if (k < 0 || k > 15 || std::abs(ratio - std::ldexp(1.0, k)) > 1e-3 * ratio) {
    return error(ErrorCode::kBadInput,
                 where + ": size " + std::to_string(leaf.size) +
                     " m is not the resolution times a power of two up to 2^15");
  }
  LeafKey out;
  out.depth = unsigned(kTreeDepth - k);
  const double size = double(resolution) * std::ldexp(1.0, k);
  for (int a = 0; a < 3; ++a) {
    const double q = double(leaf.centre[a]) / size - 0.5;
    const double cell = std::round(q);
    if (std::abs(q - cell) > 1e-3) {
      return error(ErrorCode::kBadInput, where + ": centre is not on the grid of its size");
    }
    const double first = cell * std::ldexp(1.0, k) + kKeyOffset;
    if (first < 0.0 || first + std::ldexp(1.0, k) > 65536.0) {
      return error(ErrorCode::kBadInput, where + ": outside OctoMap's key range");
    }
    out.key[a] = octomap::key_type(first);
  }
  return out;
}

// Gives access to the protected root so nodes can be created at any depth.
template <class Tree>
class TreeBuilder : public Tree {
 public:
  using Node = typename Tree::NodeType;
  explicit TreeBuilder(double resolution) : Tree(resolution) {}

  // The node at `lk`, created with its path; null if it overlaps an existing leaf.
  Node* create_leaf(const LeafKey& lk) {
    if (this->root == nullptr) {
      this->root = new Node();
      ++this->tree_size;
    }
    Node* node = this->root;
    if (lk.depth == 0) return this->nodeHasChildren(node) ? nullptr : node;
    for (unsigned d = 0; d < lk.depth; ++d) {
      const unsigned child = octomap::computeChildIdx(lk.key, int(kTreeDepth - 1 - d));
      if (this->nodeChildExists(node, child)) {
        Node* next = this->getNodeChild(node, child);
        // An existing node with no children below the target depth is a leaf: overlap.
        if (d + 1 == lk.depth || !this->nodeHasChildren(next)) return nullptr;
        node = next;
      } else {
        node = this->createNodeChild(node, child);
      }
    }
    return node;
  }

  // Maximum log-odds of the children (OctoMap's rule); `extra` merges the other fields.
  template <typename Extra>
  void update_inner(Node* node, Extra&& extra) {
    if (node == nullptr || !this->nodeHasChildren(node)) return;
    float max_value = -INFINITY;
    for (unsigned i = 0; i < 8; ++i) {
      if (!this->nodeChildExists(node, i)) continue;
      Node* c = this->getNodeChild(node, i);
      update_inner(c, extra);
      max_value = std::max(max_value, c->getLogOdds());
    }
    node->setLogOdds(max_value);
    extra(*this, node);
  }
  Node* root_node() { return this->root; }
};

template <class Tree, typename SetLeaf>
Status fill(TreeBuilder<Tree>& tree, const OccupancyMap& map, OctomapStats* stats,
            SetLeaf&& set_leaf) {
  for (size_t i = 0; i < map.leaves.size(); ++i) {
    const OccupancyLeaf& leaf = map.leaves[i];
    if (!leaf.observed) {
      if (stats) ++stats->skipped;
      continue;
    }
    Result<LeafKey> lk = leaf_key(leaf, map.resolution, i);
    if (!lk) return lk.status();
    auto* node = tree.create_leaf(*lk);
    if (node == nullptr) {
      return error(ErrorCode::kBadInput,
                   "occupancy map: leaf " + std::to_string(i) + " overlaps an earlier leaf");
    }
    node->setLogOdds(leaf.log_odds);
    set_leaf(node, leaf);
    if (stats) {
      ++stats->leaves;
      if (leaf.log_odds > 0.0f) ++stats->occupied;
    }
  }
  return Status::ok();
}

Status check_resolution(const OccupancyMap& map) {
  if (!(map.resolution > 0.0f) || !(map.resolution <= 10.0f)) {
    return error(
        ErrorCode::kInvalidArgument,
        "occupancy map: resolution must be in (0, 10] m, got " + std::to_string(map.resolution));
  }
  return Status::ok();
}

void merge_semexp(TreeBuilder<SemexpOcTree>& tree, SemexpOcTreeNode* node) {
  unsigned r = 0, g = 0, b = 0, n = 0;
  float d = INFINITY;
  for (unsigned i = 0; i < 8; ++i) {
    if (!tree.nodeChildExists(node, i)) continue;
    const SemexpOcTreeNode* c = tree.getNodeChild(node, i);
    r += c->colour.r;
    g += c->colour.g;
    b += c->colour.b;
    ++n;
    d = std::min(d, c->min_distance);
  }
  node->colour = {uint8_t(r / n), uint8_t(g / n), uint8_t(b / n)};
  node->min_distance = d;
}

Status open_and_write(const std::filesystem::path& path, const char* what,
                      const std::function<bool(std::ostream&)>& write) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  if (!out || !write(out) || !out.flush()) {
    return error(ErrorCode::kIo, path.string() + ": cannot write " + what);
  }
  return Status::ok();
}

}  // namespace

Status validate_occupancy(const OccupancyMap& map) {
  if (Status s = check_resolution(map); !s) return s;
  TreeBuilder<octomap::OcTree> tree(map.resolution);
  return fill(tree, map, nullptr, [](octomap::OcTreeNode*, const OccupancyLeaf&) {});
}

Result<std::unique_ptr<SemexpOcTree>> build_semexp_octree(const OccupancyMap& map) {
  if (Status s = check_resolution(map); !s) return s;
  auto tree = std::make_unique<TreeBuilder<SemexpOcTree>>(map.resolution);
  Status s = fill(*tree, map, nullptr, [](SemexpOcTreeNode* node, const OccupancyLeaf& leaf) {
    node->colour = leaf.colour;
    node->min_distance = leaf.min_distance;
  });
  if (!s) return s;
  tree->update_inner(tree->root_node(), merge_semexp);
  return std::unique_ptr<SemexpOcTree>(std::move(tree));
}

Result<OctomapStats> write_octomap_files(const OccupancyMap& map,
                                         const std::filesystem::path& semexp_ot,
                                         const std::filesystem::path& color_ot,
                                         const std::filesystem::path& plain_bt) {
  if (Status s = check_resolution(map); !s) return s;
  OctomapStats stats;
  {
    TreeBuilder<octomap::OcTree> tree(map.resolution);
    if (Status s = fill(tree, map, &stats, [](octomap::OcTreeNode*, const OccupancyLeaf&) {}); !s) {
      return s;
    }
    tree.update_inner(tree.root_node(), [](auto&, auto*) {});
    stats.nodes = tree.size();
    if (!plain_bt.empty()) {
      // writeBinary() turns the tree into maximum likelihood and prunes it: the file holds
      // free / occupied only, which is what .bt means.
      Status s = open_and_write(plain_bt, "binary octree",
                                [&](std::ostream& os) { return bool(tree.writeBinary(os)); });
      if (!s) return s;
    }
  }
  if (!semexp_ot.empty()) {
    Result<std::unique_ptr<SemexpOcTree>> tree = build_semexp_octree(map);
    if (!tree) return tree.status();
    Status s = open_and_write(semexp_ot, "SemexpOcTree",
                              [&](std::ostream& os) { return (*tree)->write(os); });
    if (!s) return s;
  }
  if (!color_ot.empty()) {
    TreeBuilder<octomap::ColorOcTree> tree(map.resolution);
    Status s = fill(tree, map, nullptr, [](octomap::ColorOcTreeNode* node, const OccupancyLeaf& l) {
      node->setColor(l.colour.r, l.colour.g, l.colour.b);
    });
    if (!s) return s;
    tree.update_inner(tree.root_node(), [](auto& t, octomap::ColorOcTreeNode* node) {
      (void)t;
      node->setColor(node->getAverageChildColor());
    });
    s = open_and_write(color_ot, "ColorOcTree", [&](std::ostream& os) { return tree.write(os); });
    if (!s) return s;
  }
  return stats;
}

}  // namespace semexp::viewer_export
