#include "data/program_dataset.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <memory>
#include <mutex>
#include <set>
#include <stdexcept>

#include <nlohmann/json.hpp>

#include "data/windows.h"
#include "io/io_error.h"
#include "math/parallel_for.h"
#include "objects/catalog.h"

namespace imos::data {

namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

FigureStats stats_of(std::vector<double> v) {
  FigureStats s;
  if (v.empty()) return s;
  std::sort(v.begin(), v.end());
  s.max = v.back();
  s.p99 = v[std::min(v.size() - 1, static_cast<size_t>(std::ceil(0.99 * v.size())) - 1)];
  double sum = 0;
  for (double x : v) sum += x;
  s.mean = sum / v.size();
  return s;
}

// One take's outcome, filled by a worker.
struct Outcome {
  bool ok = false;
  std::vector<std::string> reasons;
  ConsistencyReport check;
  bool checked = false;
  Window window;
  bool has_window = false;
  std::string window_reason;
  uint64_t bytes = 0;
  double gen_s = 0, check_s = 0, write_s = 0;
};

}  // namespace

std::vector<TakeSpec> dataset_takes(const DatasetOptions& o) {
  std::vector<std::string> subjects = o.subjects.empty() ? subject_ids() : o.subjects;
  for (const auto& s : subjects) subject_profile(s);  // throws for an unknown subject
  std::vector<std::string> intents = o.intents.empty() ? objects::intent_list() : o.intents;
  for (const auto& i : intents) objects::intent_index(i);  // throws with the list
  std::vector<std::string> objs;
  if (o.objects.empty()) {
    for (const auto& info : objects::object_catalog())
      if (!info.user) objs.push_back(info.name);
  } else {
    for (const auto& n : o.objects) objs.push_back(objects::find_object(n).name);  // throws
  }
  if (o.takes < 1) throw std::invalid_argument("--takes must be at least 1, got " + std::to_string(o.takes));
  std::vector<TakeSpec> out;
  for (const auto& s : subjects)
    for (const auto& ob : objs)
      for (const auto& in : intents) {
        if (!objects::supports(ob, in)) continue;
        for (int k = 1; k <= o.takes; ++k) {
          TakeSpec t;
          t.subject = s, t.object = ob, t.intent = in, t.take = k, t.seed = o.seed;
          out.push_back(t);
        }
      }
  if (out.empty()) throw std::invalid_argument("no selected object supports the selected intents");
  return out;
}

DatasetReport build_dataset(const body::BodyModel& model, const DatasetOptions& opt) {
  const auto t_start = Clock::now();
  if (opt.out_dir.empty()) throw std::invalid_argument("the output directory is empty");
  const std::vector<TakeSpec> takes = dataset_takes(opt);
  std::error_code ec;
  for (const char* split : {"train", "val", "test"}) {
    fs::create_directories(fs::path(opt.out_dir) / split, ec);
    if (ec) throw IoError(opt.out_dir + ": cannot create directory: " + ec.message());
  }
  ChoreographerOptions co;
  co.fps = opt.fps;
  const Choreographer choreo(model, co);
  // One consistency checker per subject (its hand and sole vertex sets depend on the betas).
  std::mutex mutex;
  std::map<std::string, std::unique_ptr<ConsistencyChecker>> checkers;
  const auto checker = [&](const std::string& subject) -> const ConsistencyChecker& {
    std::lock_guard<std::mutex> lock(mutex);
    auto& c = checkers[subject];
    if (!c) c = std::make_unique<ConsistencyChecker>(model, subject_profile(subject).betas);
    return *c;
  };

  std::vector<Outcome> outcomes(takes.size());
  std::atomic<int> done{0};
  std::mutex progress_mutex;
  math::parallel_for(static_cast<int64_t>(takes.size()), [&](int64_t b, int64_t e) {
    for (int64_t i = b; i < e; ++i) {
      const TakeSpec& spec = takes[i];
      Outcome& out = outcomes[i];
      const std::string name = sequence_name(spec);
      try {
        auto t0 = Clock::now();
        const Motion m = choreo.make(spec);
        out.gen_s = seconds_since(t0);
        t0 = Clock::now();
        const auto geo = choreo.object(spec.object);
        out.check = checker(spec.subject).check(m, geo->mesh, *geo->query, opt.limits);
        out.checked = true;
        out.check_s = seconds_since(t0);
        if (!out.check.passed()) {
          out.reasons = out.check.failures;
          if (opt.keep_rejected) {
            fs::create_directories(fs::path(opt.out_dir) / "rejected", ec);
            save_motion(m, (fs::path(opt.out_dir) / "rejected" / (name + ".npz")).string());
          }
        } else {
          t0 = Clock::now();
          const std::string path = (fs::path(opt.out_dir) / split_of(spec.subject) / (name + ".npz")).string();
          save_motion(m, path);
          out.bytes = fs::file_size(path, ec);
          out.ok = true;
          if (opt.write_windows) {
            WindowResult w = make_window(m, model, name);
            out.has_window = w.ok;
            out.window_reason = w.reason;
            if (w.ok) out.window = std::move(w.window);
          }
          out.write_s = seconds_since(t0);
        }
      } catch (const std::exception& ex) {
        out.ok = false;
        out.reasons = {std::string("generation failed: ") + ex.what()};
      }
      const int d = ++done;
      if (opt.progress) {
        std::lock_guard<std::mutex> lock(progress_mutex);
        opt.progress(d, static_cast<int>(takes.size()));
      }
    }
  });

  DatasetReport rep;
  rep.total = static_cast<int>(takes.size());
  rep.threads = math::num_threads();
  std::map<std::string, std::vector<Window>> windows;
  // Figures over the written sequences (the dataset) and over every generated take.
  std::vector<double> drift, pen, skate, miny, lim, drift_all, pen_all, skate_all, miny_all, lim_all;
  for (size_t i = 0; i < takes.size(); ++i) {
    const TakeSpec& s = takes[i];
    Outcome& o = outcomes[i];
    rep.generate_seconds += o.gen_s;
    rep.check_seconds += o.check_s;
    rep.write_seconds += o.write_s;
    if (o.checked) {
      drift_all.push_back(o.check.drift_m * 1000);
      pen_all.push_back(o.check.penetration_m * 1000);
      skate_all.push_back(o.check.skating_m * 1000);
      miny_all.push_back(-o.check.min_vertex_y * 1000);  // depth below the floor (negative = above)
      lim_all.push_back(o.check.limit_excess_rad * 180 / M_PI);
      if (o.ok) {
        drift.push_back(drift_all.back());
        pen.push_back(pen_all.back());
        skate.push_back(skate_all.back());
        miny.push_back(miny_all.back());
        lim.push_back(lim_all.back());
      }
    }
    if (!o.ok) {
      rep.rejected.push_back({sequence_name(s), o.reasons});
      continue;
    }
    ++rep.written;
    rep.bytes += o.bytes;
    ++rep.per_split[split_of(s.subject)];
    ++rep.per_intent[s.intent];
    ++rep.per_object[s.object];
    if (opt.write_windows) {
      if (o.has_window) windows[split_of(s.subject)].push_back(std::move(o.window));
      else rep.windowless.push_back({sequence_name(s), {o.window_reason}});
    }
  }
  rep.consistency["drift_mm"] = stats_of(drift);
  rep.consistency["penetration_mm"] = stats_of(pen);
  rep.consistency["skating_mm"] = stats_of(skate);
  rep.consistency["floor_depth_mm"] = stats_of(miny);
  rep.consistency["limit_excess_deg"] = stats_of(lim);
  rep.consistency_generated["drift_mm"] = stats_of(drift_all);
  rep.consistency_generated["penetration_mm"] = stats_of(pen_all);
  rep.consistency_generated["skating_mm"] = stats_of(skate_all);
  rep.consistency_generated["floor_depth_mm"] = stats_of(miny_all);
  rep.consistency_generated["limit_excess_deg"] = stats_of(lim_all);
  if (opt.write_windows) {
    for (const char* split : {"train", "val", "test"}) {
      auto& w = windows[split];
      std::sort(w.begin(), w.end(), [](const Window& a, const Window& b) { return a.sequence < b.sequence; });
      const std::string path = (fs::path(opt.out_dir) / (std::string("windows_") + split + ".npz")).string();
      save_windows(w, path);
      rep.windows_per_split[split] = static_cast<int>(w.size());
      rep.bytes += fs::file_size(path, ec);
    }
  }
  rep.seconds = seconds_since(t_start);
  const std::string manifest = (fs::path(opt.out_dir) / "manifest.json").string();
  {
    const std::string tmp = manifest + ".tmp";
    std::ofstream f(tmp);
    f << manifest_json(rep, opt);
    if (!f) throw IoError(manifest + ": cannot write");
    f.close();
    fs::rename(tmp, manifest, ec);
    if (ec) throw IoError(manifest + ": cannot rename temporary file: " + ec.message());
  }
  rep.bytes += fs::file_size(manifest, ec);
  return rep;
}

std::string manifest_json(const DatasetReport& r, const DatasetOptions& o) {
  nlohmann::ordered_json j;
  j["generator"] = "imos procedural choreographer";
  j["seed"] = o.seed;
  j["fps"] = o.fps;
  j["takes"] = o.takes;
  j["subjects"] = o.subjects.empty() ? subject_ids() : o.subjects;
  j["split"] = {{"train", "s2-s9"}, {"val", "s1"}, {"test", "s10"}};
  j["sequences"] = {{"requested", r.total}, {"written", r.written}, {"rejected", r.rejected.size()}};
  j["per_split"] = r.per_split;
  j["per_intent"] = r.per_intent;
  j["per_object"] = r.per_object;
  j["windows_per_split"] = r.windows_per_split;
  nlohmann::ordered_json rej = nlohmann::ordered_json::array();
  for (const auto& x : r.rejected) rej.push_back({{"sequence", x.name}, {"reasons", x.reasons}});
  j["rejected"] = rej;
  nlohmann::ordered_json nw = nlohmann::ordered_json::array();
  for (const auto& x : r.windowless) nw.push_back({{"sequence", x.name}, {"reasons", x.reasons}});
  j["no_window"] = nw;
  nlohmann::ordered_json c;
  for (const auto& [k, v] : r.consistency) c[k] = {{"max", v.max}, {"p99", v.p99}, {"mean", v.mean}};
  j["consistency"] = c;
  nlohmann::ordered_json cg;
  for (const auto& [k, v] : r.consistency_generated) cg[k] = {{"max", v.max}, {"p99", v.p99}, {"mean", v.mean}};
  j["consistency_generated"] = cg;
  j["limits"] = {{"drift_mm", o.limits.drift_m * 1000},
                 {"penetration_mm", o.limits.penetration_m * 1000},
                 {"skating_mm", o.limits.skating_m * 1000},
                 {"floor_mm", o.limits.floor_m * 1000}};
  j["generation_seconds"] = r.seconds;
  j["cpu_seconds"] = {{"generate", r.generate_seconds}, {"check", r.check_seconds}, {"write", r.write_seconds}};
  j["threads"] = r.threads;
  j["bytes"] = r.bytes;
  return j.dump(2) + "\n";
}

}  // namespace imos::data
