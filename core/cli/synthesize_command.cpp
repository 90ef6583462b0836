// imos synthesize --intent I --object O [--seed N] [--samples K] [--fps F] [--seconds S]
//                 [--betas b0,...,b9] [--model FILE] [--body FILE] [--timings] --out FILE.glb|FILE.npz
#include <sys/resource.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <sstream>

#include "cli/args.h"
#include "cli/commands.h"
#include "io/gltf_export.h"
#include "objects/object_mesh.h"
#include "synth/synthesize.h"

namespace imos::cli {

namespace {

const char* kUsage =
    "usage: imos synthesize --intent I --object O --out FILE.glb|FILE.npz\n"
    "                       [--seed N] [--samples K] [--fps F] [--seconds S] [--betas b0,...,b9]\n"
    "                       [--model FILE] [--body FILE] [--timings]\n"
    "  --seed N       sampling seed (default 0); --samples K writes FILE_s<seed>.ext for seeds N..N+K-1\n"
    "  --fps F        output frame rate (default 30)\n"
    "  --seconds S    retime the motion to S seconds (default 0: the model's own tempo)\n"
    "  --betas        the body shape, 10 comma-separated values (default zeros)\n"
    "  --model FILE   a model file of imos train (default assets/models/imos_default.npz)\n"
    "  --body FILE    an SMPL-X-format body .npz (default assets/body/imos_neutral.npz)\n"
    "  --timings      print where the time went and the peak memory\n"
    "Intents and the objects that support them: imos intents, imos objects --intent I\n";

Eigen::VectorXf parse_betas(const std::string& s) {
  std::vector<float> v;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, ',')) {
    try {
      size_t used = 0;
      v.push_back(std::stof(item, &used));
      if (used != item.size()) throw std::invalid_argument(item);
    } catch (const std::exception&) {
      throw UsageError("--betas: '" + item + "' is not a number (expected 10 comma-separated values)");
    }
  }
  if (v.size() != kNumBetas)
    throw UsageError("--betas: expected " + std::to_string(kNumBetas) + " comma-separated values, got " + std::to_string(v.size()));
  return Eigen::Map<Eigen::VectorXf>(v.data(), static_cast<Eigen::Index>(v.size()));
}

// FILE.ext for one sample; FILE_s<seed>.ext for each of several.
std::string output_path(const std::string& out, int samples, int64_t seed) {
  if (samples == 1) return out;
  const std::filesystem::path p(out);
  return (p.parent_path() / (p.stem().string() + "_s" + std::to_string(seed) + p.extension().string())).string();
}

}  // namespace

int run_synthesize(const Argv& argv) {
  const auto t0 = std::chrono::steady_clock::now();
  for (const std::string& x : argv)
    if (x == "--help" || x == "-h") {
      std::printf("%s", kUsage);
      return 0;
    }
  const Args a(argv, {"intent", "object", "seed", "samples", "fps", "seconds", "betas", "model", "body", "out"}, {"timings"});
  synth::SynthRequest rq;
  rq.intent = a.require("intent");
  rq.object = a.require("object");
  rq.seed = a.get_int("seed", 0);
  rq.samples = static_cast<int>(a.get_int("samples", 1));
  rq.fps = a.get_double("fps", 30);
  rq.seconds = a.get_double("seconds", 0);
  if (a.has("betas")) rq.betas = parse_betas(a.get("betas"));
  const std::string out = a.require("out");
  const std::string ext = std::filesystem::path(out).extension().string();
  if (ext != ".glb" && ext != ".npz") throw UsageError("--out: expected a .glb or .npz file name, got '" + out + "'");
  const std::filesystem::path dir = std::filesystem::path(out).parent_path();
  if (!dir.empty() && !std::filesystem::is_directory(dir))
    throw UsageError("--out: the directory '" + dir.string() + "' does not exist");

  const synth::Synthesizer s(a.get("model"), a.get("body"));
  const double t_load = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  synth::SynthTimings tm;
  const std::vector<Motion> motions = s.run(rq, &tm);
  const auto t3 = std::chrono::steady_clock::now();
  io::GltfExportOptions gopt;
  io::TriMesh mesh;
  if (ext == ".glb") {
    mesh = objects::object_mesh_for_export(rq.object);
    gopt.object_mesh = &mesh;
  }
  for (const Motion& m : motions) {
    const std::string path = output_path(out, rq.samples, m.seed);
    if (ext == ".glb")
      io::export_gltf(m, s.body(), path, gopt);
    else
      save_motion(m, path);
    std::printf("%s  %s %s seed %lld  %d frames at %g fps (%.2f s)\n", path.c_str(), m.intent.c_str(), m.object_name.c_str(),
                static_cast<long long>(m.seed), m.num_frames(), m.fps, (m.num_frames() - 1) / m.fps);
  }
  if (a.has("timings")) {
    const double t_write = std::chrono::duration<double>(std::chrono::steady_clock::now() - t3).count();
    const double total = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    rusage ru{};
    getrusage(RUSAGE_SELF, &ru);
    std::printf("timings: load %.3f s, initial state %.3f s, model %.3f s, resample %.3f s, write %.3f s, total %.3f s "
                "(after process start-up); peak memory %.0f MB\n",
                t_load, tm.seed_state, tm.model, tm.output, t_write, total, ru.ru_maxrss / 1024.0);
  }
  return 0;
}

}  // namespace imos::cli
