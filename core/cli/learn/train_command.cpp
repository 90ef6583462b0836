// imos train --data DIR --out FILE [options]: trains the generator on a dataset's windows.
#include <sys/resource.h>

#include <cstdio>

#include "cli/args.h"
#include "cli/commands.h"
#include "train/train_options.h"

namespace imos::cli {

namespace {
const char* kUsage =
    "usage: imos train --data DIR --out FILE.npz [options]\n"
    "  --data DIR            windows_{train,val}.npz of imos dataset make (or import-grab)\n"
    "  --preset P            compact (default) | paper;  --text glove (default) | onehot\n"
    "  --epochs N (150)  --batch B (64)  --lr-arm (1e-3)  --lr-body (5e-4)  --teacher-fraction (0.2)\n"
    "  --seed N  --threads T  --max-windows N  --no-attention  --whole-body  --body FILE\n"
    "  --checkpoint-dir DIR (FILE.ckpt)  --resume  --quiet\n"
    "  --world-size W --rank R --master host:port|file:PATH   data parallel over c10d (Gloo)\n"
    "Writes FILE.npz, FILE.npz.csv (per-epoch losses) and FILE.npz.svg (the loss curve); docs/model.md.\n";
}  // namespace

int run_train(const Argv& argv) {
  for (const std::string& x : argv)
    if (x == "--help" || x == "-h") {
      std::printf("%s", kUsage);
      return 0;
    }
  const Args a(argv,
               {"data", "out", "body", "preset", "text", "epochs", "batch", "micro-batches", "lr-arm", "lr-body",
                "teacher-fraction", "seed", "threads", "checkpoint-dir", "max-windows", "world-size", "rank",
                "master"},
               {"no-attention", "whole-body", "resume", "quiet"});
  train::TrainOptions o;
  o.data_dir = a.require("data");
  o.out = a.require("out");
  o.body_path = a.get("body");
  o.preset = a.get("preset", o.preset);
  o.text = a.get("text", o.text);
  o.epochs = static_cast<int>(a.get_int("epochs", o.epochs));
  o.batch = static_cast<int>(a.get_int("batch", o.batch));
  o.micro_batches = static_cast<int>(a.get_int("micro-batches", o.micro_batches));
  o.lr_arm = a.get_double("lr-arm", o.lr_arm);
  o.lr_body = a.get_double("lr-body", o.lr_body);
  o.teacher_fraction = a.get_double("teacher-fraction", o.teacher_fraction);
  o.seed = static_cast<unsigned>(a.get_int("seed", o.seed));
  o.threads = static_cast<int>(a.get_int("threads", 0));
  o.checkpoint_dir = a.get("checkpoint-dir");
  o.max_train_windows = static_cast<int>(a.get_int("max-windows", 0));
  o.world_size = static_cast<int>(a.get_int("world-size", 1));
  o.rank = static_cast<int>(a.get_int("rank", 0));
  o.master = a.get("master");
  o.no_attention = a.has("no-attention");
  o.whole_body = a.has("whole-body");
  o.resume = a.has("resume");
  o.quiet = a.has("quiet");
  const train::TrainReport r = train::train(o);
  if (o.rank == 0) {
    std::printf("trained %d epochs in %.1f s (%.0f samples/s), %lld parameters\n", r.epochs_run, r.seconds,
                r.samples_per_second, r.parameters);
    std::printf("final train loss %.4f, val loss %.4f, val MPJPE %.1f mm\n", r.final_train_loss, r.final_val_loss,
                r.final_val_mpjpe_mm);
    rusage ru{};
    getrusage(RUSAGE_SELF, &ru);
    std::printf("peak memory %.0f MB\n", ru.ru_maxrss / 1024.0);
    std::printf("model %s\nlog   %s\n", r.model_path.c_str(), r.log_path.c_str());
  }
  return 0;
}

}  // namespace imos::cli
