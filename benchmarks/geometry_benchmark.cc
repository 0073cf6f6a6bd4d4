// Lane geometry hot paths: exact spline evaluation, table lookups, and the projection epsilon
// (global -> lane coordinates) on a curved lane like the shipped location's (R = 1000 m, 1 km).
#include <cmath>
#include <random>
#include <vector>

#include <benchmark/benchmark.h>

#include "models/lane.h"

namespace merge {
namespace {

std::vector<Vec2> Arc(double r, double a0, double a1, double spacing) {
  const int n = static_cast<int>(std::ceil(r * std::abs(a1 - a0) / spacing)) + 1;
  std::vector<Vec2> points;
  for (int i = 0; i < n; ++i) {
    const double a = a0 + (a1 - a0) * i / (n - 1);
    points.emplace_back(r * std::cos(a), r * std::sin(a));
  }
  return points;
}

const Lane& CurvedLane() {
  static const Lane lane = Lane::FromBoundaries(0, Arc(1000.0 - 1.875, -0.5, 0.5, 15.0),
                                                Arc(1000.0 + 1.875, -0.5, 0.5, 15.0));
  return lane;
}

std::vector<Vec2> QueryPoints(const Lane& lane, int count) {
  std::mt19937_64 rng(1);
  std::uniform_real_distribution<double> p(0.0, lane.length()), d(-6.0, 6.0);
  std::vector<Vec2> points;
  for (int i = 0; i < count; ++i) points.push_back(lane.ToGlobal(p(rng), d(rng)));
  return points;
}

void BM_ProjectFullLane(benchmark::State& state) {
  const Lane& lane = CurvedLane();
  const std::vector<Vec2> points = QueryPoints(lane, 1024);
  std::size_t i = 0;
  for (auto _ : state) benchmark::DoNotOptimize(lane.Project(points[i++ & 1023]));
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_ProjectFullLane);

void BM_ProjectNearHint(benchmark::State& state) {
  const Lane& lane = CurvedLane();
  const std::vector<Vec2> points = QueryPoints(lane, 1024);
  std::vector<double> hints;
  for (const Vec2& point : points) hints.push_back(lane.Project(point).p + 3.0);
  std::size_t i = 0;
  for (auto _ : state) {
    const std::size_t k = i++ & 1023;
    benchmark::DoNotOptimize(lane.ProjectNear(points[k], hints[k]));
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_ProjectNearHint);

void BM_ToGlobalExact(benchmark::State& state) {
  const Lane& lane = CurvedLane();
  double p = 0.0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(lane.ToGlobal(p, 1.0));
    p = std::fmod(p + 7.3, lane.length());
  }
}
BENCHMARK(BM_ToGlobalExact);

void BM_ToGlobalTable(benchmark::State& state) {
  const Lane& lane = CurvedLane();
  double p = 0.0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(lane.ToGlobalFast(p, 1.0));
    p = std::fmod(p + 7.3, lane.length());
  }
}
BENCHMARK(BM_ToGlobalTable);

void BM_CurvatureWidthTable(benchmark::State& state) {
  const Lane& lane = CurvedLane();
  double p = 0.0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(lane.CurvatureFast(p) + lane.WidthFast(p));
    p = std::fmod(p + 7.3, lane.length());
  }
}
BENCHMARK(BM_CurvatureWidthTable);

}  // namespace
}  // namespace merge

BENCHMARK_MAIN();
