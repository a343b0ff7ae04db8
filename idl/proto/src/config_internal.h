// Private helpers shared by the config loader's translation units.
#pragma once

#include <functional>
#include <string>
#include <string_view>

#include <google/protobuf/text_format.h>

#include "cemrrl/base/result.h"
#include "cemrrl/proto/config.pb.h"

namespace cemrrl::idl::internal {

// Dotted field path (e.g. "sac.batch_size") of the field being parsed at 0-based (line, col)
// of a text-format document, reconstructed from the tokens up to that point.
std::string FieldPathAt(std::string_view text, int line, int col);

// protobuf reports an unknown enum value at the token *after* it (often the next line);
// moves (line, col) back to the value named in `message` when it can be found.
void RefineErrorLocation(std::string_view text, std::string_view message, int* line, int* col);

// "source:LINE:COL" of the value of `path` recorded in `tree`, or "source" if unknown.
std::string LocateField(const google::protobuf::TextFormat::ParseInfoTree* tree,
                        const proto::RunConfig& config, std::string_view source,
                        std::string_view path);

// Maps a field path to the prefix used in validation messages ("file:12:3" or "file").
using Locator = std::function<std::string(std::string_view path)>;
Status Validate(const proto::RunConfig& config, const Locator& locate);
// Only the rules of what the learners compute (no run id, evaluation, transport or memory).
Status ValidateLearning(const proto::RunConfig& config, const Locator& locate);

}  // namespace cemrrl::idl::internal
