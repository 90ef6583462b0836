// Synthesis (core/synth) with the shipped default model: one motion of 15 key frames at 30 fps
// output, end to end (the `imos synthesize` process beside this binary, writing an .npz),
// cold (checkpoint and body loaded in the iteration, as one `imos synthesize` call does, minus
// process start-up) and warm (a loaded Synthesizer, as the Python API and the Blender add-on
// reuse it), and K samples at once. Wall time (UseRealTime). Run:
//   build/bin/imos bench --benchmark_filter=Synth --benchmark_repetitions=5
#include <benchmark/benchmark.h>
#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <climits>
#include <filesystem>
#include <string>
#include <vector>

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

std::filesystem::path self_dir() {
  char buf[PATH_MAX];
  const ssize_t n = readlink("/proc/self/exe", buf, sizeof(buf) - 1);
  return std::filesystem::path(std::string(buf, n > 0 ? n : 0)).parent_path();
}

void BM_SynthProcess(benchmark::State& state) {
  if (!have_model(state)) return;
  const std::string imos = (self_dir() / "imos").string();
  const std::string out = (std::filesystem::temp_directory_path() / ("imos_bench_" + std::to_string(getpid()) + ".npz")).string();
  int64_t seed = 0;
  for (auto _ : state) {
    std::vector<std::string> args{imos, "synthesize", "--intent", "drink", "--object", "cup",
                                  "--seed", std::to_string(seed++), "--out", out};
    std::vector<char*> argv;
    for (auto& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    posix_spawn_file_actions_t quiet;
    posix_spawn_file_actions_init(&quiet);
    posix_spawn_file_actions_addopen(&quiet, STDOUT_FILENO, "/dev/null", O_WRONLY, 0);
    pid_t pid = 0;
    int status = 0;
    const int err = posix_spawn(&pid, imos.c_str(), &quiet, nullptr, argv.data(), environ);
    posix_spawn_file_actions_destroy(&quiet);
    if (err != 0 || waitpid(pid, &status, 0) != pid || !WIFEXITED(status) || WEXITSTATUS(status) != 0) {
      state.SkipWithError(("imos synthesize failed: " + imos).c_str());
      break;
    }
  }
  std::filesystem::remove(out);
}
BENCHMARK(BM_SynthProcess)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(7);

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
