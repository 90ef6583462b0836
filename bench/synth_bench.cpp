// Synthesis (core/synth) with the shipped default model: one motion of 15 key frames at 30 fps
// output, cold (checkpoint and body loaded in the iteration, as one `imos synthesize` call does,
// minus process start-up) and warm (a loaded Synthesizer, as the Python API and the Blender
// add-on reuse it), and K samples at once. Wall time (UseRealTime). Run:
//   build/bin/imos bench --benchmark_filter=Synth --benchmark_repetitions=5
#include <benchmark/benchmark.h>

#include <filesystem>

#include "synth/synthesize.h"

namespace {

using namespace imos;

bool have_model(benchmark::State& state) {
  if (std::filesystem::exists(synth::default_model_path())) return true;
  state.SkipWithError(("no default model at " + synth::default_model_path()).c_str());
  return false;
}

synth::SynthRequest drink(int64_t seed, int samples = 1) {
  synth::SynthRequest r;
  r.intent = "drink";
  r.object = "cup";
  r.seed = seed;
  r.samples = samples;
  r.fps = 30;
  return r;
}

void BM_SynthCold(benchmark::State& state) {
  if (!have_model(state)) return;
  int64_t seed = 0;
  for (auto _ : state) {
    const synth::Synthesizer s;
    benchmark::DoNotOptimize(s.run(drink(seed++)));
  }
}
BENCHMARK(BM_SynthCold)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(5);

void BM_SynthWarm(benchmark::State& state) {
  if (!have_model(state)) return;
  static const synth::Synthesizer s;
  const int K = static_cast<int>(state.range(0));
  int64_t seed = 0;
  synth::SynthTimings t, sum;
  for (auto _ : state) {
    benchmark::DoNotOptimize(s.run(drink(seed, K), &t));
    seed += K;
    sum.seed_state += t.seed_state, sum.model += t.model, sum.output += t.output;
  }
  const double n = static_cast<double>(state.iterations());
  state.counters["initial_state_ms"] = 1e3 * sum.seed_state / n;
  state.counters["model_ms"] = 1e3 * sum.model / n;
  state.counters["resample_ms"] = 1e3 * sum.output / n;
  state.counters["motions_per_s"] = benchmark::Counter(n * K, benchmark::Counter::kIsRate);
}
BENCHMARK(BM_SynthWarm)->Arg(1)->Arg(8)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(8);

}  // namespace
