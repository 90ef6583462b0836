// The procedural dataset (core/data): generating one take, checking it, making its training
// window, and a whole small dataset build (sequences/s and bytes on disk). Single-threaded
// figures per take; the build uses every core (math::parallel_for). Run:
// build/bin/imos bench --benchmark_filter=Choreo   (or imos_bench --benchmark_filter=Dataset)
#include <benchmark/benchmark.h>

#include <filesystem>
#include <string>

#include "body/body_model.h"
#include "data/choreographer.h"
#include "data/consistency.h"
#include "data/program_dataset.h"
#include "data/windows.h"

namespace {

using namespace imos;

const body::BodyModel& default_body() {
  static const body::BodyModel m = body::load_body_model(body::default_body_path());
  return m;
}

const data::Choreographer& choreographer() {
  static const data::Choreographer c(default_body());
  return c;
}

const char* kObjects[] = {"cup", "cubemedium", "apple", "phone"};
const char* kIntents[] = {"drink", "pass", "eat", "call"};

// One take (reach, grasp planning with finger closing, the held program, return), ~8-10 s of
// motion at 120 fps.
void BM_ChoreoTake(benchmark::State& state) {
  const int k = static_cast<int>(state.range(0));
  choreographer().object(kObjects[k]);  // object meshes are built once per process
  choreographer().rig("s2");
  int take = 0, frames = 0;
  for (auto _ : state) {
    const Motion m = choreographer().make({"s2", kObjects[k], kIntents[k], ++take, 0});
    frames = m.num_frames();
    benchmark::DoNotOptimize(m.poses.data());
  }
  state.SetLabel(std::string(kObjects[k]) + "/" + kIntents[k]);
  state.counters["frames"] = frames;
  state.counters["takes_per_s"] = benchmark::Counter(1, benchmark::Counter::kIsIterationInvariantRate);
}
BENCHMARK(BM_ChoreoTake)->DenseRange(0, 3)->Unit(benchmark::kMillisecond)->UseRealTime();

// The consistency checks of one take (hand-object signed distances with the Lipschitz cull,
// skinned hand and sole vertices every frame, the whole mesh every 60 frames).
void BM_ChoreoCheck(benchmark::State& state) {
  const Motion m = choreographer().make({"s2", "cup", "drink", 1, 0});
  const auto geo = choreographer().object("cup");
  const data::ConsistencyChecker checker(default_body(), m.betas);
  for (auto _ : state) {
    const data::ConsistencyReport r = checker.check(m, geo->mesh, *geo->query);
    benchmark::DoNotOptimize(r.drift_m);
  }
  state.counters["frames"] = m.num_frames();
}
BENCHMARK(BM_ChoreoCheck)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_ChoreoWindow(benchmark::State& state) {
  const Motion m = choreographer().make({"s2", "cup", "drink", 1, 0});
  for (auto _ : state) {
    const data::WindowResult w = data::make_window(m, default_body(), "s2_cup_drink_1");
    benchmark::DoNotOptimize(w.window.joints.data());
  }
}
BENCHMARK(BM_ChoreoWindow)->Unit(benchmark::kMicrosecond)->UseRealTime();

// Synthesis's initial state (core/synth, step 1) per (intent, object): the first k = 4 key
// frames of the window of a 30 fps take with the user's shape (zero betas), the subjects s2..s9
// and takes in turn as the seeds 0, 1, 2, ... pick them. Warm: the object and the rig are built
// before the loop, as a loaded Synthesizer has them. Second argument 1: make_window(choreographer,
// spec, 4), which solves the take only up to key frame 3; 0: the whole take, then its window.
const char* kSeedPairs[][2] = {{"drink", "cup"},   {"takepicture", "camera"}, {"pass", "mug"}, {"lift", "mug"},
                               {"call", "phone"},  {"eat", "apple"},          {"offhand", "camera"}};

void BM_ChoreoSeedWindow(benchmark::State& state) {
  static const data::Choreographer ch(default_body(), [] {
    data::ChoreographerOptions o;
    o.fps = 30;
    return o;
  }());
  const char* const* pair = kSeedPairs[state.range(0)];
  const bool head = state.range(1) != 0;
  data::TakeSpec spec;
  spec.intent = pair[0];
  spec.object = pair[1];
  spec.betas = Eigen::VectorXf::Zero(kNumBetas);
  ch.object(spec.object);
  ch.rig_for_betas(spec.betas);
  int seed = 0;
  for (auto _ : state) {
    spec.subject = data::subject_ids()[1 + seed % 8];
    spec.take = seed / 8 + 1;
    ++seed;
    const data::WindowResult w = head ? data::make_window(ch, spec, data::kPastFrames)
                                      : data::make_window(ch.make(spec), default_body(), data::sequence_name(spec));
    benchmark::DoNotOptimize(w.window.rot6d.data());
  }
  state.SetLabel(std::string(pair[0]) + "/" + pair[1] + (head ? " head" : " whole take"));
}
BENCHMARK(BM_ChoreoSeedWindow)->ArgsProduct({{0, 1, 2, 3, 4, 5, 6}, {0, 1}})->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(16);

// A whole build of a subset (2 subjects x 4 pairs): sequences/s over all cores and MB written.
void BM_DatasetBuild(benchmark::State& state) {
  const std::string dir = (std::filesystem::temp_directory_path() / "imos_bench_dataset").string();
  data::DatasetOptions o;
  o.out_dir = dir;
  o.subjects = {"s2", "s3"};
  o.intents = {"drink", "pass", "eat", "call"};
  o.objects = {"cup", "apple", "phone"};
  data::DatasetReport r;
  for (auto _ : state) {
    std::filesystem::remove_all(dir);
    r = data::build_dataset(default_body(), o);
  }
  state.counters["sequences"] = r.total;
  state.counters["seq_per_s"] = r.total / std::max(1e-9, r.seconds);
  state.counters["MB"] = r.bytes / 1e6;
  state.counters["MB_per_seq"] = r.bytes / 1e6 / std::max(1, r.written);
  std::filesystem::remove_all(dir);
}
BENCHMARK(BM_DatasetBuild)->Unit(benchmark::kSecond)->UseRealTime()->Iterations(1);

}  // namespace
