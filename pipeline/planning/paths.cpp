#include "pipeline/planning/paths.hpp"

#include <ompl/base/PlannerData.h>
#include <ompl/base/PlannerTerminationCondition.h>
#include <ompl/base/ProblemDefinition.h>
#include <ompl/base/SpaceInformation.h>
#include <ompl/base/goals/GoalStates.h>
#include <ompl/base/objectives/PathLengthOptimizationObjective.h>
#include <ompl/base/spaces/RealVectorStateSpace.h>
#include <ompl/geometric/PathGeometric.h>
#include <ompl/geometric/PathSimplifier.h>
#include <ompl/geometric/planners/rrt/InformedRRTstar.h>
#include <ompl/util/Console.h>
#include <ompl/util/RandomNumbers.h>
#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <numeric>
#include <stdexcept>
#include <string>

namespace semexp::pipeline {
namespace {

namespace ob = ompl::base;
namespace og = ompl::geometric;

// Tree vertices tried, cheapest first, for a straight connection to a goal (kSharedTree).
constexpr int kMaxConnectTries = 12;

Eigen::Vector3f to_eigen(const ob::State* s) {
  const auto* v = s->as<ob::RealVectorStateSpace::StateType>();
  return {float(v->values[0]), float(v->values[1]), float(v->values[2])};
}

void set_state(ob::State* s, const Eigen::Vector3f& p) {
  auto* v = s->as<ob::RealVectorStateSpace::StateType>();
  for (int i = 0; i < 3; ++i) v->values[i] = double(p[i]);
}

float path_length(const std::vector<Eigen::Vector3f>& v) {
  float len = 0.0f;
  for (size_t i = 1; i < v.size(); ++i) len += (v[i] - v[i - 1]).norm();
  return len;
}

// Swallows OMPL's console output for the duration of one plan_paths() call, counting the
// warnings and errors, and seeds OMPL's global generator (see paths.hpp).
class OmplSession {
 public:
  explicit OmplSession(uint32_t seed) {
    ompl::msg::useOutputHandler(&handler_);
    ompl::RNG::setSeed(seed == 0 ? 1u : seed);
    // OMPL complains on every re-seed but the first in the process; not counting that keeps
    // the statistics independent of the process's history.
    handler_.count = 0;
  }
  ~OmplSession() { ompl::msg::restorePreviousOutputHandler(); }
  OmplSession(const OmplSession&) = delete;
  OmplSession& operator=(const OmplSession&) = delete;
  uint32_t messages() const { return handler_.count; }

 private:
  struct Handler : ompl::msg::OutputHandler {
    void log(const std::string&, ompl::msg::LogLevel level, const char*, int) override {
      if (level >= ompl::msg::LOG_WARN) ++count;
    }
    uint32_t count = 0;
  } handler_;
};

// The swept sphere check of the map, and a discretised one for the last valid state.
class SegmentValidator : public ob::MotionValidator {
 public:
  SegmentValidator(ob::SpaceInformation* si, const PlanningMap& map, float radius)
      : ob::MotionValidator(si), map_(map), radius_(radius), step_(0.5f * map.resolution()) {}

  bool checkMotion(const ob::State* a, const ob::State* b) const override {
    const bool ok = map_.is_segment_free(to_eigen(a), to_eigen(b), radius_);
    ok ? ++valid_ : ++invalid_;
    return ok;
  }

  bool checkMotion(const ob::State* a, const ob::State* b,
                   std::pair<ob::State*, double>& last_valid) const override {
    const Eigen::Vector3f pa = to_eigen(a), pb = to_eigen(b);
    const float len = (pb - pa).norm();
    const int steps = std::max(1, int(std::ceil(len / step_)));
    double last = 0.0;
    for (int k = 1; k <= steps; ++k) {
      const double t = double(k) / double(steps);
      if (!map_.is_sphere_free(pa + float(t) * (pb - pa), radius_)) {
        if (last_valid.first != nullptr)
          si_->getStateSpace()->interpolate(a, b, last, last_valid.first);
        last_valid.second = last;
        ++invalid_;
        return false;
      }
      last = t;
    }
    ++valid_;
    return true;
  }

 private:
  const PlanningMap& map_;
  float radius_;
  float step_;
};

// The candidates as one OMPL goal: reached goals are recorded as the tree grows. With
// report_success false the goal never tells OMPL it is satisfied (kSharedTree, see
// PlannerConfig), so the planner keeps growing the tree towards the others. RRT* asks the goal
// about every vertex it adds, so the goal also records, for each free goal, whether a new
// vertex within the connection radius sees it along a free segment: the path that
// path_from_tree() will read. The tree stops growing once every goal is reached or connectable
// (goals that are not free never are: they keep the tree growing to the budget only when no
// free goal is left).
class CandidateGoals : public ob::GoalStates {
 public:
  struct Connect {
    const PlanningMap* map = nullptr;  // null: no connection checks (kPerCandidate)
    float radius = 0.0f;
    float connection_radius = 0.0f;
  };

  CandidateGoals(const ob::SpaceInformationPtr& si, bool report_success, Connect connect)
      : ob::GoalStates(si), report_success_(report_success), connect_(connect) {}

  void add(const Eigen::Vector3f& p, bool free) {
    ob::State* s = si_->allocState();
    set_state(s, p);
    addState(s);
    si_->freeState(s);
    points_.push_back(p);
    reached_.push_back(false);
    settled_.push_back(false);
    if (free) ++wanted_;
    free_.push_back(free);
  }

  bool isSatisfied(const ob::State* st, double* distance) const override {
    const Eigen::Vector3f p = to_eigen(st);
    double best = std::numeric_limits<double>::infinity();
    for (size_t i = 0; i < points_.size(); ++i) {
      const float d = (points_[i] - p).norm();
      if (d <= threshold_ && !reached_[i]) {
        reached_[i] = true;
        ++reached_count_;
        settle(i);
      } else if (!settled_[i] && free_[i] && connect_.map != nullptr &&
                 d <= connect_.connection_radius &&
                 connect_.map->is_segment_free(p, points_[i], connect_.radius)) {
        settle(i);
      }
      best = std::min(best, double(d));
    }
    if (distance != nullptr) *distance = best;
    return report_success_ && best <= threshold_;
  }

  // Goal bias samples cycle through the goals not reached yet.
  void sampleGoal(ob::State* st) const override {
    for (size_t k = 0; k < points_.size(); ++k) {
      const size_t i = (next_ + k) % points_.size();
      if (!reached_[i] || reached_count_ == points_.size()) {
        set_state(st, points_[i]);
        next_ = i + 1;
        return;
      }
    }
  }

  // Every goal reached, or (with connection checks) every free goal reached or connectable.
  bool done() const {
    if (reached_count_ == points_.size()) return true;
    return connect_.map != nullptr && wanted_ > 0 && settled_count_ == wanted_;
  }

 private:
  void settle(size_t i) const {
    if (settled_[i] || !free_[i]) return;
    settled_[i] = true;
    ++settled_count_;
  }

  bool report_success_;
  Connect connect_;
  std::vector<Eigen::Vector3f> points_;
  std::vector<bool> free_;
  size_t wanted_ = 0;
  mutable std::vector<bool> reached_, settled_;
  mutable size_t reached_count_ = 0, settled_count_ = 0;
  mutable size_t next_ = 0;
};

// The farthest point from `from` towards `to` reachable in a straight line (spheres at most
// resolution / 2 apart, then the map's segment check).
Eigen::Vector3f extend_toward(const PlanningMap& map, const Eigen::Vector3f& from,
                              const Eigen::Vector3f& to, float radius) {
  const float len = (to - from).norm();
  if (len < 1e-6f) return from;
  const int steps = std::max(1, int(std::ceil(len / (0.5f * map.resolution()))));
  Eigen::Vector3f last = from;
  for (int k = 1; k <= steps; ++k) {
    const Eigen::Vector3f p = from + (float(k) / float(steps)) * (to - from);
    if (!map.is_sphere_free(p, radius)) break;
    last = p;
  }
  if ((last - from).norm() < 1e-6f || !map.is_segment_free(from, last, radius)) return from;
  return last;
}

struct OmplProblem {
  ob::SpaceInformationPtr si;
  std::shared_ptr<ob::RealVectorStateSpace> space;
};

OmplProblem make_problem(const PlanningMap& map, const Eigen::AlignedBox3f& box, float radius) {
  OmplProblem p;
  p.space = std::make_shared<ob::RealVectorStateSpace>(3);
  ob::RealVectorBounds bounds(3);
  for (int i = 0; i < 3; ++i) {
    bounds.setLow(i, double(box.min()[i]));
    bounds.setHigh(i, double(std::max(box.max()[i], box.min()[i] + 1e-3f)));
  }
  p.space->setBounds(bounds);
  p.si = std::make_shared<ob::SpaceInformation>(p.space);
  const PlanningMap* m = &map;
  p.si->setStateValidityChecker(
      [m, radius](const ob::State* s) { return m->is_sphere_free(to_eigen(s), radius); });
  p.si->setMotionValidator(std::make_shared<SegmentValidator>(p.si.get(), map, radius));
  p.si->setup();
  return p;
}

// Runs one Informed RRT* solve from start towards `goals`; returns the planner (for its tree).
std::shared_ptr<og::InformedRRTstar> run_planner(
    const OmplProblem& prob, const Eigen::Vector3f& start,
    const std::vector<Eigen::Vector3f>& goals, const std::vector<bool>& goals_free,
    bool report_success, CandidateGoals::Connect connect, const PlannerConfig& config, int budget,
    ob::ProblemDefinitionPtr* pdef_out, PathStats& stats) {
  auto pdef = std::make_shared<ob::ProblemDefinition>(prob.si);
  ob::State* s = prob.si->allocState();
  set_state(s, start);
  pdef->addStartState(s);
  prob.si->freeState(s);
  auto goal = std::make_shared<CandidateGoals>(prob.si, report_success, connect);
  for (size_t i = 0; i < goals.size(); ++i) goal->add(goals[i], goals_free[i]);
  goal->setThreshold(double(config.goal_threshold));
  pdef->setGoal(goal);
  pdef->setOptimizationObjective(std::make_shared<ob::PathLengthOptimizationObjective>(prob.si));

  auto planner = std::make_shared<og::InformedRRTstar>(prob.si);
  planner->setRange(double(config.planner_range));
  planner->setGoalBias(double(config.goal_bias));
  // Rewiring over the neighbours within OMPL's shrinking RRT* radius (capped at the range)
  // rather than the k nearest: in a sparse tree spread over a house the k nearest can be
  // metres away, and checking those long segments was most of the planning time (a partly
  // explored AWS house: paths 170 ms -> 42 ms a plan, the same vertices).
  planner->setKNearest(false);
  planner->setProblemDefinition(pdef);
  planner->setup();
  // An iteration budget (the condition is evaluated once per RRT* iteration) or every goal
  // reached or connectable (see CandidateGoals); never wall-clock time.
  int checks = 0;
  const CandidateGoals* g = goal.get();
  ob::PlannerTerminationCondition ptc(
      [&checks, budget, g] { return ++checks > budget || g->done(); });
  planner->solve(ptc);
  ++stats.planner_runs;
  stats.ompl_iterations += planner->numIterations();
  if (pdef_out != nullptr) *pdef_out = pdef;
  return planner;
}

// The tree of a finished planner: positions, parents and costs to come (path length).
struct Tree {
  std::vector<Eigen::Vector3f> p;
  std::vector<int> parent;
  std::vector<float> cost;
  int root = -1;

  std::vector<Eigen::Vector3f> chain(int v) const {
    std::vector<Eigen::Vector3f> out;
    for (int k = 0; v >= 0 && k <= int(p.size()); ++k, v = parent[size_t(v)])
      out.push_back(p[size_t(v)]);
    std::reverse(out.begin(), out.end());
    return out;
  }
};

Tree read_tree(const og::InformedRRTstar& planner, const ob::SpaceInformationPtr& si,
               const Eigen::Vector3f& start) {
  ob::PlannerData pd(si);
  planner.getPlannerData(pd);
  Tree t;
  const unsigned n = pd.numVertices();
  t.p.resize(n);
  t.parent.assign(n, -1);
  t.cost.assign(n, -1.0f);
  for (unsigned i = 0; i < n; ++i) t.p[i] = to_eigen(pd.getVertex(i).getState());
  std::vector<unsigned> edges;
  for (unsigned i = 0; i < n; ++i) {
    edges.clear();
    pd.getEdges(i, edges);
    for (unsigned j : edges) t.parent[j] = int(i);
  }
  if (pd.numStartVertices() > 0) t.root = int(pd.getStartIndex(0));
  if (t.root < 0) {
    // Fall back on the vertex at the start position.
    for (unsigned i = 0; i < n; ++i)
      if ((t.p[i] - start).norm() < 1e-5f) t.root = int(i);
  }
  // Costs to come, walking up to a vertex with a known cost (iteratively: trees are deep).
  std::vector<int> stack;
  for (unsigned i = 0; i < n; ++i) {
    int v = int(i);
    stack.clear();
    while (v >= 0 && t.cost[size_t(v)] < 0 && stack.size() <= n) {
      stack.push_back(v);
      v = t.parent[size_t(v)];
    }
    float c = v >= 0 ? t.cost[size_t(v)] : 0.0f;
    for (auto it = stack.rbegin(); it != stack.rend(); ++it) {
      const int u = *it, pu = t.parent[size_t(u)];
      c = pu >= 0 ? c + (t.p[size_t(u)] - t.p[size_t(pu)]).norm() : 0.0f;
      t.cost[size_t(u)] = c;
    }
  }
  // Vertices not connected to the root cannot be used.
  for (unsigned i = 0; i < n; ++i) {
    int v = int(i);
    for (unsigned k = 0; k <= n && v >= 0 && v != t.root; ++k) v = t.parent[size_t(v)];
    if (v != t.root) t.cost[i] = std::numeric_limits<float>::infinity();
  }
  return t;
}

// The path to `goal` read from the tree: the cheapest connectable vertex, else the closest one
// extended towards the goal.
std::vector<Eigen::Vector3f> path_from_tree(const PlanningMap& map, const Tree& tree,
                                            const Eigen::Vector3f& goal, bool goal_free,
                                            const PlannerConfig& config) {
  const float R = config.robot_radius;
  if (goal_free) {
    std::vector<std::pair<float, int>> near;
    for (size_t i = 0; i < tree.p.size(); ++i) {
      if (!std::isfinite(tree.cost[i])) continue;
      const float d = (tree.p[i] - goal).norm();
      if (d <= config.connection_radius) near.emplace_back(tree.cost[i] + d, int(i));
    }
    std::sort(near.begin(), near.end());
    for (size_t k = 0; k < near.size() && k < size_t(kMaxConnectTries); ++k) {
      const int v = near[k].second;
      if (map.is_segment_free(tree.p[size_t(v)], goal, R)) {
        auto path = tree.chain(v);
        if ((path.back() - goal).norm() > 1e-6f) path.push_back(goal);
        return path;
      }
    }
  }
  int best = tree.root;
  float best_d = std::numeric_limits<float>::infinity(), best_c = 0.0f;
  for (size_t i = 0; i < tree.p.size(); ++i) {
    if (!std::isfinite(tree.cost[i])) continue;
    const float d = (tree.p[i] - goal).norm();
    if (d < best_d - 1e-6f || (d < best_d + 1e-6f && tree.cost[i] < best_c)) {
      best_d = d;
      best_c = tree.cost[i];
      best = int(i);
    }
  }
  auto path = tree.chain(best);
  const Eigen::Vector3f end = extend_toward(map, path.back(), goal, R);
  if ((end - path.back()).norm() > 1e-6f) path.push_back(end);
  return path;
}

std::vector<Eigen::Vector3f> simplify(const OmplProblem& prob,
                                      const std::vector<Eigen::Vector3f>& raw) {
  og::PathGeometric path(prob.si);
  ob::State* s = prob.si->allocState();
  for (const auto& p : raw) {
    set_state(s, p);
    path.append(s);
  }
  prob.si->freeState(s);
  og::PathSimplifier simplifier(prob.si);
  simplifier.reduceVertices(path);
  simplifier.shortcutPath(path);
  simplifier.reduceVertices(path);
  std::vector<Eigen::Vector3f> out;
  for (size_t i = 0; i < path.getStateCount(); ++i) out.push_back(to_eigen(path.getState(i)));
  // The simplifier keeps the end points; make them bit-exact.
  if (!out.empty()) {
    out.front() = raw.front();
    out.back() = raw.back();
  }
  return out;
}

void plan_with_ompl(const PlanningMap& map, const Eigen::Vector3f& start_W,
                    const std::vector<size_t>& to_plan, const std::vector<bool>& goal_free,
                    const PlannerConfig& config, const Eigen::AlignedBox3f& box,
                    std::vector<CandidatePath>& out, PathStats& stats);

}  // namespace

std::optional<Eigen::Vector3f> shift_to_free(const PlanningMap& map, const Eigen::Vector3f& p_W,
                                             const Eigen::Vector3f& toward_W, float radius,
                                             float max_shift, const Eigen::AlignedBox3f& bounds) {
  if (map.is_sphere_free(p_W, radius)) return p_W;
  const float step = map.resolution();
  // The 26 directions of a cube's neighbours, normalised, in a fixed order.
  std::vector<Eigen::Vector3f> dirs;
  for (int x = -1; x <= 1; ++x)
    for (int y = -1; y <= 1; ++y)
      for (int z = -1; z <= 1; ++z)
        if (x != 0 || y != 0 || z != 0)
          dirs.push_back(Eigen::Vector3f(float(x), float(y), float(z)).normalized());
  for (float d = step; d <= max_shift + 1e-6f; d += step) {
    std::optional<Eigen::Vector3f> best;
    float best_dist = std::numeric_limits<float>::infinity();
    for (const auto& dir : dirs) {
      const Eigen::Vector3f q = p_W + d * dir;
      if (!bounds.contains(q) || !map.is_sphere_free(q, radius)) continue;
      const float dist = (q - toward_W).norm();
      if (dist < best_dist) {
        best_dist = dist;
        best = q;
      }
    }
    if (best) return best;
  }
  return std::nullopt;
}

bool path_is_free(const PlanningMap& map, std::span<const Eigen::Vector3f> vertices, float radius) {
  if (vertices.empty()) return false;
  const float step = 0.5f * map.resolution();
  if (!map.is_sphere_free(vertices[0], radius)) return false;
  for (size_t i = 1; i < vertices.size(); ++i) {
    const Eigen::Vector3f a = vertices[i - 1], b = vertices[i];
    const int steps = std::max(1, int(std::ceil((b - a).norm() / step)));
    for (int k = 1; k <= steps; ++k)
      if (!map.is_sphere_free(a + (float(k) / float(steps)) * (b - a), radius)) return false;
  }
  return true;
}

Result<std::vector<CandidatePath>> plan_paths(const PlanningMap& map,
                                              const Eigen::Vector3f& start_W,
                                              std::span<const Eigen::Vector3f> goals_W,
                                              const PlannerConfig& config, uint32_t ompl_seed,
                                              PathStats* stats_out) {
  PathStats local;
  PathStats& stats = stats_out ? *stats_out : local;
  stats = PathStats{};
  if (!start_W.allFinite())
    return error(ErrorCode::kInvalidArgument, "plan_paths: start not finite");
  for (size_t i = 0; i < goals_W.size(); ++i)
    if (!goals_W[i].allFinite())
      return error(ErrorCode::kInvalidArgument,
                   "plan_paths: goal " + std::to_string(i) + " not finite");
  Eigen::AlignedBox3f box = map.sampling_bounds();
  if (box.isEmpty() || !box.min().allFinite() || !box.max().allFinite())
    return error(ErrorCode::kBadInput, "PlanningMap::sampling_bounds: empty or not finite");
  if (!config.sampling_bounds.isEmpty()) {
    box = box.intersection(config.sampling_bounds);
    if (box.isEmpty()) box = Eigen::AlignedBox3f(start_W, start_W);
  }
  const Eigen::AlignedBox3f sampling = box;  // where goals may be shifted to
  box.extend(start_W);
  for (const auto& g : goals_W) box.extend(g);

  const float R = config.robot_radius;
  std::vector<CandidatePath> out(goals_W.size());
  stats.start_free = map.is_sphere_free(start_W, R);
  Eigen::Vector3f from_W = start_W;  // where OMPL plans from (see plan_paths in paths.hpp)
  if (!stats.start_free) {
    const auto escape = shift_to_free(map, start_W, start_W, R, 2.0f * R, map.sampling_bounds());
    if (escape && map.is_segment_free(start_W, *escape, 0.5f * R)) {
      from_W = *escape;
      stats.start_escaped = true;
    }
  }

  // Goals: shifted to free space where needed; the trivial ones need no planner.
  std::vector<bool> goal_free(goals_W.size(), false);
  std::vector<size_t> to_plan;
  for (size_t i = 0; i < goals_W.size(); ++i) {
    CandidatePath& c = out[i];
    c.goal_W = goals_W[i];
    if ((goals_W[i] - start_W).norm() < 1e-6f) {
      c.found = true;
      c.exact = true;
      c.goal_W = start_W;
      c.vertices = {start_W};
      continue;
    }
    const auto shifted =
        shift_to_free(map, goals_W[i], start_W, R, config.max_goal_shift,
                      config.shift_within_sampling_bounds ? sampling : map.sampling_bounds());
    if (shifted) {
      goal_free[i] = true;
      if ((*shifted - goals_W[i]).norm() > 0) ++stats.goals_shifted;
      c.goal_W = *shifted;
    }
    if (stats.start_free || stats.start_escaped) to_plan.push_back(i);
  }
  if (to_plan.empty()) return out;

  OmplSession session(ompl_seed);
  try {
    box.extend(from_W);
    plan_with_ompl(map, from_W, to_plan, goal_free, config, box, out, stats);
  } catch (const std::exception& e) {
    return error(ErrorCode::kInternal, std::string("plan_paths: OMPL failed: ") + e.what());
  }
  stats.ompl_messages = session.messages();
  if (stats.start_escaped) {
    for (size_t i : to_plan) {
      CandidatePath& c = out[i];
      if (!c.found) continue;
      c.vertices.insert(c.vertices.begin(), start_W);
      c.length += (from_W - start_W).norm();
    }
  }
  return out;
}

namespace {

void plan_with_ompl(const PlanningMap& map, const Eigen::Vector3f& start_W,
                    const std::vector<size_t>& to_plan, const std::vector<bool>& goal_free,
                    const PlannerConfig& config, const Eigen::AlignedBox3f& box,
                    std::vector<CandidatePath>& out, PathStats& stats) {
  const float R = config.robot_radius;
  const OmplProblem prob = make_problem(map, box, R);
  std::vector<std::vector<Eigen::Vector3f>> raw(out.size());
  if (config.path_mode == PathMode::kSharedTree) {
    // Goals that could not be shifted to free space stay in the goal set: they cannot be
    // reached, but goal-biased samples still grow the tree towards them.
    std::vector<Eigen::Vector3f> goals;
    std::vector<bool> free;
    for (size_t i : to_plan) {
      goals.push_back(out[i].goal_W);
      free.push_back(goal_free[i]);
    }
    const CandidateGoals::Connect connect{&map, R, config.connection_radius};
    auto planner = run_planner(prob, start_W, goals, free, /*report_success=*/false, connect,
                               config, config.ompl_iterations, nullptr, stats);
    const Tree tree = read_tree(*planner, prob.si, start_W);
    stats.tree_vertices += tree.p.size();
    if (tree.root >= 0) {
      for (size_t i : to_plan)
        raw[i] = path_from_tree(map, tree, out[i].goal_W, goal_free[i], config);
    }
  } else {
    for (size_t i : to_plan) {
      ob::ProblemDefinitionPtr pdef;
      auto planner = run_planner(prob, start_W, {out[i].goal_W}, {goal_free[i]},
                                 /*report_success=*/true, CandidateGoals::Connect{}, config,
                                 config.ompl_iterations_per_candidate, &pdef, stats);
      ob::PlannerData pd(prob.si);
      planner->getPlannerData(pd);
      stats.tree_vertices += pd.numVertices();
      std::vector<Eigen::Vector3f> path;
      if (auto sol = pdef->getSolutionPath()) {
        const auto& geo = static_cast<const og::PathGeometric&>(*sol);
        for (size_t k = 0; k < geo.getStateCount(); ++k) path.push_back(to_eigen(geo.getState(k)));
      }
      if (path.empty()) path = {start_W};
      const Eigen::Vector3f end = extend_toward(map, path.back(), out[i].goal_W, R);
      if ((end - path.back()).norm() > 1e-6f) path.push_back(end);
      raw[i] = std::move(path);
    }
  }

  for (size_t i : to_plan) {
    CandidatePath& c = out[i];
    if (raw[i].empty()) continue;
    if (!path_is_free(map, raw[i], R)) {
      ++stats.recheck_failed;
      continue;
    }
    c.vertices = raw[i];
    if (config.simplify_paths && raw[i].size() > 2) {
      auto simple = simplify(prob, raw[i]);
      if (simple.size() >= 2 && path_is_free(map, simple, R)) {
        c.vertices = std::move(simple);
        ++stats.simplified;
      } else {
        ++stats.simplify_rejected;
      }
    }
    c.found = true;
    c.length = path_length(c.vertices);
    c.exact = (c.vertices.back() - c.goal_W).norm() <= config.goal_threshold;
    c.exact ? ++stats.exact : ++stats.approximate;
  }
}

}  // namespace

}  // namespace semexp::pipeline
