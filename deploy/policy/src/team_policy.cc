#include "cemrrl/policy/team_policy.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <utility>

#include <Eigen/Core>
#include "cemrrl/base/hash.h"

namespace cemrrl::policy {

struct TeamPolicy::Scratch {
  Eigen::MatrixXf a, b;  // ping-pong activations, [width, 1]
  // Attention: per-row activations [width, rows], one head's softmax [rows, rows], and the
  // MLP's input [self ‖ pooled]; sized on the first call and reused while rows stay equal.
  Eigen::MatrixXf e, qkv, o, h1, f1, u2, probs;
  Eigen::MatrixXf features;
};

namespace {

constexpr char kMagic[] = "CEMRRL-TEAM-POLICY\n";
constexpr char kHeaderEnd[] = "end\n";

// The file's checksum, FNV-1a over everything before it, so a damaged or truncated file is
// refused instead of driving a robot with garbage. It starts from 1469598103934665603, the
// FNV offset basis with its last digit lost: every policy file ever written carries that
// start, so it stays (a checksum, not a standard hash, is all the format needs).
constexpr uint64_t kPolicyChecksumStart = 1469598103934665603ULL;

uint64_t Fnv1a(const char* data, size_t n) { return Fnv1a64(data, n, kPolicyChecksumStart); }

std::string LayerShapes(const std::vector<Layer>& layers) {
  std::string s;
  for (const Layer& l : layers) {
    if (!s.empty()) s += ",";
    s += std::to_string(l.in) + "x" + std::to_string(l.out);
  }
  return s;
}

// "79x256,256x256,256x4" -> {{79,256},{256,256},{256,4}}; empty on a malformed string.
std::vector<std::pair<int, int>> ParseShapes(const std::string& s) {
  std::vector<std::pair<int, int>> out;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, ',')) {
    int in = 0, o = 0;
    char x = 0;
    std::stringstream is(item);
    if (!(is >> in >> x >> o) || x != 'x' || in <= 0 || o <= 0 || in > 1 << 16 || o > 1 << 16) {
      return {};
    }
    out.emplace_back(in, o);
  }
  return out;
}

bool Fail(std::string* error, const std::string& path, const std::string& what) {
  if (error != nullptr) *error = "policy file '" + path + "': " + what;
  return false;
}

Layer ShapedLayer(int in, int out) {
  Layer l;
  l.in = in;
  l.out = out;
  l.weight.resize(static_cast<size_t>(in) * out);
  l.bias.resize(out);
  return l;
}

// An encoder of the given widths with zero weights: the shape every stored one must have.
AttentionEncoder ShapedEncoder(int self_dim, int row_dim, int model_dim, int heads, int ffn_dim) {
  AttentionEncoder enc;
  enc.self_dim = self_dim;
  enc.row_dim = row_dim;
  enc.heads = heads;
  enc.embed = ShapedLayer(row_dim, model_dim);
  enc.qkv = ShapedLayer(model_dim, 3 * model_dim);
  enc.out = ShapedLayer(model_dim, model_dim);
  enc.ffn1 = ShapedLayer(model_dim, ffn_dim);
  enc.ffn2 = ShapedLayer(ffn_dim, model_dim);
  for (auto* v : {&enc.norm1_gain, &enc.norm1_bias, &enc.norm2_gain, &enc.norm2_bias}) {
    v->resize(model_dim);
  }
  return enc;
}

// The encoder's tensors in file order.
template <typename Encoder>
auto Tensors(Encoder& e) {
  return std::array{&e.embed.weight, &e.embed.bias, &e.qkv.weight,  &e.qkv.bias,
                    &e.out.weight,   &e.out.bias,   &e.norm1_gain,  &e.norm1_bias,
                    &e.ffn1.weight,  &e.ffn1.bias,  &e.ffn2.weight, &e.ffn2.bias,
                    &e.norm2_gain,   &e.norm2_bias};
}

bool SameShape(const AttentionEncoder& a, const AttentionEncoder& b) {
  const auto ta = Tensors(a);
  const auto tb = Tensors(b);
  for (size_t k = 0; k < ta.size(); ++k) {
    if (ta[k]->size() != tb[k]->size()) return false;
  }
  return a.self_dim == b.self_dim && a.row_dim == b.row_dim && a.heads == b.heads &&
         a.embed.in == b.embed.in && a.embed.out == b.embed.out && a.ffn1.out == b.ffn1.out;
}

AttentionEncoder ShapeOf(const AttentionEncoder& e) {
  return ShapedEncoder(e.self_dim, e.row_dim, e.embed.out, e.heads, e.ffn1.out);
}

bool AllFinite(const std::vector<float>& v) {
  return Eigen::Map<const Eigen::VectorXf>(v.data(), static_cast<Eigen::Index>(v.size()))
      .allFinite();
}

using ConstMap = Eigen::Map<const Eigen::MatrixXf>;
ConstMap Weight(const Layer& l) { return ConstMap(l.weight.data(), l.out, l.in); }
Eigen::Map<const Eigen::VectorXf> Vec(const std::vector<float>& v) {
  return Eigen::Map<const Eigen::VectorXf>(v.data(), static_cast<Eigen::Index>(v.size()));
}

// Column-wise LayerNorm, biased variance, eps 1e-5, as the training code's.
void LayerNormColumns(const std::vector<float>& gain, const std::vector<float>& bias,
                      Eigen::MatrixXf* x) {
  for (Eigen::Index j = 0; j < x->cols(); ++j) {
    auto c = x->col(j);
    c.array() -= c.mean();
    const float rstd = 1.0f / std::sqrt(c.squaredNorm() / static_cast<float>(c.size()) + 1e-5f);
    c = (c * rstd).cwiseProduct(Vec(gain)) + Vec(bias);
  }
}

}  // namespace

TeamPolicy::TeamPolicy(std::array<std::vector<Layer>, kRobots> robots,
                       std::map<std::string, std::string> header,
                       std::optional<std::array<AttentionEncoder, kRobots>> encoders)
    : robots_(std::move(robots)),
      header_(std::move(header)),
      scratch_(std::make_shared<Scratch>()) {
  if (encoders) encoders_.assign(encoders->begin(), encoders->end());
  const auto number = [&](const char* key, double absent) {
    const auto it = header_.find(key);
    return it == header_.end() ? absent : std::strtod(it->second.c_str(), nullptr);
  };
  residual_scale_ = number("residual_scale", 0.0);
  residual_filter_ = number("residual_filter", 1.0);
  perception_filter_ = number("perception_filter", 1.0);
  const auto prediction = header_.find("tracker_prediction");
  tracker_prediction_ = prediction == header_.end() ? "last_velocity" : prediction->second;
  const auto along_heading = header_.find("tracker_self_along_heading");
  tracker_self_along_heading_ = along_heading != header_.end() && along_heading->second == "true";
  const auto full_avoidance = header_.find("controller_full_avoidance");
  controller_full_avoidance_ = full_avoidance != header_.end() && full_avoidance->second == "true";
  controller_human_margin_ = number("controller_human_margin", 0.3);
  header_["format_version"] = std::to_string(
      attention() ? kAttentionFormatVersion
                  : (residual_scale_ > 0.0 ? kResidualFormatVersion : kFormatVersion));
  header_["observation_spec_version"] = std::to_string(kObservationSpecVersion);
  obs_dim_ = robots_[0].front().in;
  if (attention()) {
    const AttentionEncoder& e = encoders_[0];
    // The trained row count, when the exporter names it; the encoder reads any.
    const int rows = static_cast<int>(number("attention_rows", 1.0));
    obs_dim_ = e.self_dim + std::max(rows, 1) * e.row_dim;
    header_["encoder"] = "attention";
    header_["attention_self_dim"] = std::to_string(e.self_dim);
    header_["attention_row_dim"] = std::to_string(e.row_dim);
    header_["attention_model_dim"] = std::to_string(e.embed.out);
    header_["attention_heads"] = std::to_string(e.heads);
    header_["attention_ffn_dim"] = std::to_string(e.ffn1.out);
    header_["attention_rows"] = std::to_string(std::max(rows, 1));
  }
  header_["obs_dim"] = std::to_string(obs_dim_);
  header_["action_dim"] = std::to_string(kActionDim);
  header_["activation"] = "relu";
  header_["output"] = "tanh of the first action_dim outputs (the Gaussian mean)";
  header_["layers"] = LayerShapes(robots_[0]);
}

bool TeamPolicy::Write(const std::string& path, std::string* error) const {
  std::string body = kMagic;
  for (const auto& [k, v] : header_) {
    if (k.find('=') != std::string::npos || k.find('\n') != std::string::npos ||
        v.find('\n') != std::string::npos) {
      return Fail(error, path, "header field '" + k + "' has '=' or a newline");
    }
    body += k + "=" + v + "\n";
  }
  body += kHeaderEnd;
  for (int r = 0; r < kRobots; ++r) {
    const std::vector<Layer>& layers = robots_[r];
    if (LayerShapes(layers) != header_.at("layers")) {
      return Fail(error, path, "the robots' networks differ in shape");
    }
    if (attention()) {
      const AttentionEncoder& enc = encoders_[r];
      if (!SameShape(enc, ShapeOf(encoders_[0])) || enc.heads <= 0 ||
          enc.embed.out % enc.heads != 0 || layers.front().in != enc.self_dim + enc.embed.out) {
        return Fail(error, path, "robot " + std::to_string(r) + "'s attention encoder does not "
                                 "match the others or its MLP");
      }
      for (const std::vector<float>* t : Tensors(enc)) {
        body.append(reinterpret_cast<const char*>(t->data()), t->size() * sizeof(float));
      }
    }
    for (const Layer& l : layers) {
      if (l.weight.size() != static_cast<size_t>(l.in) * l.out ||
          l.bias.size() != static_cast<size_t>(l.out)) {
        return Fail(error, path, "a layer's sizes do not match its shape");
      }
      body.append(reinterpret_cast<const char*>(l.weight.data()), l.weight.size() * sizeof(float));
      body.append(reinterpret_cast<const char*>(l.bias.data()), l.bias.size() * sizeof(float));
    }
  }
  const uint64_t sum = Fnv1a(body.data(), body.size());
  body.append(reinterpret_cast<const char*>(&sum), sizeof(sum));
  const std::string tmp = path + ".tmp";
  // A failed write or rename must not leave its half-written temporary behind.
  auto failed = [&](const std::string& what) {
    std::error_code ignored;
    std::filesystem::remove(tmp, ignored);
    return Fail(error, path, what);
  };
  {
    std::ofstream f(tmp, std::ios::binary | std::ios::trunc);
    if (!f) return Fail(error, path, "cannot open '" + tmp + "' for writing");
    f.write(body.data(), static_cast<std::streamsize>(body.size()));
    f.flush();
    if (!f) return failed("writing failed (disk full?)");
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) return failed("rename from '" + tmp + "' failed: " + ec.message());
  return true;
}

std::optional<TeamPolicy> TeamPolicy::Load(const std::string& path, std::string* error) {
  // A directory opens as a stream, and reading it then throws: refuse it by name first.
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) {
    Fail(error, path, "is a directory, not a policy file");
    return std::nullopt;
  }
  std::ifstream f(path, std::ios::binary);
  if (!f) {
    Fail(error, path, "cannot be opened (missing or unreadable)");
    return std::nullopt;
  }
  const std::string data((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  const size_t magic = std::strlen(kMagic);
  if (data.compare(0, magic, kMagic) != 0) {
    Fail(error, path, "not a CEMRRL team policy (bad magic)");
    return std::nullopt;
  }
  const size_t end = data.find(std::string("\n") + kHeaderEnd, magic - 1);
  if (end == std::string::npos) {
    Fail(error, path, "truncated: the header never ends");
    return std::nullopt;
  }
  std::map<std::string, std::string> header;
  std::stringstream hs(data.substr(magic, end + 1 - magic));
  std::string line;
  while (std::getline(hs, line)) {
    const size_t eq = line.find('=');
    if (eq == std::string::npos) {
      Fail(error, path, "malformed header line '" + line + "'");
      return std::nullopt;
    }
    header[line.substr(0, eq)] = line.substr(eq + 1);
  }
  auto field = [&](const std::string& k) -> std::string {
    const auto it = header.find(k);
    return it == header.end() ? std::string() : it->second;
  };
  const std::string version = field("format_version");
  const bool residual_version = version == std::to_string(kResidualFormatVersion);
  const bool attention = version == std::to_string(kAttentionFormatVersion);
  if (version != std::to_string(kFormatVersion) && !residual_version && !attention) {
    Fail(error, path, "format_version '" + version + "', this library reads " +
                          std::to_string(kFormatVersion) + " to " +
                          std::to_string(kAttentionFormatVersion));
    return std::nullopt;
  }
  // A number in (lo, hi]; an absent field reads as `absent`.
  const auto in_range = [&](const std::string& key, double absent, double lo, double hi) {
    const std::string text = field(key);
    if (text.empty()) return absent > lo && absent <= hi;
    char* end_of_number = nullptr;
    const double v = std::strtod(text.c_str(), &end_of_number);
    return *end_of_number == '\0' && std::isfinite(v) && v > lo && v <= hi;
  };
  if (residual_version || !field("residual_scale").empty()) {
    // Version and field must agree: a residual file that an old reader would take for a
    // plain policy, or a plain one claiming a scale, is damaged. Version 3 may be either.
    if (!(residual_version || attention) || !in_range("residual_scale", 0.0, 0.0, 2.0)) {
      Fail(error, path, "residual_scale '" + field("residual_scale") + "' with format_version " +
                            version + " (a residual file is version " +
                            std::to_string(kResidualFormatVersion) + ", or " +
                            std::to_string(kAttentionFormatVersion) +
                            " with attention, with a scale in (0, 2])");
      return std::nullopt;
    }
    if (!in_range("residual_filter", 1.0, 0.0, 1.0)) {
      Fail(error, path, "residual_filter '" + field("residual_filter") + "' is not in (0, 1]");
      return std::nullopt;
    }
  }
  if (!in_range("perception_filter", 1.0, 0.0, 1.0)) {
    Fail(error, path, "perception_filter '" + field("perception_filter") + "' is not in (0, 1]");
    return std::nullopt;
  }
  // A robot that tracked with the other prediction would feed the policy estimates it was
  // not trained on, so a rule this reader does not know is refused, not guessed.
  if (const std::string p = field("tracker_prediction");
      !p.empty() && p != "last_velocity" && p != "measured_velocity") {
    Fail(error, path,
         "tracker_prediction '" + p + "' is neither last_velocity nor measured_velocity");
    return std::nullopt;
  }
  if (const std::string a = field("tracker_self_along_heading");
      !a.empty() && a != "true" && a != "false") {
    Fail(error, path, "tracker_self_along_heading '" + a + "' is neither true nor false");
    return std::nullopt;
  }
  // The controller a residual policy corrects: one it was not trained on would take its
  // corrections somewhere else.
  if (const std::string f = field("controller_full_avoidance");
      !f.empty() && f != "true" && f != "false") {
    Fail(error, path, "controller_full_avoidance '" + f + "' is neither true nor false");
    return std::nullopt;
  }
  if (!field("controller_human_margin").empty() &&
      !in_range("controller_human_margin", 0.3, -1e-12, 1.0)) {
    Fail(error, path, "controller_human_margin '" + field("controller_human_margin") +
                          "' is not in [0, 1] m");
    return std::nullopt;
  }
  std::optional<AttentionEncoder> shape;
  if (attention || !field("encoder").empty()) {
    // A whole positive width, at most 2^16.
    const auto width = [&](const std::string& key) {
      const std::string text = field(key);
      char* end_of_number = nullptr;
      const long v = std::strtol(text.c_str(), &end_of_number, 10);
      return !text.empty() && *end_of_number == '\0' && v > 0 && v <= 1 << 16 ? static_cast<int>(v)
                                                                            : 0;
    };
    const int self_dim = width("attention_self_dim"), row_dim = width("attention_row_dim");
    const int d = width("attention_model_dim"), heads = width("attention_heads");
    const int ffn = width("attention_ffn_dim");
    if (!attention || field("encoder") != "attention" || self_dim == 0 || row_dim == 0 ||
        d == 0 || heads == 0 || ffn == 0 || d % heads != 0 || width("attention_rows") == 0) {
      Fail(error, path, "encoder '" + field("encoder") + "' with format_version " + version +
                            " (an attention file is version " +
                            std::to_string(kAttentionFormatVersion) +
                            " with whole attention_* widths, model_dim a multiple of heads)");
      return std::nullopt;
    }
    shape = ShapedEncoder(self_dim, row_dim, d, heads, ffn);
  }
  if (field("observation_spec_version") != std::to_string(kObservationSpecVersion)) {
    Fail(error, path, "observation_spec_version '" + field("observation_spec_version") +
                          "', this library builds observations of version " +
                          std::to_string(kObservationSpecVersion));
    return std::nullopt;
  }
  const std::vector<std::pair<int, int>> shapes = ParseShapes(field("layers"));
  if (shapes.empty() || shapes.back().second != 2 * kActionDim) {
    Fail(error, path, "malformed layers '" + field("layers") + "'");
    return std::nullopt;
  }
  for (size_t k = 1; k < shapes.size(); ++k) {
    if (shapes[k].first != shapes[k - 1].second) {
      Fail(error, path, "layers '" + field("layers") + "' do not chain");
      return std::nullopt;
    }
  }
  if (shape && shapes.front().first != shape->self_dim + shape->embed.out) {
    Fail(error, path, "layers '" + field("layers") + "' do not start at attention_self_dim + "
                      "attention_model_dim");
    return std::nullopt;
  }
  size_t floats = 0;
  if (shape) {
    for (const std::vector<float>* t : Tensors(*shape)) floats += t->size();
  }
  for (const auto& [in, out] : shapes) floats += static_cast<size_t>(in) * out + out;
  const size_t weights_at = end + 1 + std::strlen(kHeaderEnd);
  const size_t want = weights_at + kRobots * floats * sizeof(float) + sizeof(uint64_t);
  if (data.size() != want) {
    Fail(error, path, (data.size() < want ? "truncated: " : "trailing bytes: ") +
                          std::to_string(data.size()) + " bytes, the header implies " +
                          std::to_string(want));
    return std::nullopt;
  }
  uint64_t stored = 0;
  std::memcpy(&stored, data.data() + want - sizeof(stored), sizeof(stored));
  if (stored != Fnv1a(data.data(), want - sizeof(stored))) {
    Fail(error, path, "checksum mismatch (the file is damaged)");
    return std::nullopt;
  }
  std::array<std::vector<Layer>, kRobots> robots;
  std::array<AttentionEncoder, kRobots> encoders;
  const char* p = data.data() + weights_at;
  // Copies the next floats of the file into t; false when they are not all finite.
  const auto read = [&p](std::vector<float>* t) {
    std::memcpy(t->data(), p, t->size() * sizeof(float));
    p += t->size() * sizeof(float);
    return AllFinite(*t);
  };
  for (int r = 0; r < kRobots; ++r) {
    bool finite = true;
    if (shape) {
      encoders[r] = *shape;
      for (std::vector<float>* t : Tensors(encoders[r])) finite = read(t) && finite;
    }
    for (const auto& [in, out] : shapes) {
      Layer l = ShapedLayer(in, out);
      finite = read(&l.weight) && finite;
      finite = read(&l.bias) && finite;
      robots[r].push_back(std::move(l));
    }
    if (!finite) {
      Fail(error, path, "robot " + std::to_string(r) + " has non-finite weights");
      return std::nullopt;
    }
  }
  if (shape) return TeamPolicy(std::move(robots), std::move(header), encoders);
  return TeamPolicy(std::move(robots), std::move(header));
}

int TeamPolicy::self_dim() const { return attention() ? encoders_[0].self_dim : obs_dim_; }
int TeamPolicy::row_dim() const { return attention() ? encoders_[0].row_dim : 0; }

bool TeamPolicy::Reads(size_t n) const {
  if (!attention()) return n == static_cast<size_t>(obs_dim_);
  const size_t self = self_dim(), row = row_dim();
  return n >= self + row && (n - self) % row == 0;
}

void TeamPolicy::Encode(int robot, std::span<const float> observation) {
  // The equations of the training code's encoder (post-norm block, mean over rows), written
  // plainly for one sample: it agrees with the checkpoint to float round-off, not bit for
  // bit, as the training kernels sum in another order.
  const AttentionEncoder& enc = encoders_.at(robot);
  Scratch& s = *scratch_;
  const int rows = static_cast<int>((observation.size() - enc.self_dim) / enc.row_dim);
  const int d = enc.embed.out, dh = d / enc.heads;
  const ConstMap x(observation.data() + enc.self_dim, enc.row_dim, rows);
  s.e.resize(d, rows);
  s.e.noalias() = Weight(enc.embed) * x;
  s.e = (s.e.colwise() + Vec(enc.embed.bias)).cwiseMax(0.0f);
  s.qkv.resize(3 * d, rows);
  s.qkv.noalias() = Weight(enc.qkv) * s.e;
  s.qkv.colwise() += Vec(enc.qkv.bias);
  s.o.resize(d, rows);
  const float scale = 1.0f / std::sqrt(static_cast<float>(dh));
  for (int h = 0; h < enc.heads; ++h) {
    const auto q = s.qkv.middleRows(h * dh, dh);
    const auto k = s.qkv.middleRows(d + h * dh, dh);
    const auto v = s.qkv.middleRows(2 * d + h * dh, dh);
    // probs(j, i): query i's weight on key j, a softmax over each column.
    s.probs.resize(rows, rows);
    s.probs.noalias() = k.transpose() * q;
    for (int i = 0; i < rows; ++i) {
      auto c = s.probs.col(i);
      c = ((c.array() - c.maxCoeff()) * scale).exp().matrix();
      c /= c.sum();
    }
    s.o.middleRows(h * dh, dh).noalias() = v * s.probs;
  }
  s.h1 = s.e;
  s.h1.noalias() += Weight(enc.out) * s.o;
  s.h1.colwise() += Vec(enc.out.bias);
  LayerNormColumns(enc.norm1_gain, enc.norm1_bias, &s.h1);
  s.f1.resize(enc.ffn1.out, rows);
  s.f1.noalias() = Weight(enc.ffn1) * s.h1;
  s.f1 = (s.f1.colwise() + Vec(enc.ffn1.bias)).cwiseMax(0.0f);
  s.u2 = s.h1;
  s.u2.noalias() += Weight(enc.ffn2) * s.f1;
  s.u2.colwise() += Vec(enc.ffn2.bias);
  LayerNormColumns(enc.norm2_gain, enc.norm2_bias, &s.u2);
  s.features.resize(enc.self_dim + d, 1);
  s.features.topRows(enc.self_dim) = ConstMap(observation.data(), enc.self_dim, 1);
  s.features.bottomRows(d) = s.u2.rowwise().mean();
}

std::array<float, kActionDim> TeamPolicy::Act(int robot, std::span<const float> observation) {
  const std::vector<Layer>& layers = robots_.at(robot);
  if (!Reads(observation.size())) {
    std::fprintf(stderr, "TeamPolicy::Act: observation has %zu values, the policy reads %s\n",
                 observation.size(),
                 attention() ? (std::to_string(self_dim()) + " + R x " +
                                std::to_string(row_dim()) + " (R >= 1)").c_str()
                             : std::to_string(obs_dim()).c_str());
    std::abort();
  }
  if (attention()) {
    Encode(robot, observation);
    observation = std::span<const float>(scratch_->features.data(),
                                         static_cast<size_t>(scratch_->features.size()));
  }
  // The same Eigen expressions, shapes and order as the training code's batch-1 forward
  // (Linear: y = W x, y += b; ReLU: max(y, 0); head: tanh(mu + sigma * 0)), so an exported
  // MLP policy acts bit for bit as its checkpoint does.
  const Eigen::Map<const Eigen::MatrixXf> x(observation.data(), layers.front().in, 1);
  const Eigen::MatrixXf* in = nullptr;
  for (size_t k = 0; k < layers.size(); ++k) {
    Eigen::MatrixXf& y = (k % 2 == 0) ? scratch_->a : scratch_->b;
    const Eigen::Map<const Eigen::MatrixXf> w(layers[k].weight.data(), layers[k].out,
                                              layers[k].in);
    const Eigen::Map<const Eigen::MatrixXf> b(layers[k].bias.data(), layers[k].out, 1);
    y.resize(w.rows(), 1);
    if (in == nullptr) {
      y.noalias() = w * Eigen::Ref<const Eigen::MatrixXf>(x);
    } else {
      y.noalias() = w * Eigen::Ref<const Eigen::MatrixXf>(*in);
    }
    y.colwise() += b.col(0);
    if (k + 1 < layers.size()) y = y.cwiseMax(0.0f);
    in = &y;
  }
  const Eigen::MatrixXf mu = in->topRows(kActionDim);
  const Eigen::MatrixXf log_std = in->bottomRows(kActionDim).cwiseMax(-20.0f).cwiseMin(2.0f);
  const Eigen::MatrixXf std = log_std.array().exp().matrix();
  const Eigen::MatrixXf eps = Eigen::MatrixXf::Zero(kActionDim, 1);
  const Eigen::MatrixXf u = (mu.array() + std.array() * eps.array()).matrix();
  const Eigen::MatrixXf a = u.array().tanh().matrix();
  return {a(0, 0), a(1, 0)};
}

std::array<float, kActionDim> TeamPolicy::ActOnController(int robot,
                                                         std::span<const float> observation,
                                                         std::array<float, kActionDim> controller) {
  const std::array<float, kActionDim> r = Act(robot, observation);
  if (residual_scale_ <= 0.0) return r;
  std::array<float, kActionDim> a{};
  for (int k = 0; k < kActionDim; ++k) {
    a[k] = static_cast<float>(
        std::clamp(controller[k] + residual_scale_ * static_cast<double>(r[k]), -1.0, 1.0));
  }
  return a;
}

}  // namespace cemrrl::policy
