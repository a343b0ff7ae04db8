// Checkpoint selection for `cemrrl train --inproc` (train.validation_episodes > 0): after
// each checkpoint the current policies play deterministic episodes of the training scenario
// on validation seeds, one row per checkpoint goes to validation.csv, and the checkpoint
// with the highest validation success so far is kept as checkpoints/best.ckpt (a hard link,
// so pruning the numbered files does not remove it). The test seeds of `cemrrl eval` are
// never used, so the table of best.ckpt stays an unbiased test.
#pragma once

#include <string>

#include "cemrrl/base/result.h"
#include "cemrrl/run/inproc.h"

namespace cemrrl::run {

class CheckpointValidator {
 public:
  // csv_path: validation.csv (appended; an existing file's best success is the bar to beat,
  // so a resumed run keeps its best.ckpt). best_path: where best.ckpt is linked.
  static Result<CheckpointValidator> Open(const std::string& csv_path, std::string best_path,
                                          int episodes, uint64_t seed);

  // Plays the episodes with t's current weights, appends the row, logs one line and links
  // `checkpoint` (the file just written for this state) as best when it beats the best so far.
  Status Validate(InProcessTrainer& t, const std::string& checkpoint);

  double best_success() const { return best_success_; }

 private:
  CheckpointValidator(std::string csv_path, std::string best_path, int episodes, uint64_t seed,
                      double best)
      : csv_path_(std::move(csv_path)),
        best_path_(std::move(best_path)),
        episodes_(episodes),
        seed_(seed),
        best_success_(best) {}

  std::string csv_path_, best_path_;
  int episodes_;
  uint64_t seed_;
  double best_success_;  // fraction; -1 before the first row
};

}  // namespace cemrrl::run
