// `semfuse train`: trains a reconstruction model (standard fusion) or a model with learned
// per-sensor confidences on generated scenes (docs/model.md).
#include "commands.h"
#include "progress.h"
#include "training_options.h"

#include "core/error.h"
#include "nn/trainer.h"
#include "learned/training_data.h"

#include <CLI/CLI.hpp>
#include <cstdio>
#include <filesystem>
#include <memory>

namespace semfuse::cli {

namespace {

struct TrainArgs {
  nn::TrainingOptions options;
  std::string out;
  TrainingChoices choices;
  int threads = 0;
  bool resume = false;
  bool force = false;
  bool quiet = false;
};

void runTrain(TrainArgs a, const CLI::App& cmd) {
  nn::setComputeThreads(a.threads);
  const nn::TrainingSceneLoader load = pipeline::trainingSceneLoader(
      [&](const std::string& scene, size_t done, size_t total) {
        if (!a.quiet && !scene.empty())
          std::fprintf(stderr, "loading scenes: %zu/%zu %s (fusing on first use, then cached)\n",
                       done + 1, total, scene.c_str());
      });
  std::unique_ptr<nn::Trainer> trainer;
  if (a.resume) {
    if (!std::filesystem::exists(a.out))
      throw core::IoError(a.out, "no checkpoint to resume from");
    const int epochs = cmd.count("--epochs") ? a.options.epochs : 0;
    const nn::Trainer::SavedProgress saved = nn::Trainer::savedProgress(a.out);
    const int target = epochs > 0 ? epochs : saved.epochs;
    if (saved.epochs_done >= target) {
      // Without loading (or fusing) its scenes: an experiment script resumes every run it lists.
      if (!a.quiet)
        std::fprintf(stderr, "%s: already trained (%d of %d epochs), nothing to do\n", a.out.c_str(),
                     saved.epochs_done, target);
      return;
    }
    trainer = std::make_unique<nn::Trainer>(nn::Trainer::resume(a.out, epochs, load));
    if (!a.quiet)
      std::fprintf(stderr, "resuming %s after epoch %d of %d\n", a.out.c_str(), trainer->epochsDone(),
                   trainer->options().epochs);
  } else {
    if (std::filesystem::exists(a.out) && !a.force)
      throw core::IoError(a.out, "exists (use --resume to continue it or --force to start over)");
    if (a.options.data_dir.empty()) throw std::invalid_argument("--data is required");
    a.choices.applyTo(a.options);
    trainer = std::make_unique<nn::Trainer>(a.options, load);
  }
  const nn::TrainingOptions& o = trainer->options();
  if (!a.quiet)
    std::fprintf(stderr,
                 "training %s model (%s fusion, sensors %zu, %lld parameters) on %zu scenes "
                 "(%zu val): %d epochs x %d steps, batch %d, crop %d^3, seed %llu\n",
                 a.out.c_str(), nn::toString(o.fusion).c_str(), o.sensors.size(),
                 static_cast<long long>(trainer->model().numParameters()), trainer->numTrainScenes(),
                 trainer->numValScenes(), o.epochs, trainer->stepsPerEpoch(), o.batch, o.crop,
                 static_cast<unsigned long long>(o.seed));
  // The bar counts this process's steps (a resumed run's rate and ETA are its own).
  const size_t first = static_cast<size_t>(trainer->epochsDone()) * static_cast<size_t>(trainer->stepsPerEpoch());
  const size_t total = static_cast<size_t>(o.epochs) * static_cast<size_t>(trainer->stepsPerEpoch()) - first;
  ProgressBar bar("train", total, !a.quiet);
  size_t logged = trainer->log().size();
  trainer->run(a.out, [&](const nn::TrainingProgress& p) {
    if (p.stage == "train") {
      char suffix[96];
      std::snprintf(suffix, sizeof suffix, "epoch %d/%d loss %.4f (s %.4f f %.4f)", p.epoch, p.epochs,
                    p.last.loss, p.last.semantic, p.last.free);
      bar.update(static_cast<size_t>(p.step) - first, suffix);
    }
    // Report the validation of the previous epochs as it appears in the log.
    for (; logged < trainer->log().size(); ++logged) {
      const auto& r = trainer->log()[logged];
      if (r.val_sa && !a.quiet)
        std::fprintf(stderr, "\nepoch %d: val SA %.4f FA %.4f TP %.4f\n", r.epoch, *r.val_sa, *r.val_fa, *r.val_tp);
    }
  });
  bar.finish();
  const auto& log = trainer->log();
  if (!log.empty() && !a.quiet) {
    const auto& r = log.back();
    std::fprintf(stderr, "done: epoch %d loss %.4f", r.epoch, r.mean.loss);
    if (r.val_sa) std::fprintf(stderr, ", val SA %.4f FA %.4f TP %.4f", *r.val_sa, *r.val_fa, *r.val_tp);
    std::fprintf(stderr, "\nwrote %s (+ .log.csv, .log.json)\n", a.out.c_str());
  }
}

}  // namespace

void registerTrainCommand(CLI::App& app) {
  auto args = std::make_shared<TrainArgs>();
  CLI::App* cmd = app.add_subcommand("train", "Train a reconstruction model on generated scenes");
  cmd->footer(R"(DATA is a `semfuse simulate` output (splits.json, scene_NNNN/ with ground truth). Each
scene is fused once per sensor and cached (DATA/.cache, or --cache). Without --features the model
uses standard fusion (uniform mean of the sensors' data terms, Cherabier et al.); with
--features it learns one confidence network per sensor (d = depth patch, g = gradient
statistics, n = stereo NCC, count = log(1 + n_s)). One epoch = --crops-per-scene random crops
from every training scene (rotated by k*90 deg about z, flipped in x/y). Checkpoints (MODEL,
written atomically) hold everything inference needs plus the optimiser state; the log goes to
MODEL.log.csv and MODEL.log.json; each validation whose (SA + FA) / 2 beats the best so far
writes NAME.best.pt beside NAME.pt (with --ema, the averaged weights). --resume continues a
stopped run and ends where an uninterrupted run would; on a finished run it does nothing (and
needs no data). See docs/model.md.

Examples:
  semfuse simulate --scenes 12 --sensors kinect,stereo-sgbm --out sim
  semfuse train --data sim --sensors kinect --out kinect.pt --epochs 200 --lr 1e-3
  semfuse train --data sim --out kinect.pt --epochs 300 --lr 3e-3 --lr-decay-every 200
  semfuse train --data sim --sensors kinect,stereo-sgbm --features d,g,n --init-from kinect.pt --out ks.pt
  semfuse train --data sim --sensors kinect,stereo-sgbm --features d,g,n,o,z --confidence-prior inverse-variance --init-from kinect.pt --out ks.prior.pt
  semfuse train --data sim --out k.pt --epochs 60 --accumulate 4 --warmup-steps 50 --schedule cosine
  semfuse train --data sim --frame-step 10 --target visible --sensors kinect,noisy-kinect --features d,g --out kn.pt
  semfuse train --data sim --geometry --sensors kinect --out kinect.geometry.pt    # K = 2, for 7-Scenes
  semfuse train --resume --out ks.pt --epochs 400)");
  addTrainingOptions(*cmd, args->options, args->choices);
  cmd->add_option("--out,-o", args->out, "Model checkpoint to write (e.g. model.pt)")->required();
  cmd->add_option("--threads,-j", args->threads, "Compute threads (0: all cores)")->capture_default_str();
  cmd->add_flag("--resume", args->resume, "Continue the run saved in --out");
  cmd->add_flag("--force", args->force, "Overwrite --out");
  cmd->add_flag("--quiet,-q", args->quiet, "No progress output");
  cmd->callback([args, cmd] { runTrain(*args, *cmd); });
}

}  // namespace semfuse::cli
