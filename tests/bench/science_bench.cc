// Google Benchmark for the science: each fit on 50 samples, one proposal, the whole static
// evaluation. Run: build/tests/bench/science_bench (see docs/benchmarks.md)
#include <benchmark/benchmark.h>

#include "science_fixtures.h"
#include "vgm/sim/evaluate.h"

namespace vgm {
namespace {

const testing::SimulatedData& Data() {
  static const testing::SimulatedData data = testing::Simulate("all", 1);
  return data;
}

void BM_Fit50(benchmark::State& state, const std::string& name) {
  const auto& data = Data();
  for (auto _ : state) {
    auto algorithm = MakeAlgorithm(name).value();
    if (!algorithm->Fit(data.dataset.nominal, data.dataset.train, {}).ok()) {
      state.SkipWithError("fit failed");
    }
    benchmark::DoNotOptimize(algorithm);
  }
}
BENCHMARK_CAPTURE(BM_Fit50, hips, std::string("hips"))->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Fit50, dhtune, std::string("dhtune"))->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Fit50, epec, std::string("epec"))->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Fit50, epec_interp, std::string("epec-interp"))->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Fit50, joint, std::string("joint"))->Unit(benchmark::kMillisecond);

void BM_Propose(benchmark::State& state, const std::string& name) {
  const auto& data = Data();
  auto algorithm = MakeAlgorithm(name).value();
  if (!algorithm->Fit(data.dataset.nominal, data.dataset.train, {}).ok()) {
    state.SkipWithError("fit failed");
    return;
  }
  size_t i = 0;
  for (auto _ : state) {
    const Sample& t = data.dataset.test[i++ % data.dataset.test.size()];
    auto proposal = algorithm->Propose(t.uv_left, t.uv_right);
    if (!proposal.ok()) state.SkipWithError("propose failed");
    benchmark::DoNotOptimize(proposal);
  }
}
BENCHMARK_CAPTURE(BM_Propose, flight, std::string("flight"))->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_Propose, hips, std::string("hips"))->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_Propose, epec, std::string("epec"))->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_Propose, dhtune, std::string("dhtune"))->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_Propose, epec_interp, std::string("epec-interp"))
    ->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_Propose, joint, std::string("joint"))->Unit(benchmark::kMicrosecond);

// `vgm evaluate`'s work: the paper's four algorithms at sizes 1, 5, 10, 25, 50.
void BM_EvaluatePaper(benchmark::State& state) {
  const auto& data = Data();
  for (auto _ : state) {
    auto e = EvaluateStatic(data.dataset, &data.dataset_truth, EvaluateOptions{});
    if (!e.ok()) state.SkipWithError("evaluate failed");
    benchmark::DoNotOptimize(e);
  }
}
BENCHMARK(BM_EvaluatePaper)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace vgm

BENCHMARK_MAIN();
